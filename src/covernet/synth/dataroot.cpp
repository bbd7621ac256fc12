#include "covernet/synth/dataroot.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/geometry/quaternion.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/synth/detail/map_expansion.hpp"
#include "covernet/synth/detail/drivable_mask.hpp"
#include "covernet/synth/detail/overview_png.hpp"
#include "covernet/core/random.hpp"
#include "covernet/synth/detail/token.hpp"
#include "covernet/viz/canvas.hpp"

namespace covernet::synth {

using geometry::Pose2;
using geometry::Vec2;
using nlohmann::ordered_json;

namespace {

constexpr std::int64_t kFirstTimestamp_us = 1'600'000'000'000'000;  // 2020-09-13
constexpr std::int64_t kSceneSpacing_us = 3'600'000'000;             // scenes an hour apart
constexpr std::int64_t kSampleDt_us = 500'000;                       // 2 Hz key frames

// The nuScenes category and attribute vocabularies (as in v1.0).
constexpr const char* kCategories[] = {
    "human.pedestrian.adult", "human.pedestrian.child", "human.pedestrian.wheelchair",
    "human.pedestrian.stroller", "human.pedestrian.personal_mobility", "human.pedestrian.police_officer",
    "human.pedestrian.construction_worker", "animal", "vehicle.car", "vehicle.motorcycle",
    "vehicle.bicycle", "vehicle.bus.bendy", "vehicle.bus.rigid", "vehicle.truck", "vehicle.construction",
    "vehicle.emergency.ambulance", "vehicle.emergency.police", "vehicle.trailer", "movable_object.barrier",
    "movable_object.trafficcone", "movable_object.pushable_pullable", "movable_object.debris",
    "static_object.bicycle_rack"};
constexpr const char* kAttributes[] = {"vehicle.moving", "vehicle.stopped", "vehicle.parked",
                                       "cycle.with_rider", "cycle.without_rider",
                                       "pedestrian.sitting_lying_down", "pedestrian.standing",
                                       "pedestrian.moving"};
constexpr const char* kVisibility[] = {"v0-40", "v40-60", "v60-80", "v80-100"};

// Shortest round-trip decimal of a double: deterministic on every platform.
void put_number(std::string& out, double v) {
  std::array<char, 32> buf;
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  if (ec != std::errc()) throw std::logic_error("put_number: to_chars failed");
  std::string_view text(buf.data(), static_cast<std::size_t>(end - buf.data()));
  out.append(text);
  // JSON readers take "3" as an integer; keep floats floats, as the real tables do.
  if (text.find_first_of(".en") == std::string_view::npos) out.append(".0");
}
double round_mm(double v) { return std::round(v * 1000.0) / 1000.0; }

void put_string(std::string& out, const std::string& key, const std::string& value, bool comma = true) {
  out.append("\"").append(key).append("\": \"").append(value).append(comma ? "\", " : "\"");
}
void put_array(std::string& out, const std::string& key, std::initializer_list<double> values) {
  out.append("\"").append(key).append("\": [");
  bool first = true;
  for (const double v : values) {
    if (!first) out.append(", ");
    put_number(out, v);
    first = false;
  }
  out.append("], ");
}

std::string category_token(std::uint64_t seed, const std::string& name) {
  for (std::size_t i = 0; i < std::size(kCategories); ++i) {
    if (name == kCategories[i]) return make_token(seed, "category", i);
  }
  throw std::logic_error("category_token: unknown category " + name);
}
std::string attribute_token(std::uint64_t seed, const std::string& name) {
  for (std::size_t i = 0; i < std::size(kAttributes); ++i) {
    if (name == kAttributes[i]) return make_token(seed, "attribute", i);
  }
  throw std::logic_error("attribute_token: unknown attribute " + name);
}

std::string attribute_of(const AgentTrack& t, std::size_t sample) {
  const bool moving = t.speed_mps[sample] > 0.3f;
  switch (t.kind) {
    case AgentKind::kDrivingVehicle:
      if (t.category == "vehicle.bicycle" || t.category == "vehicle.motorcycle") return "cycle.with_rider";
      return moving ? "vehicle.moving" : "vehicle.stopped";
    case AgentKind::kParkedVehicle: return "vehicle.parked";
    case AgentKind::kPedestrian: return moving ? "pedestrian.moving" : "pedestrian.standing";
    case AgentKind::kStaticObject: return {};
  }
  return {};
}

ordered_json quaternion_json(double yaw) {
  const geometry::Quaternion q = geometry::Quaternion::from_yaw(yaw);
  return {q.w, q.x, q.y, q.z};
}

void write_json(const std::filesystem::path& path, const ordered_json& value) {
  io::write_text_atomic(path, value.dump(1) + "\n");
}

}  // namespace

std::string scene_name(int index) {
  std::string digits = std::to_string(index);
  if (digits.size() < 4) digits.insert(0, 4 - digits.size(), '0');
  return "synth-" + digits;
}
std::string map_name(int index) { return "synth-city-" + std::to_string(index); }

bool is_val_scene(int index, int scenes, double val_fraction) {
  if (val_fraction <= 0.0) return false;
  const auto bucket = [&](int i) { return static_cast<long long>(std::floor(i * val_fraction + 1e-9)); };
  if (scenes >= 2 && bucket(scenes) == 0) return index == scenes - 1;  // at least one val scene
  return bucket(index + 1) > bucket(index);
}

std::vector<SceneSplit> scene_splits(int scenes, double val_fraction, double select_fraction) {
  std::vector<SceneSplit> out(static_cast<std::size_t>(std::max(scenes, 0)), SceneSplit::kTrain);
  int others = 0;
  for (int i = 0; i < scenes; ++i) {
    if (is_val_scene(i, scenes, val_fraction)) {
      out[static_cast<std::size_t>(i)] = SceneSplit::kVal;
    } else {
      ++others;
    }
  }
  int j = 0;  // index among the scenes that are not val
  for (int i = 0; i < scenes; ++i) {
    if (out[static_cast<std::size_t>(i)] == SceneSplit::kVal) continue;
    if (is_val_scene(j++, others, select_fraction)) out[static_cast<std::size_t>(i)] = SceneSplit::kSelect;
  }
  return out;
}

std::uint64_t map_seed(std::uint64_t seed, int index) { return derive_seed(seed, 1, static_cast<std::uint64_t>(index)); }
std::uint64_t scene_seed(std::uint64_t seed, int index) { return derive_seed(seed, 2, static_cast<std::uint64_t>(index)); }

bool prediction_eligible(const AgentTrack& track, int sample, const RoadMap& map) {
  if (track.category.rfind("vehicle.", 0) != 0) return false;
  const int n = static_cast<int>(track.poses.size());
  if (sample < 1 || sample + kFutureSamples >= n) return false;
  const Vec2 p0 = track.poses[static_cast<std::size_t>(sample)].position;
  double farthest = 0.0;
  for (int k = 1; k <= kFutureSamples; ++k) {
    farthest = std::max(farthest, (track.poses[static_cast<std::size_t>(sample + k)].position - p0).norm());
  }
  return farthest >= kMinMotion_m && map.on_drivable(p0);
}

std::string SynthOptions::validate() const {
  if (out.empty()) return "out is empty";
  if (version.empty() || version.find('/') != std::string::npos) return "version = '" + version + "' must be a plain folder name";
  if (scenes < 1 || scenes > 100000) return "scenes = " + std::to_string(scenes) + " must be in [1, 100000]";
  if (maps < 1 || maps > 64) return "maps = " + std::to_string(maps) + " must be in [1, 64]";
  if (!(val_fraction >= 0.0 && val_fraction <= 1.0)) return "val_fraction = " + std::to_string(val_fraction) + " must be in [0, 1]";
  if (!(select_fraction >= 0.0 && select_fraction < 1.0)) {
    return "select_fraction = " + std::to_string(select_fraction) + " must be in [0, 1)";
  }
  if (!(mask_resolution_m_per_px >= 0.05 && mask_resolution_m_per_px <= 10.0))
    return "mask_resolution_m_per_px = " + std::to_string(mask_resolution_m_per_px) + " must be in [0.05, 10]";
  if (std::string p = map.validate(); !p.empty()) return "map." + p;
  if (std::string p = traffic.validate(); !p.empty()) return "traffic." + p;
  if ((!overview_png.empty() || !overview_dir.empty()) && !viz::pictures_available()) {
    return std::string("overview pictures were asked for, but ") + viz::kNoPicturesReason +
           "; leave out the overview options or rebuild with libcairo2-dev";
  }
  return {};
}

SynthSummary generate_dataroot(const SynthOptions& o) {
  if (const std::string problem = o.validate(); !problem.empty()) throw InputError("synth: " + problem);
  const auto start = std::chrono::steady_clock::now();
  namespace fs = std::filesystem;
  const fs::path tables = o.out / o.version;
  fs::create_directories(tables);
  fs::create_directories(o.out / "maps" / "expansion");
  fs::create_directories(o.out / "maps" / "prediction");
  if (!o.overview_dir.empty()) fs::create_directories(o.overview_dir);
  const std::uint64_t seed = o.seed;
  SynthSummary summary;
  summary.scenes = o.scenes;
  summary.maps = std::min(o.maps, o.scenes);

  // Maps.
  std::vector<RoadMap> maps;
  ordered_json map_table = ordered_json::array();
  for (int m = 0; m < summary.maps; ++m) {
    maps.push_back(build_road_map(o.map, map_seed(seed, m), map_name(m)));
    write_json(o.out / "maps" / "expansion" / (map_name(m) + ".json"), map_expansion_json(maps.back(), map_seed(seed, m)));
    const std::string token = make_token(seed, "map", static_cast<std::uint64_t>(m));
    if (o.write_map_masks) write_drivable_mask_png(maps.back(), o.out / "maps" / (token + ".png"), o.mask_resolution_m_per_px);
    ordered_json logs = ordered_json::array();
    for (int s = m; s < o.scenes; s += summary.maps) logs.push_back(make_token(seed, "log", static_cast<std::uint64_t>(s)));
    map_table.push_back({{"category", "semantic_prior"}, {"token", token},
                         {"filename", "maps/" + token + ".png"}, {"log_tokens", logs}});
  }

  // Vocabulary tables.
  ordered_json category = ordered_json::array(), attribute = ordered_json::array(), visibility = ordered_json::array();
  for (std::size_t i = 0; i < std::size(kCategories); ++i)
    category.push_back({{"token", make_token(seed, "category", i)}, {"name", kCategories[i]}, {"description", ""}});
  for (std::size_t i = 0; i < std::size(kAttributes); ++i)
    attribute.push_back({{"token", make_token(seed, "attribute", i)}, {"name", kAttributes[i]}, {"description", ""}});
  for (std::size_t i = 0; i < std::size(kVisibility); ++i)
    visibility.push_back({{"token", std::to_string(i + 1)}, {"level", kVisibility[i]}, {"description", ""}});
  const std::string sensor_token = make_token(seed, "sensor", 0);
  ordered_json sensor = ordered_json::array({{{"token", sensor_token}, {"channel", "LIDAR_TOP"}, {"modality", "lidar"}}});

  ordered_json log = ordered_json::array(), scene = ordered_json::array(), sample = ordered_json::array(),
               sample_data = ordered_json::array(), ego_pose = ordered_json::array(),
               calibrated = ordered_json::array(), instance = ordered_json::array();
  ordered_json prediction = ordered_json::object();
  ordered_json split_train = ordered_json::array(), split_val = ordered_json::array(),
               split_select = ordered_json::array();
  const std::vector<SceneSplit> splits = scene_splits(o.scenes, o.val_fraction, o.select_fraction);
  std::uint64_t sample_index = 0, annotation_index = 0, instance_index = 0;

  Progress progress("synth scenes", static_cast<std::uint64_t>(o.scenes), o.show_progress);
  // sample_annotation.json is streamed (it reaches GBs at scale); the rest is kept.
  io::write_file_atomic(tables / "sample_annotation.json", [&](std::ostream& stream) {
    stream << "[";
    bool first_record = true;
    std::string line;
    for (int s = 0; s < o.scenes; ++s) {
      const RoadMap& map = maps[static_cast<std::size_t>(s % summary.maps)];
      SceneTracks tracks = simulate_scene(map, o.traffic, scene_seed(seed, s));
      for (AgentTrack& t : tracks.agents) {  // what the tables hold, what the split is judged on
        for (Pose2& p : t.poses) p.position = {round_mm(p.position.x), round_mm(p.position.y)};
      }
      const std::string name = scene_name(s);
      const std::string scene_token = make_token(seed, "scene", static_cast<std::uint64_t>(s));
      const std::string log_token = make_token(seed, "log", static_cast<std::uint64_t>(s));
      const std::string calib_token = make_token(seed, "calibrated_sensor", static_cast<std::uint64_t>(s));
      const std::size_t n = static_cast<std::size_t>(tracks.n_samples);
      std::vector<std::string> sample_tokens(n);
      for (std::size_t k = 0; k < n; ++k) sample_tokens[k] = make_token(seed, "sample", sample_index + k);
      log.push_back({{"token", log_token}, {"logfile", ""}, {"vehicle", "synth-ego"},
                     {"date_captured", "2020-09-13"}, {"location", map.name}});
      scene.push_back({{"token", scene_token}, {"log_token", log_token}, {"nbr_samples", n},
                       {"first_sample_token", sample_tokens.front()}, {"last_sample_token", sample_tokens.back()},
                       {"name", name},
                       {"description", "synthetic, seed " + std::to_string(seed) + ", " + map.name}});
      calibrated.push_back({{"token", calib_token}, {"sensor_token", sensor_token}, {"translation", {0.0, 0.0, 0.0}},
                            {"rotation", {1.0, 0.0, 0.0, 0.0}}, {"camera_intrinsic", ordered_json::array()}});
      const std::int64_t t0 = kFirstTimestamp_us + static_cast<std::int64_t>(s) * kSceneSpacing_us;
      for (std::size_t k = 0; k < n; ++k) {
        const std::int64_t ts = t0 + static_cast<std::int64_t>(k) * kSampleDt_us;
        const std::string prev = k ? sample_tokens[k - 1] : "", next = k + 1 < n ? sample_tokens[k + 1] : "";
        sample.push_back({{"token", sample_tokens[k]}, {"timestamp", ts}, {"prev", prev}, {"next", next},
                          {"scene_token", scene_token}});
        const std::string ego_token = make_token(seed, "ego_pose", sample_index + k);
        const Pose2& ego = tracks.ego_poses[k];
        ego_pose.push_back({{"token", ego_token}, {"timestamp", ts}, {"rotation", quaternion_json(ego.yaw_rad)},
                            {"translation", {round_mm(ego.position.x), round_mm(ego.position.y), 0.0}}});
        const auto sd = [&](std::size_t j) { return make_token(seed, "sample_data", sample_index + j); };
        sample_data.push_back({{"token", sd(k)}, {"sample_token", sample_tokens[k]}, {"ego_pose_token", ego_token},
                               {"calibrated_sensor_token", calib_token}, {"timestamp", ts}, {"fileformat", "pcd"},
                               {"is_key_frame", true}, {"height", 0}, {"width", 0},
                               {"filename", "samples/LIDAR_TOP/" + name + "__LIDAR_TOP__" + std::to_string(ts) + ".pcd.bin"},
                               {"prev", k ? sd(k - 1) : ""}, {"next", k + 1 < n ? sd(k + 1) : ""}});
      }
      ordered_json tokens = ordered_json::array();
      for (const AgentTrack& t : tracks.agents) {
        const std::string instance_token = make_token(seed, "instance", instance_index++);
        const std::string cat = category_token(seed, t.category);
        const auto ann = [&](std::size_t k) { return make_token(seed, "sample_annotation", annotation_index + k); };
        instance.push_back({{"token", instance_token}, {"category_token", cat}, {"nbr_annotations", n},
                            {"first_annotation_token", ann(0)}, {"last_annotation_token", ann(n - 1)}});
        for (std::size_t k = 0; k < n; ++k) {
          const Pose2& p = t.poses[k];
          const geometry::Quaternion q = geometry::Quaternion::from_yaw(p.yaw_rad);
          line.clear();
          line.append(first_record ? "\n{" : ",\n{");
          first_record = false;
          put_string(line, "token", ann(k));
          put_string(line, "sample_token", sample_tokens[k]);
          put_string(line, "instance_token", instance_token);
          put_string(line, "visibility_token", "4");
          const std::string attr = attribute_of(t, k);
          line.append(attr.empty() ? "\"attribute_tokens\": [], " : "\"attribute_tokens\": [\"" + attribute_token(seed, attr) + "\"], ");
          put_array(line, "translation", {p.position.x, p.position.y, round_mm(0.5 * t.height_m)});
          put_array(line, "size", {round_mm(t.width_m), round_mm(t.length_m), round_mm(t.height_m)});
          put_array(line, "rotation", {q.w, q.x, q.y, q.z});
          put_string(line, "prev", k ? ann(k - 1) : "");
          put_string(line, "next", k + 1 < n ? ann(k + 1) : "");
          line.append("\"num_lidar_pts\": 0, \"num_radar_pts\": 0}");
          stream << line;
          if (prediction_eligible(t, static_cast<int>(k), map)) tokens.push_back(instance_token + "_" + sample_tokens[k]);
        }
        annotation_index += n;
      }
      switch (splits[static_cast<std::size_t>(s)]) {
        case SceneSplit::kVal:
          split_val.push_back(name);
          summary.val_samples += tokens.size();
          summary.val_scenes += 1;
          break;
        case SceneSplit::kSelect:
          split_select.push_back(name);
          summary.select_samples += tokens.size();
          summary.select_scenes += 1;
          break;
        case SceneSplit::kTrain:
          split_train.push_back(name);
          summary.train_samples += tokens.size();
          summary.train_scenes += 1;
          break;
      }
      summary.prediction_samples += tokens.size();
      prediction[name] = std::move(tokens);
      sample_index += n;
      if (!o.overview_png.empty() && s == 0) {
        write_overview_png(map, tracks, o.overview_png);
        summary.overviews.push_back(o.overview_png);
      }
      if (!o.overview_dir.empty()) {
        write_overview_png(map, tracks, o.overview_dir / (name + ".png"));
        summary.overviews.push_back(o.overview_dir / (name + ".png"));
      }
      progress.update(static_cast<std::uint64_t>(s + 1));
    }
    stream << "\n]\n";
  });
  progress.finish();

  write_json(tables / "category.json", category);
  write_json(tables / "attribute.json", attribute);
  write_json(tables / "visibility.json", visibility);
  write_json(tables / "sensor.json", sensor);
  write_json(tables / "calibrated_sensor.json", calibrated);
  write_json(tables / "log.json", log);
  write_json(tables / "map.json", map_table);
  write_json(tables / "scene.json", scene);
  write_json(tables / "sample.json", sample);
  write_json(tables / "sample_data.json", sample_data);
  write_json(tables / "ego_pose.json", ego_pose);
  write_json(tables / "instance.json", instance);
  write_json(o.out / "maps" / "prediction" / "prediction_scenes.json", prediction);
  ordered_json split_file = {{"train", split_train}};
  if (o.select_fraction > 0.0) split_file["train_val"] = split_select;  // absent: the file as before
  split_file["val"] = split_val;
  write_json(o.out / "maps" / "prediction" / "splits.json", split_file);

  summary.samples = sample_index;
  summary.annotations = annotation_index;
  summary.instances = instance_index;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace covernet::synth
