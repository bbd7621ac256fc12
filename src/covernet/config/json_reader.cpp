#include "covernet/config/json_reader.hpp"

#include <algorithm>
#include <cmath>

namespace covernet::config {

using nlohmann::json;

std::string join_path(const std::string& path, std::string_view key) {
  if (key.empty()) return path;
  if (path.empty()) return std::string(key);
  return key.front() == '[' ? path + std::string(key) : path + "." + std::string(key);
}

ObjectReader::ObjectReader(const json& j, std::string where, std::string path)
    : j_(j), where_(std::move(where)), path_(std::move(path)) {
  if (!j_.is_object()) {
    throw InputError(located(where_, (path_.empty() ? std::string("the top level") : path_) +
                                         " must be a JSON object, got " + io::json_excerpt(j_)));
  }
}

void ObjectReader::fail(std::string_view key, const std::string& what) const {
  const std::string field = path_of(key);
  throw InputError(located(where_, field.empty() ? what : field + ": " + what));
}

void ObjectReader::type_error(std::string_view key, const char* expected, const json& v) const {
  fail(key, std::string("expected ") + expected + ", got " + io::json_excerpt(v));
}

const json* ObjectReader::get(std::string_view key) {
  if (std::find(seen_.begin(), seen_.end(), key) == seen_.end()) seen_.emplace_back(key);
  const auto it = j_.find(key);
  if (it == j_.end()) return nullptr;
  if (it->is_null()) fail(key, "is null: leave the field out for its default");
  return &*it;
}

const json& ObjectReader::require(std::string_view key, std::string_view what) {
  const json* v = get(key);
  if (v == nullptr) fail(key, "is required (" + std::string(what) + ")");
  return *v;
}

void ObjectReader::string(std::string_view key, std::string& out) {
  if (const json* v = get(key)) {
    if (!v->is_string()) type_error(key, "a string", *v);
    out = v->get<std::string>();
  }
}

void ObjectReader::path(std::string_view key, std::filesystem::path& out) {
  std::string s = out.string();
  string(key, s);
  out = s;
}

void ObjectReader::boolean(std::string_view key, bool& out) {
  if (const json* v = get(key)) {
    if (!v->is_boolean()) type_error(key, "true or false", *v);
    out = v->get<bool>();
  }
}

void ObjectReader::number(std::string_view key, double& out, std::optional<double> min, bool min_exclusive) {
  const json* v = get(key);
  if (v == nullptr) return;
  if (!v->is_number()) type_error(key, "a number", *v);
  const double x = v->get<double>();
  if (!std::isfinite(x)) fail(key, io::json_excerpt(*v) + " is not finite");
  if (min && (min_exclusive ? !(x > *min) : !(x >= *min))) {
    fail(key, io::json_excerpt(*v) + " must be " + (min_exclusive ? "> " : ">= ") + io::json_excerpt(json(*min)));
  }
  out = x;
}

bool ObjectReader::integer_fits(const json& v, long long lo, unsigned long long hi) {
  if (v.is_number_unsigned()) return v.get<unsigned long long>() <= hi;
  const long long x = v.get<long long>();
  return x >= lo && (x < 0 || static_cast<unsigned long long>(x) <= hi);
}

void ObjectReader::numbers(std::string_view key, std::vector<double>& out, bool allow_zero) {
  const json* v = get(key);
  if (v == nullptr) return;
  if (!v->is_array()) type_error(key, "an array of numbers", *v);
  out.clear();
  for (std::size_t i = 0; i < v->size(); ++i) {
    const json& e = (*v)[i];
    const std::string at = std::string(key) + "[" + std::to_string(i) + "]";
    if (!e.is_number()) type_error(at, "a number", e);
    const double x = e.get<double>();
    if (!std::isfinite(x) || (allow_zero ? x < 0.0 : !(x > 0.0))) {
      fail(at, io::json_excerpt(e) + (allow_zero ? " must be >= 0" : " must be > 0"));
    }
    if (std::find(out.begin(), out.end(), x) != out.end()) fail(at, io::json_excerpt(e) + " is listed twice");
    out.push_back(x);
  }
}

void ObjectReader::integers(std::string_view key, std::vector<int>& out, int min, int max, bool distinct) {
  const json* v = get(key);
  if (v == nullptr) return;
  if (!v->is_array()) type_error(key, "an array of integers", *v);
  out.clear();
  for (std::size_t i = 0; i < v->size(); ++i) {
    const json& e = (*v)[i];
    const std::string at = std::string(key) + "[" + std::to_string(i) + "]";
    // nlohmann stores integers >= 0 as unsigned and negative ones as signed.
    const bool in_range =
        e.is_number_unsigned()
            ? max >= 0 && e.get<unsigned long long>() <= static_cast<unsigned long long>(max) &&
                  (min <= 0 || e.get<unsigned long long>() >= static_cast<unsigned long long>(min))
            : e.is_number_integer() && e.get<long long>() >= min && e.get<long long>() <= max;
    if (!in_range) {
      fail(at, io::json_excerpt(e) + " is not an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
    const int x = e.get<int>();
    if (distinct && std::find(out.begin(), out.end(), x) != out.end()) {
      fail(at, io::json_excerpt(e) + " is listed twice");
    }
    out.push_back(x);
  }
}

void ObjectReader::strings(std::string_view key, std::vector<std::string>& out) {
  const json* v = get(key);
  if (v == nullptr) return;
  if (!v->is_array()) type_error(key, "an array of strings", *v);
  out.clear();
  for (std::size_t i = 0; i < v->size(); ++i) {
    const json& e = (*v)[i];
    if (!e.is_string()) type_error(std::string(key) + "[" + std::to_string(i) + "]", "a string", e);
    out.push_back(e.get<std::string>());
  }
}

std::optional<ObjectReader> ObjectReader::object(std::string_view key) {
  const json* v = get(key);
  if (v == nullptr) return std::nullopt;
  if (!v->is_object()) type_error(key, "a JSON object", *v);
  return ObjectReader(*v, where_, path_of(key));
}

void ObjectReader::finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (std::find(seen_.begin(), seen_.end(), it.key()) == seen_.end()) {
      fail(io::cut_for_message(it.key()), "unknown field");
    }
  }
}

}  // namespace covernet::config
