#include "covernet/synth/dataroot.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/geometry/quaternion.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::synth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* const kTables[] = {"category", "attribute", "visibility", "instance", "sensor",
                               "calibrated_sensor", "ego_pose", "log", "scene", "sample",
                               "sample_data", "sample_annotation", "map"};

json load(const fs::path& p) { return json::parse(io::read_file(p)); }

SynthOptions small_options(const fs::path& out, std::uint64_t seed) {
  SynthOptions o;
  o.out = out;
  o.scenes = 5;
  o.maps = 2;
  o.seed = seed;
  o.show_progress = false;
  o.mask_resolution_m_per_px = 0.5;  // small masks keep the test fast
  return o;
}

// One dataroot shared by the read-only tests.
const fs::path& dataroot() {
  static const fs::path dir = [] {
    const fs::path d = covernet::testing::temp_dir("synth_dataroot");
    generate_dataroot(small_options(d, 7));
    return d;
  }();
  return dir;
}

bool is_token(const std::string& t) {
  return t.size() == 32 && t.find_first_not_of("0123456789abcdef") == std::string::npos;
}

TEST(SynthOptions, ValidateNamesTheField) {
  SynthOptions o = small_options("x", 1);
  EXPECT_EQ(o.validate(), "");
  o.scenes = 0;
  EXPECT_NE(o.validate().find("scenes"), std::string::npos);
  o = small_options("x", 1);
  o.traffic.vehicles = 0;
  EXPECT_NE(o.validate().find("traffic.vehicles"), std::string::npos);
  EXPECT_THROW(generate_dataroot(o), InputError);
}

TEST(Split, ValSceneRuleSpreadsScenes) {
  int val = 0;
  for (int i = 0; i < 100; ++i) val += is_val_scene(i, 100, 0.2);
  EXPECT_EQ(val, 20);
  EXPECT_TRUE(is_val_scene(4, 10, 0.2));
  EXPECT_FALSE(is_val_scene(0, 10, 0.2));
  EXPECT_TRUE(is_val_scene(1, 2, 0.2));  // at least one val scene
  EXPECT_FALSE(is_val_scene(0, 1, 0.2));
}

TEST(Split, SelectionScenesAreHeldOutOfTheNonValScenes) {
  using S = SceneSplit;
  // val: scenes 4 and 9 (every fifth); of the other eight (0 1 2 3 5 6 7 8), every fourth
  // is train_val: the 4th and the 8th, scenes 3 and 8.
  EXPECT_EQ(scene_splits(10, 0.2, 0.25),
            (std::vector<S>{S::kTrain, S::kTrain, S::kTrain, S::kSelect, S::kVal, S::kTrain, S::kTrain, S::kTrain,
                            S::kSelect, S::kVal}));
  // Three scenes: at least one of each.
  EXPECT_EQ(scene_splits(3, 0.2, 0.2), (std::vector<S>{S::kTrain, S::kSelect, S::kVal}));
  // select_fraction 0: the old two-way split.
  EXPECT_EQ(scene_splits(3, 0.2, 0.0), (std::vector<S>{S::kTrain, S::kTrain, S::kVal}));
  SynthOptions o = small_options("x", 1);
  o.select_fraction = 1.0;
  EXPECT_NE(o.validate().find("select_fraction"), std::string::npos);
}

TEST(Dataroot, SelectFractionWritesADisjointTrainValSplit) {
  // Without select_fraction the split file is as before: train and val only.
  EXPECT_FALSE(load(dataroot() / "maps" / "prediction" / "splits.json").contains("train_val"));
  const fs::path d = covernet::testing::temp_dir("synth_select");
  SynthOptions o = small_options(d, 7);
  o.scenes = 3;
  o.select_fraction = 0.2;
  o.write_map_masks = false;
  const SynthSummary sum = generate_dataroot(o);
  const json splits = load(d / "maps" / "prediction" / "splits.json");
  EXPECT_EQ(splits, json::parse(R"({"train": ["synth-0000"], "train_val": ["synth-0001"], "val": ["synth-0002"]})"));
  EXPECT_EQ(sum.train_scenes, 1);
  EXPECT_EQ(sum.select_scenes, 1);
  EXPECT_EQ(sum.val_scenes, 1);
  const json pred = load(d / "maps" / "prediction" / "prediction_scenes.json");
  EXPECT_EQ(sum.select_samples, pred.at("synth-0001").size());
  EXPECT_EQ(sum.train_samples + sum.select_samples + sum.val_samples, sum.prediction_samples);
  fs::remove_all(d);
}

TEST(Dataroot, LayoutIsTheRealOnes) {
  const fs::path& d = dataroot();
  for (const char* t : kTables) EXPECT_TRUE(fs::exists(d / "v1.0-synth" / (std::string(t) + ".json"))) << t;
  EXPECT_TRUE(fs::exists(d / "maps" / "expansion" / "synth-city-0.json"));
  EXPECT_TRUE(fs::exists(d / "maps" / "expansion" / "synth-city-1.json"));
  EXPECT_TRUE(fs::exists(d / "maps" / "prediction" / "prediction_scenes.json"));
  EXPECT_TRUE(fs::exists(d / "maps" / "prediction" / "splits.json"));
  for (const json& m : load(d / "v1.0-synth" / "map.json")) EXPECT_TRUE(fs::exists(d / m["filename"].get<std::string>()));
}

// Every record carries exactly the fields of the real v1.0-mini tables, with the same
// JSON types (when the shared real dataroot is present).
TEST(Dataroot, RecordsHaveTheFieldsOfTheRealTables) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini/sample_annotation.json");
  const fs::path real = covernet::testing::shared_data() / "nuscenes-mini-real";
  for (const char* t : kTables) {
    const json a = load(dataroot() / "v1.0-synth" / (std::string(t) + ".json"));
    const json b = load(real / "v1.0-mini" / (std::string(t) + ".json"));
    ASSERT_FALSE(a.empty()) << t;
    for (const json& record : a) {
      ASSERT_EQ(record.size(), b[0].size()) << t;
      for (const auto& [key, value] : b[0].items()) {
        ASSERT_TRUE(record.contains(key)) << t << "." << key;
        const bool number = value.is_number() && record[key].is_number();
        EXPECT_TRUE(number || value.type() == record[key].type()) << t << "." << key;
      }
    }
  }
  const json ours = load(dataroot() / "maps" / "expansion" / "synth-city-0.json");
  const json theirs = load(real / "maps" / "expansion" / "boston-seaport.json");
  std::vector<std::string> a, b;
  for (const auto& [k, v] : ours.items()) a.push_back(k);
  for (const auto& [k, v] : theirs.items()) b.push_back(k);
  EXPECT_EQ(a, b);
  for (const char* layer : {"polygon", "node", "line", "lane", "lane_connector", "drivable_area", "ped_crossing",
                            "walkway", "road_divider", "lane_divider"}) {
    ASSERT_FALSE(ours[layer].empty()) << layer;
    for (const auto& [key, value] : theirs[layer][0].items()) EXPECT_TRUE(ours[layer][0].contains(key)) << layer << "." << key;
  }
}

TEST(Dataroot, TablesAreLinkedConsistently) {
  const fs::path t = dataroot() / "v1.0-synth";
  std::map<std::string, std::map<std::string, json>> by_token;
  for (const char* name : kTables) {
    for (const json& r : load(t / (std::string(name) + ".json"))) {
      const std::string token = r["token"];
      if (std::string(name) != "visibility") {
        EXPECT_TRUE(is_token(token)) << name << " " << token;
      }
      EXPECT_TRUE(by_token[name].emplace(token, r).second) << "duplicate token in " << name;
    }
  }
  auto exists = [&](const char* table, const json& token) {
    return token.is_string() && by_token[table].count(token.get<std::string>()) == 1;
  };
  auto link = [&](const char* table, const json& token) { return token == "" || exists(table, token); };
  for (const auto& [tok, scene] : by_token["scene"]) {
    EXPECT_TRUE(exists("log", scene["log_token"]));
    // Walk the scene's samples: first -> last by next, timestamps 0.5 s apart.
    std::string s = scene["first_sample_token"];
    int count = 0;
    std::int64_t last_ts = 0;
    std::string prev;
    while (!s.empty()) {
      const json& sample = by_token["sample"].at(s);
      EXPECT_EQ(sample["scene_token"], tok);
      EXPECT_EQ(sample["prev"], prev);
      if (count) {
        EXPECT_EQ(sample["timestamp"].get<std::int64_t>() - last_ts, 500000);
      }
      last_ts = sample["timestamp"];
      prev = s;
      s = sample["next"];
      ++count;
    }
    EXPECT_EQ(prev, scene["last_sample_token"]);
    EXPECT_EQ(count, scene["nbr_samples"].get<int>());
  }
  for (const auto& [tok, sd] : by_token["sample_data"]) {
    EXPECT_TRUE(exists("sample", sd["sample_token"]));
    EXPECT_TRUE(exists("ego_pose", sd["ego_pose_token"]));
    EXPECT_TRUE(exists("calibrated_sensor", sd["calibrated_sensor_token"]));
    EXPECT_TRUE(link("sample_data", sd["prev"]) && link("sample_data", sd["next"]));
    EXPECT_EQ(sd["timestamp"], by_token["sample"].at(sd["sample_token"])["timestamp"]);
  }
  for (const auto& [tok, cs] : by_token["calibrated_sensor"]) EXPECT_TRUE(exists("sensor", cs["sensor_token"]));
  for (const auto& [tok, m] : by_token["map"])
    for (const json& l : m["log_tokens"]) EXPECT_TRUE(exists("log", l));
  for (const auto& [tok, ann] : by_token["sample_annotation"]) {
    EXPECT_TRUE(exists("sample", ann["sample_token"]));
    EXPECT_TRUE(exists("instance", ann["instance_token"]));
    EXPECT_TRUE(exists("visibility", ann["visibility_token"]));
    for (const json& a : ann["attribute_tokens"]) EXPECT_TRUE(exists("attribute", a));
    EXPECT_TRUE(link("sample_annotation", ann["prev"]) && link("sample_annotation", ann["next"]));
    if (ann["next"] != "") {
      const json& next = by_token["sample_annotation"].at(ann["next"]);
      EXPECT_EQ(next["prev"], tok);
      EXPECT_EQ(next["instance_token"], ann["instance_token"]);
      EXPECT_EQ(by_token["sample"].at(ann["sample_token"])["next"], next["sample_token"]);
    }
    const auto& q = ann["rotation"];
    EXPECT_NEAR(q[0].get<double>() * q[0].get<double>() + q[3].get<double>() * q[3].get<double>(), 1.0, 1e-12);
  }
  for (const auto& [tok, inst] : by_token["instance"]) {
    EXPECT_TRUE(exists("category", inst["category_token"]));
    std::string a = inst["first_annotation_token"];
    int n = 0;
    std::string last;
    while (!a.empty()) {
      EXPECT_EQ(by_token["sample_annotation"].at(a)["instance_token"], tok);
      last = a;
      a = by_token["sample_annotation"].at(a)["next"];
      ++n;
    }
    EXPECT_EQ(n, inst["nbr_annotations"].get<int>());
    EXPECT_EQ(last, inst["last_annotation_token"]);
  }
}

TEST(Dataroot, MapExpansionIsSelfConsistent) {
  for (const char* name : {"synth-city-0", "synth-city-1"}) {
    const json m = load(dataroot() / "maps" / "expansion" / (std::string(name) + ".json"));
    std::set<std::string> nodes, polygons, lines, lanes;
    for (const json& n : m["node"]) nodes.insert(n["token"].get<std::string>());
    for (const json& p : m["polygon"]) {
      polygons.insert(p["token"].get<std::string>());
      Polygon poly;
      for (const json& t : p["exterior_node_tokens"]) ASSERT_TRUE(nodes.count(t.get<std::string>()));
      EXPECT_GE(p["exterior_node_tokens"].size(), 3u);
    }
    for (const json& l : m["line"]) {
      lines.insert(l["token"].get<std::string>());
      for (const json& t : l["node_tokens"]) EXPECT_TRUE(nodes.count(t.get<std::string>()));
    }
    for (const char* layer : {"lane", "lane_connector", "ped_crossing", "walkway"})
      for (const json& r : m[layer]) EXPECT_TRUE(polygons.count(r["polygon_token"].get<std::string>())) << layer;
    for (const json& t : m["drivable_area"][0]["polygon_tokens"]) EXPECT_TRUE(polygons.count(t.get<std::string>()));
    for (const json& r : m["lane"]) {
      EXPECT_TRUE(lines.count(r["from_edge_line_token"].get<std::string>()));
      EXPECT_TRUE(lines.count(r["to_edge_line_token"].get<std::string>()));
      lanes.insert(r["token"].get<std::string>());
    }
    for (const json& r : m["lane_connector"]) lanes.insert(r["token"].get<std::string>());
    std::set<std::string> arc_keys, conn_keys;
    for (const auto& [k, v] : m["arcline_path_3"].items()) {
      arc_keys.insert(k);
      for (const json& a : v) EXPECT_TRUE(a["shape"] == "LSR" || a["shape"] == "LSL" || a["shape"] == "RSR");
    }
    for (const auto& [k, v] : m["connectivity"].items()) {
      conn_keys.insert(k);
      for (const json& t : v["outgoing"]) EXPECT_TRUE(lanes.count(t.get<std::string>()));
      for (const json& t : v["incoming"]) EXPECT_TRUE(lanes.count(t.get<std::string>()));
    }
    EXPECT_EQ(arc_keys, lanes);
    EXPECT_EQ(conn_keys, lanes);
  }
}

// The split: eligible tokens re-checked from the tables, and the train/val file covers
// every scene once.
TEST(Dataroot, PredictionSplitFollowsTheChallengeRules) {
  const fs::path t = dataroot() / "v1.0-synth";
  const json pred = load(dataroot() / "maps" / "prediction" / "prediction_scenes.json");
  const json splits = load(dataroot() / "maps" / "prediction" / "splits.json");
  std::map<std::string, std::string> category_name, instance_category;
  for (const json& c : load(t / "category.json")) category_name[c["token"]] = c["name"];
  for (const json& i : load(t / "instance.json")) instance_category[i["token"]] = category_name[i["category_token"]];
  std::map<std::pair<std::string, std::string>, json> ann;  // (instance, sample) -> record
  std::map<std::string, json> by_token;
  for (const json& a : load(t / "sample_annotation.json")) {
    ann[{a["instance_token"], a["sample_token"]}] = a;
    by_token[a["token"]] = a;
  }
  std::set<std::string> split_scenes;
  for (const char* s : {"train", "val"})
    for (const json& name : splits[s]) {
      EXPECT_TRUE(split_scenes.insert(name.get<std::string>()).second);
    }
  EXPECT_EQ(split_scenes.size(), 5u);
  EXPECT_EQ(splits["val"].size(), 1u);
  std::size_t total = 0;
  for (const auto& [scene, tokens] : pred.items()) {
    EXPECT_TRUE(split_scenes.count(scene));
    for (const json& tok : tokens) {
      const std::string s = tok;
      const std::string instance = s.substr(0, 32), sample = s.substr(33);
      ASSERT_EQ(s[32], '_');
      EXPECT_EQ(instance_category[instance].rfind("vehicle.", 0), 0u);
      const json& a = ann.at({instance, sample});
      EXPECT_NE(a["prev"], "");  // a past annotation
      json f = a;
      double farthest = 0.0;
      for (int k = 0; k < 12; ++k) {
        ASSERT_NE(f["next"], "") << "less than 6 s of future";
        f = by_token.at(f["next"]);
        farthest = std::max(farthest, std::hypot(f["translation"][0].get<double>() - a["translation"][0].get<double>(),
                                                 f["translation"][1].get<double>() - a["translation"][1].get<double>()));
      }
      EXPECT_GE(farthest, 3.4);
      ++total;
    }
  }
  EXPECT_GT(total, 5u * 200u);  // a few hundred per scene
}

TEST(Dataroot, SameSeedIsByteIdenticalOtherSeedDiffers) {
  const fs::path a = covernet::testing::temp_dir("synth_same_a"), b = covernet::testing::temp_dir("synth_same_b"),
                 c = covernet::testing::temp_dir("synth_other");
  SynthOptions oa = small_options(a, 7), ob = small_options(b, 7), oc = small_options(c, 8);
  oa.scenes = ob.scenes = oc.scenes = 2;
  generate_dataroot(oa);
  generate_dataroot(ob);
  generate_dataroot(oc);
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), a);
    EXPECT_EQ(io::read_file(a / rel), io::read_file(b / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 13u + 2u + 2u + 2u);  // tables, expansions, masks, split files
  EXPECT_NE(io::read_file(a / "v1.0-synth" / "sample_annotation.json"), io::read_file(c / "v1.0-synth" / "sample_annotation.json"));
  EXPECT_NE(io::read_file(a / "maps" / "expansion" / "synth-city-0.json"), io::read_file(c / "maps" / "expansion" / "synth-city-0.json"));
}

}  // namespace
}  // namespace covernet::synth
