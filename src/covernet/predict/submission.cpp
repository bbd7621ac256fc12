#include "covernet/predict/submission.hpp"

#include <set>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/json_file.hpp"

namespace covernet::predict {

namespace {

using nlohmann::json;

std::string type_of(const json& j) {
  if (j.is_null()) return "null";
  return j.type_name();
}

double number_at(const json& j, const std::string& what, const std::string& where) {
  if (!j.is_number()) {
    throw InputError(located(where, what + " is " + type_of(j) + ", expected a number" +
                                        (j.is_null() ? " (NaN is not allowed)" : "")));
  }
  return j.get<double>();
}

const json& array_at(const json& j, const std::string& what, const std::string& where) {
  if (!j.is_array()) throw InputError(located(where, what + " is " + type_of(j) + ", expected a list"));
  return j;
}

std::string string_at(const json& record, const char* key, const std::string& rec, const std::string& where) {
  const auto it = record.find(key);
  if (it == record.end()) throw InputError(located(where, rec + ": missing key \"" + key + "\""));
  if (!it->is_string()) {
    throw InputError(located(where, rec + ": \"" + key + "\" is " + type_of(*it) + ", expected a string token"));
  }
  return it->get<std::string>();
}

Prediction parse_record(const json& record, const std::string& rec0, const std::string& where) {
  if (!record.is_object()) {
    throw InputError(located(where, rec0 + " is " + type_of(record) + ", expected an object"));
  }
  Prediction p;
  p.instance_token = string_at(record, "instance", rec0, where);
  p.sample_token = string_at(record, "sample", rec0, where);
  const std::string rec = rec0 + " (" + p.token() + ")";
  for (const char* key : {"prediction", "probabilities"}) {
    if (!record.contains(key)) throw InputError(located(where, rec + ": missing key \"" + key + "\""));
  }
  const json& modes = array_at(record["prediction"], rec + ": \"prediction\"", where);
  for (std::size_t m = 0; m < modes.size(); ++m) {
    const std::string mrec = rec + ": prediction mode " + std::to_string(m);
    const json& points = array_at(modes[m], mrec, where);
    Trajectory traj;
    traj.reserve(points.size());
    for (std::size_t t = 0; t < points.size(); ++t) {
      const std::string prec = mrec + ", point " + std::to_string(t);
      const json& xy = array_at(points[t], prec, where);
      if (xy.size() != 2) {
        throw InputError(located(where, prec + " has " + std::to_string(xy.size()) +
                                            " coordinates, expected 2 (x, y): prediction must be [M, T, 2]"));
      }
      traj.push_back({number_at(xy[0], prec + " x", where), number_at(xy[1], prec + " y", where)});
    }
    p.modes.push_back(std::move(traj));
  }
  const json& probs = array_at(record["probabilities"], rec + ": \"probabilities\"", where);
  for (std::size_t m = 0; m < probs.size(); ++m) {
    p.probabilities.push_back(number_at(probs[m], rec + ": probability " + std::to_string(m), where));
  }
  return p;
}

}  // namespace

std::vector<Prediction> parse_submission(const std::string& text, const std::string& where,
                                         const PredictionChecks& checks) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    std::string hint;
    const std::size_t at = e.byte > 0 ? e.byte - 1 : 0;
    for (const char* literal : {"NaN", "Infinity"}) {
      const std::size_t from = at >= 10 ? at - 10 : 0;
      if (text.find(literal, from) != std::string::npos && text.find(literal, from) <= at + 10) {
        hint = " (" + std::string(literal) + " is not allowed: predictions must be finite)";
      }
    }
    throw InputError(located(where, "not valid JSON at byte " + std::to_string(e.byte) + hint + ": " + e.what()));
  } catch (const json::out_of_range& e) {
    throw InputError(located(where, io::json_number_overflow_message(text, e) + " (predictions must be finite)"));
  }
  if (!root.is_array()) {
    throw InputError(located(where, "the top level is " + type_of(root) +
                                        ", expected a list of {instance, sample, prediction, probabilities}"));
  }
  std::vector<Prediction> out;
  out.reserve(root.size());
  std::set<std::string> seen;
  for (std::size_t i = 0; i < root.size(); ++i) {
    Prediction p = parse_record(root[i], "record " + std::to_string(i), where);
    validate(p, checks, located(where, "record " + std::to_string(i)));
    if (!seen.insert(p.token()).second) {
      throw InputError(located(where, "record " + std::to_string(i) + ": token " + p.token() +
                                          " appears more than once"));
    }
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<Prediction> read_submission(const std::filesystem::path& path, const PredictionChecks& checks) {
  return parse_submission(io::read_file(path), path.string(), checks);
}

nlohmann::ordered_json to_json(const Prediction& p) {
  nlohmann::ordered_json modes = nlohmann::ordered_json::array();
  for (const auto& traj : p.modes) {
    nlohmann::ordered_json points = nlohmann::ordered_json::array();
    for (const auto& v : traj) points.push_back({v.x, v.y});
    modes.push_back(std::move(points));
  }
  return {{"instance", p.instance_token},
          {"sample", p.sample_token},
          {"prediction", std::move(modes)},
          {"probabilities", p.probabilities}};
}

std::string submission_text(const std::vector<Prediction>& predictions) {
  std::string text = "[";
  for (std::size_t i = 0; i < predictions.size(); ++i) {
    text += (i == 0 ? "\n" : ",\n");
    text += to_json(predictions[i]).dump();
  }
  text += predictions.empty() ? "]\n" : "\n]\n";
  return text;
}

void write_submission(const std::filesystem::path& path, const std::vector<Prediction>& predictions,
                      const PredictionChecks& checks) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < predictions.size(); ++i) {
    const std::string rec = located(path.string(), "record " + std::to_string(i));
    validate(predictions[i], checks, rec);
    if (!seen.insert(predictions[i].token()).second) {
      throw InputError(located(rec, "token " + predictions[i].token() + " appears more than once"));
    }
  }
  io::write_text_atomic(path, submission_text(predictions));
}

}  // namespace covernet::predict
