#include "covernet/config/init_config.hpp"

#include <algorithm>

#include "covernet/io/json_file.hpp"

namespace covernet::config {

using nlohmann::json;

namespace {

// "none" and "backbone" are the spellings of the two common cases; a list names any
// parameter-name prefixes (e.g. the backbone's first layers).
void read_freeze(ObjectReader& r, std::vector<std::string>& out) {
  const json* v = r.get("freeze");
  if (v == nullptr) return;
  if (v->is_string()) {
    const std::string s = v->get<std::string>();
    if (s == "none") {
      out.clear();
    } else if (s == "backbone") {
      out = {"backbone"};
    } else {
      r.fail("freeze", "'" + io::cut_for_message(s) +
                           "' is not one of none, backbone (or a list of parameter-name prefixes)");
    }
    return;
  }
  if (!v->is_array()) {
    r.fail("freeze", "expected \"none\", \"backbone\" or a list of parameter-name prefixes, got " +
                         io::json_excerpt(*v));
  }
  std::vector<std::string> prefixes;
  r.strings("freeze", prefixes);
  for (std::size_t i = 0; i < prefixes.size(); ++i) {
    const std::string& p = prefixes[i];
    const std::string field = "freeze[" + std::to_string(i) + "]";
    // Appended to a named string: GCC 12 warns (-Wrestrict, falsely) on "'" + temporary.
    std::string quoted = "'";
    quoted += io::cut_for_message(p);
    quoted += "'";
    if (p.empty() || p.front() == '.' || p.back() == '.') {
      r.fail(field, quoted + " is not a parameter-name prefix (e.g. backbone.layer1)");
    }
    if (std::find(prefixes.begin(), prefixes.begin() + static_cast<std::ptrdiff_t>(i), p) !=
        prefixes.begin() + static_cast<std::ptrdiff_t>(i)) {
      r.fail(field, quoted + " is listed twice");
    }
  }
  out = std::move(prefixes);
}

}  // namespace

std::string_view name(InitLoad load) { return load == InitLoad::kBackbone ? "backbone" : "all"; }
std::string_view name(InitHead head) { return head == InitHead::kError ? "error" : "reinit"; }

bool InitConfig::frozen(const std::string& param) const {
  return std::any_of(freeze.begin(), freeze.end(), [&](const std::string& p) {
    return param == p || (param.size() > p.size() && param.compare(0, p.size(), p) == 0 && param[p.size()] == '.');
  });
}

std::string InitConfig::validate() const {
  // Freezing freshly initialised layers trains a model around random features.
  if (!enabled() && !freeze.empty()) return "init.freeze: needs init.checkpoint (it would freeze random weights)";
  return "";
}

void read_init_fields(ObjectReader& r, InitConfig& init) {
  r.require("checkpoint", "the checkpoint to start from, e.g. pretrain/best.pt");
  r.path("checkpoint", init.checkpoint);
  if (init.checkpoint.empty()) r.fail("checkpoint", "must not be empty (leave init out to start from random weights)");
  std::string load(name(init.load));
  r.string("load", load);
  if (load == "all") {
    init.load = InitLoad::kAll;
  } else if (load == "backbone") {
    init.load = InitLoad::kBackbone;
  } else {
    r.fail("load", "'" + io::cut_for_message(load) + "' is not one of all, backbone");
  }
  read_freeze(r, init.freeze);
  std::string head(name(init.head));
  r.string("head", head);
  if (head == "reinit") {
    init.head = InitHead::kReinit;
  } else if (head == "error") {
    init.head = InitHead::kError;
  } else {
    r.fail("head", "'" + io::cut_for_message(head) + "' is not one of reinit, error");
  }
}

json to_json(const InitConfig& init) {
  json freeze;
  if (init.freeze.empty()) {
    freeze = "none";
  } else if (init.freeze == std::vector<std::string>{"backbone"}) {
    freeze = "backbone";
  } else {
    freeze = init.freeze;
  }
  return {{"checkpoint", init.checkpoint.string()},
          {"load", std::string(name(init.load))},
          {"freeze", freeze},
          {"head", std::string(name(init.head))}};
}

}  // namespace covernet::config
