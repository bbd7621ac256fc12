#pragma once
// A tiny, hand-made nuScenes dataroot for tests: one scene of six samples (timestamps
// 0, 0.5, 1.0, 3.0, 3.5, 4.0 s: a 2 s gap between samples 2 and 3), one car annotated in
// every sample, on map "boston-seaport". Tests may edit the tables before writing them
// to break one thing at a time.
//
// Car: positions (x, y) = (0,0) (5,0) (11,1) (30,1) (36,1) (43,1) m;
//      yaws 0, 0.1, 0.3, 0.3, 3.1, -3.1 rad (the last step wraps across pi).

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

namespace covernet::testing {

inline std::string tiny_token(char kind, int i) {
  // 32 hex digits: a kind letter (a-f) and a counter, zero padded.
  std::string s(32, '0');
  s[0] = kind;
  const std::string n = std::to_string(i);
  s.replace(32 - n.size(), n.size(), n);
  return s;
}

struct TinyWorld {
  std::map<std::string, nlohmann::json> tables;
  static constexpr std::int64_t kT0Us = 1532402927647951;
  static constexpr double kTimesS[6] = {0.0, 0.5, 1.0, 3.0, 3.5, 4.0};
  static constexpr double kX[6] = {0, 5, 11, 30, 36, 43};
  static constexpr double kY[6] = {0, 0, 1, 1, 1, 1};
  static constexpr double kYaw[6] = {0.0, 0.1, 0.3, 0.3, 3.1, -3.1};

  static std::string sample(int i) { return tiny_token('b', i); }
  static std::string annotation(int i) { return tiny_token('c', i); }
  static std::string instance() { return tiny_token('d', 0); }
  static std::string agent(int i) { return instance() + "_" + sample(i); }

  TinyWorld() {
    using nlohmann::json;
    const std::string category = tiny_token('a', 1), log = tiny_token('a', 2),
                      scene = tiny_token('a', 3), map = tiny_token('a', 4);
    tables["category"] = json::array({{{"token", category}, {"name", "vehicle.car"}, {"description", ""}}});
    tables["log"] = json::array({{{"token", log}, {"logfile", ""}, {"vehicle", ""},
                                  {"date_captured", "2018-08-01"}, {"location", "boston-seaport"}}});
    tables["map"] = json::array({{{"token", map}, {"category", "semantic_prior"},
                                  {"filename", "maps/x.png"}, {"log_tokens", {log}}}});
    tables["scene"] = json::array({{{"token", scene}, {"log_token", log}, {"nbr_samples", 6},
                                    {"first_sample_token", sample(0)}, {"last_sample_token", sample(5)},
                                    {"name", "scene-a"}, {"description", "tiny"}}});
    json samples = json::array(), anns = json::array();
    for (int i = 0; i < 6; ++i) {
      samples.push_back({{"token", sample(i)},
                         {"timestamp", kT0Us + static_cast<std::int64_t>(kTimesS[i] * 1e6)},
                         {"prev", i > 0 ? sample(i - 1) : ""},
                         {"next", i < 5 ? sample(i + 1) : ""},
                         {"scene_token", scene}});
      anns.push_back({{"token", annotation(i)}, {"sample_token", sample(i)},
                      {"instance_token", instance()}, {"visibility_token", "4"},
                      {"attribute_tokens", json::array()},
                      {"translation", {kX[i], kY[i], 0.5}}, {"size", {1.9, 4.5, 1.6}},
                      {"rotation", {std::cos(kYaw[i] / 2), 0.0, 0.0, std::sin(kYaw[i] / 2)}},
                      {"prev", i > 0 ? annotation(i - 1) : ""},
                      {"next", i < 5 ? annotation(i + 1) : ""},
                      {"num_lidar_pts", 1}, {"num_radar_pts", 0}});
    }
    tables["sample"] = samples;
    tables["sample_annotation"] = anns;
    tables["instance"] = json::array({{{"token", instance()}, {"category_token", category},
                                       {"nbr_annotations", 6},
                                       {"first_annotation_token", annotation(0)},
                                       {"last_annotation_token", annotation(5)}}});
    tables["ego_pose"] = json::array({{{"token", tiny_token('e', 0)}, {"timestamp", kT0Us},
                                       {"rotation", {1.0, 0.0, 0.0, 0.0}},
                                       {"translation", {0.0, 0.0, 0.0}}}});
  }

  // Writes DIR/v1.0-tiny/<table>.json for every table.
  void write(const std::filesystem::path& dataroot) const {
    const auto dir = dataroot / "v1.0-tiny";
    std::filesystem::create_directories(dir);
    for (const auto& [name, records] : tables) {
      std::ofstream(dir / (name + ".json")) << records.dump(1);
    }
  }
};

}  // namespace covernet::testing
