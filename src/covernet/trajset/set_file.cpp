#include "covernet/trajset/set_file.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/json_file.hpp"
#include "covernet/trajset/detail/support.hpp"

namespace covernet::trajset {

namespace {

using nlohmann::json;

constexpr const char* kFormat = "covernet.dynamic_set";
constexpr const char* kSpeedFormat = "covernet.speed_conditioned_set";
constexpr int kVersion = 1;

json profile_json(const ControlProfile& p) {
  const bool lateral = p.input == SteeringInput::kLateralAccel;
  json segments = json::array();
  for (const ControlSegment& s : p.segments) {
    segments.push_back({{"until_s", s.until_s},
                        {lateral ? "lateral_accel_mps2" : "steer_rad", s.steer},
                        {"accel_mps2", s.accel_mps2}});
  }
  return {{"steering", lateral ? "lateral_accel" : "steer_angle"}, {"segments", segments}};
}

// Field access that names what is wrong. `prefix` is where the object read sits in the
// document ("bins[2].set" inside a speed-conditioned set; empty at the top).
class Reader {
 public:
  explicit Reader(std::string file, std::string prefix = "") : file_(std::move(file)), prefix_(std::move(prefix)) {}
  Reader within(const std::string& field) const { return Reader(file_, name(prefix_, field)); }

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    const std::string path = name(prefix_, field);
    throw InputError(located(file_, (path.empty() ? std::string("document") : path) + ": " + what));
  }
  static std::string name(const std::string& field, const std::string& key) {
    if (key.empty()) return field;
    return field.empty() ? key : field + "." + key;
  }
  const json& at(const json& object, const std::string& key, const std::string& field) const {
    if (!object.is_object()) fail(field, "is not an object");
    const auto it = object.find(key);
    if (it == object.end()) fail(name(field, key), "is missing");
    return *it;
  }
  double number(const json& object, const std::string& key, const std::string& field) const {
    const json& v = at(object, key, field);
    if (!v.is_number()) fail(name(field, key), "is not a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(name(field, key), "is not finite");
    return d;
  }
  // A number with |value| <= limit (a physical bound, so that materialising stays finite).
  double bounded(const json& object, const std::string& key, const std::string& field, double limit,
                 const char* unit) const {
    const double d = number(object, key, field);
    if (!(std::abs(d) <= limit)) {
      char text[64];
      std::snprintf(text, sizeof text, "%.17g is beyond +-%g %s", d, limit, unit);
      fail(name(field, key), text);
    }
    return d;
  }
  std::string text(const json& object, const std::string& key, const std::string& field) const {
    const json& v = at(object, key, field);
    if (!v.is_string()) fail(name(field, key), "is not a string");
    return v.get<std::string>();
  }

 private:
  std::string file_, prefix_;
};

json dynamic_set_json(const DynamicSet& set) {
  const BicycleModelOptions& b = set.model.bicycle;
  json profiles = json::array();
  for (const ControlProfile& p : set.profiles) profiles.push_back(profile_json(p));
  json fixed = json::array();
  for (std::size_t k = 0; k < set.fixed.size(); ++k) {
    json trajectory = json::array();
    const auto xy = set.fixed.trajectory(k);
    // Each float is stored as the double equal to it, written exactly: reads give it back.
    for (std::size_t t = 0; t < set.fixed.horizon(); ++t) trajectory.push_back({xy[2 * t], xy[2 * t + 1]});
    fixed.push_back(std::move(trajectory));
  }
  const json doc = {
      {"format", kFormat},
      {"version", kVersion},
      {"kind", set.hybrid ? "hybrid" : "dynamic"},
      {"epsilon_m", set.epsilon_m},
      {"model",
       {{"name", "kinematic_bicycle"},
        {"integration", "rk4"},
        {"wheelbase_m", b.wheelbase_m},
        {"dt_s", b.dt_s},
        {"horizon", b.horizon},
        {"step_s", b.step_s},
        {"max_steer_rad", b.max_steer_rad},
        {"lateral_speed_floor_mps", b.lateral_speed_floor_mps},
        {"speed_knots_per_octave", set.model.speed_knots_per_octave}}},
      {"profiles", profiles},
      {"fixed", fixed}};
  return doc;
}

DynamicSet dynamic_set_from_json(const json& doc, const Reader& r) {
  if (r.text(doc, "format", "") != kFormat) r.fail("format", "is not \"" + std::string(kFormat) + "\"");
  if (r.number(doc, "version", "") != kVersion) r.fail("version", "unsupported (this reader knows 1)");
  DynamicSet set;
  const std::string kind = r.text(doc, "kind", "");
  if (kind != "dynamic" && kind != "hybrid") r.fail("kind", "'" + kind + "' is not dynamic or hybrid");
  set.hybrid = kind == "hybrid";
  set.epsilon_m = r.number(doc, "epsilon_m", "");

  const json& m = r.at(doc, "model", "");
  if (r.text(m, "name", "model") != "kinematic_bicycle") r.fail("model.name", "is not kinematic_bicycle");
  if (r.text(m, "integration", "model") != "rk4") r.fail("model.integration", "is not rk4");
  BicycleModelOptions& b = set.model.bicycle;
  // Physical bounds (beyond them no vehicle, and a simulation overflows to inf/NaN):
  // wheelbase <= 100 m, dt <= 60 s, |accelerations| <= 100 m/s^2, |steer| <= pi/2,
  // lateral speed floor in [1e-3, 1e3] m/s (tan(steer) divides by its square).
  b.wheelbase_m = r.bounded(m, "wheelbase_m", "model", 100.0, "m");
  b.dt_s = r.bounded(m, "dt_s", "model", 60.0, "s");
  const double horizon = r.number(m, "horizon", "model");
  if (horizon < 1 || horizon > 1e6 || horizon != std::floor(horizon)) r.fail("model.horizon", "is not a count >= 1");
  b.horizon = static_cast<std::size_t>(horizon);
  b.step_s = r.number(m, "step_s", "model");
  b.max_steer_rad = r.number(m, "max_steer_rad", "model");
  b.lateral_speed_floor_mps = r.bounded(m, "lateral_speed_floor_mps", "model", 1e3, "m/s");
  if (!(b.lateral_speed_floor_mps >= 1e-3)) r.fail("model.lateral_speed_floor_mps", "is below 0.001 m/s");
  const double per_octave = r.number(m, "speed_knots_per_octave", "model");
  if (per_octave != std::floor(per_octave) || per_octave < 1 || per_octave > 4096) {
    r.fail("model.speed_knots_per_octave", "is not a power of two in [1, 4096]");
  }
  set.model.speed_knots_per_octave = static_cast<int>(per_octave);
  if (const std::string p = set.model.validate(); !p.empty()) r.fail("model", p);
  // Materialising simulates about horizon * dt_s / step_s sub-steps per profile: bounded
  // so that a file cannot ask for a practically endless simulation.
  if (static_cast<double>(b.horizon) * std::ceil(b.dt_s / b.step_s) > 1e7) {
    r.fail("model", "horizon * dt_s / step_s is more than 1e7 sub-steps per trajectory");
  }

  const json& profiles = r.at(doc, "profiles", "");
  if (!profiles.is_array()) r.fail("profiles", "is not an array");
  for (std::size_t i = 0; i < profiles.size(); ++i) {
    const std::string field = "profiles[" + std::to_string(i) + "]";
    const json& pj = profiles[i];
    ControlProfile p;
    const std::string steering = r.text(pj, "steering", field);
    if (steering == "lateral_accel") p.input = SteeringInput::kLateralAccel;
    else if (steering == "steer_angle") p.input = SteeringInput::kSteerAngle;
    else r.fail(field + ".steering", "'" + steering + "' is not lateral_accel or steer_angle");
    const char* steer_key = p.input == SteeringInput::kLateralAccel ? "lateral_accel_mps2" : "steer_rad";
    const json& segments = r.at(pj, "segments", field);
    if (!segments.is_array()) r.fail(field + ".segments", "is not an array");
    for (std::size_t s = 0; s < segments.size(); ++s) {
      const std::string sf = field + ".segments[" + std::to_string(s) + "]";
      const bool lateral = p.input == SteeringInput::kLateralAccel;
      p.segments.push_back({r.number(segments[s], "until_s", sf),
                            r.bounded(segments[s], steer_key, sf, lateral ? 100.0 : 1.5707963267948966,
                                      lateral ? "m/s^2" : "rad"),
                            r.bounded(segments[s], "accel_mps2", sf, 100.0, "m/s^2")});
    }
    if (const std::string problem = p.validate(); !problem.empty()) r.fail(field, problem);
    set.profiles.push_back(std::move(p));
  }

  const json& fixed = r.at(doc, "fixed", "");
  if (!fixed.is_array()) r.fail("fixed", "is not an array");
  // Every trajectory's length is checked before reserving: the horizon comes from the
  // file (up to 1e6), and F empty lists must not reserve F * horizon points.
  for (std::size_t k = 0; k < fixed.size(); ++k) {
    if (!fixed[k].is_array() || fixed[k].size() != b.horizon) {
      r.fail("fixed[" + std::to_string(k) + "]",
             "is not a list of " + std::to_string(b.horizon) + " points (the model's horizon)");
    }
  }
  std::vector<float> xy;
  xy.reserve(fixed.size() * b.horizon * 2);
  for (std::size_t k = 0; k < fixed.size(); ++k) {
    const std::string field = "fixed[" + std::to_string(k) + "]";
    for (std::size_t t = 0; t < b.horizon; ++t) {
      const json& point = fixed[k][t];
      if (!point.is_array() || point.size() != 2 || !point[0].is_number() || !point[1].is_number()) {
        r.fail(field + "[" + std::to_string(t) + "]", "is not a point [x, y]");
      }
      for (int c = 0; c < 2; ++c) {
        const double v = point[c].get<double>();
        if (!std::isfinite(v) || std::abs(v) > 3.4e38) {
          r.fail(field + "[" + std::to_string(t) + "]", "holds a non-finite value");
        }
        xy.push_back(static_cast<float>(v));
      }
    }
  }
  if (!set.hybrid && !fixed.empty()) r.fail("fixed", "a dynamic set has no fixed part");
  set.fixed = TrajectorySet(fixed.size(), b.horizon, std::move(xy));
  return set;
}

json parse_document(const std::filesystem::path& path) {
  const std::string where = path.string();
  const std::string text = io::read_file(path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(located(where, std::string("not valid JSON: ") + e.what()));
  } catch (const json::out_of_range& e) {
    throw InputError(located(where, io::json_number_overflow_message(text, e)));
  }
}

}  // namespace

void write_dynamic_set(const std::filesystem::path& path, const DynamicSet& set) {
  io::write_text_atomic(path, dynamic_set_json(set).dump() + "\n");
}

DynamicSet read_dynamic_set(const std::filesystem::path& path) {
  return dynamic_set_from_json(parse_document(path), Reader(path.string()));
}

void write_speed_conditioned_set(const std::filesystem::path& path, const SpeedConditionedSet& set) {
  detail::throw_if_invalid(path.string(), set.validate());
  json bins = json::array();
  for (const DynamicSet& b : set.bins) bins.push_back(dynamic_set_json(b));
  const json doc = {{"format", kSpeedFormat},
                    {"version", kVersion},
                    {"family", bin_family_name(set.family)},
                    {"epsilon_m", set.epsilon_m},
                    {"overlap_mps", set.overlap_mps},
                    {"edges_mps", set.edges_mps},
                    {"bins", bins}};
  io::write_text_atomic(path, doc.dump() + "\n");
}

SpeedConditionedSet read_speed_conditioned_set(const std::filesystem::path& path) {
  const json doc = parse_document(path);
  const Reader r(path.string());
  if (doc.is_object() && doc.contains("format") && doc["format"] == kFormat) {
    return SpeedConditionedSet::from_dynamic_set(dynamic_set_from_json(doc, r));
  }
  if (r.text(doc, "format", "") != kSpeedFormat) {
    r.fail("format", "is not \"" + std::string(kSpeedFormat) + "\" or \"" + std::string(kFormat) + "\"");
  }
  if (r.number(doc, "version", "") != kVersion) r.fail("version", "unsupported (this reader knows 1)");
  SpeedConditionedSet set;
  const std::string family = r.text(doc, "family", "");
  const auto parsed = parse_bin_family(family);
  if (!parsed) r.fail("family", "'" + family + "' is not fixed or hybrid");
  set.family = *parsed;
  set.epsilon_m = r.number(doc, "epsilon_m", "");
  set.overlap_mps = r.number(doc, "overlap_mps", "");
  const json& edges = r.at(doc, "edges_mps", "");
  if (!edges.is_array()) r.fail("edges_mps", "is not an array");
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (!edges[i].is_number()) r.fail("edges_mps[" + std::to_string(i) + "]", "is not a number");
    set.edges_mps.push_back(edges[i].get<double>());
  }
  const json& bins = r.at(doc, "bins", "");
  if (!bins.is_array()) r.fail("bins", "is not an array");
  for (std::size_t b = 0; b < bins.size(); ++b) {
    set.bins.push_back(dynamic_set_from_json(bins[b], r.within("bins[" + std::to_string(b) + "]")));
  }
  // Edge order, counts, empty bins and horizons: the set's own rules, named by field.
  if (const std::string problem = set.validate(); !problem.empty()) throw InputError(located(path.string(), problem));
  return set;
}

}  // namespace covernet::trajset
