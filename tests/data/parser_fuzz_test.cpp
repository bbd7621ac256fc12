// Seeded mutation tests of the nuScenes readers (tables, the streaming JSON record
// reader, map expansion, prediction splits), run in the normal suite and under
// ASan/UBSan (`scripts/test --sanitize-parsers`): every mutation of a small valid file
// either loads or fails with an InputError naming the file and where in it — never a
// crash, a hang, another exception type or an unbounded allocation. What loads is then
// used (the helper walks every annotation's past and future, the map answers queries),
// and NaN never reaches a model input. Regression inputs for what the mutations found
// follow the fuzz tests.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "../support/input_error.hpp"
#include "../io/mutation_fuzz.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/agent_sample.hpp"
#include "covernet/data/nuscenes/detail/json_records.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/spatial_index.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/io/atomic_file.hpp"
#include "tiny_dataroot.hpp"

namespace covernet::data::nuscenes {
namespace {

namespace fs = std::filesystem;
namespace fuzz = covernet::testing::fuzz;
using covernet::testing::TinyWorld;
using nlohmann::json;

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string error_of(const std::function<void()>& f) {
  return testing::input_error_of([&] { f(); }, "(no error)");
}

// What a loaded dataroot must give a model: finite values only (NaN -> 0 + a flag).
void use_tables(const Tables& t) {
  const PredictHelper helper(t);
  for (std::size_t a = 0; a < t.sample_annotation.size(); ++a) {
    const AgentSample s = helper.agent_sample(static_cast<RecordIndex>(a));
    const ModelKinematics k = model_input_kinematics(s);
    for (float v : {k.speed_mps, k.acceleration_mps2, k.heading_change_rate_radps}) {
      if (!std::isfinite(v)) throw std::logic_error("a non-finite model input from " + s.token());
    }
    for (const auto* points : {&s.past_agent, &s.future_agent}) {
      for (const auto& p : *points) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw std::logic_error("a non-finite point of " + s.token());
      }
    }
    if (!std::isfinite(s.yaw_rad)) throw std::logic_error("a non-finite yaw of " + s.token());
  }
}

// ---------------------------------------------------------------- the record reader

TEST(DataFuzz, JsonRecordMutationsParseOrFailCleanly) {
  const TinyWorld world;
  const std::vector<std::string> seeds = {world.tables.at("sample_annotation").dump(1), world.tables.at("scene").dump(),
                                          world.tables.at("sample").dump(2)};
  const std::string file = "fuzz/sample_annotation.json";
  fuzz::run(seeds, fuzz::scaled(6000), 11, {"json_records", file, {"byte ", "record ", "at the top level"}}, [&](const std::string& in) {
    parse_json_records(in, file, "sample_annotation", [&](const FlatRecord& r) {
      // Every accessor on every field either answers or refuses with a located message.
      for (const char* key : {"token", "prev", "next", "translation", "size", "rotation", "timestamp", "name",
                              "num_lidar_pts", "attribute_tokens"}) {
        const auto check = [&](const std::function<void()>& f) {
          try {
            f();
          } catch (const InputError& e) {
            const std::string what = e.what();
            if (what.find(file) == std::string::npos || what.find("record ") == std::string::npos ||
                what.find(std::string("field '") + key + "'") == std::string::npos) {
              throw std::logic_error("an accessor's message is not located: " + what);
            }
          }
        };
        check([&] { r.token(key); });
        check([&] { r.link(key); });
        check([&] { r.text(key); });
        check([&] { r.number(key); });
        check([&] { r.integer(key); });
        check([&] { r.numbers(key, 3); });
        check([&] { r.strings(key); });
      }
    });
  });
}

// ---------------------------------------------------------------- tables + helper

TEST(DataFuzz, TableMutationsLoadOrFailCleanlyAndLoadedTablesAreUsable) {
  const fs::path dir = covernet::testing::temp_dir("data_fuzz_tables");
  const TinyWorld world;
  world.write(dir);
  LoadOptions options;
  options.load_ego_pose = true;
  std::uint64_t seed = 100;
  for (const auto& [table, records] : world.tables) {
    const fs::path path = dir / "v1.0-tiny" / (table + ".json");
    const std::string original = records.dump(1);
    fuzz::run({original}, fuzz::scaled(table == "sample_annotation" ? 1000 : 300), seed++,
              {"tables_" + table, dir.string(), {"byte ", "record ", "missing", "at the top level"}}, [&](const std::string& in) {
                write_text(path, in);
                use_tables(Tables::load(dir, "v1.0-tiny", options));
              });
    write_text(path, original);
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- map expansion

// A 10 m square with a hole, a lane and a connector with arclines, dividers.
json fuzz_map() {
  json nodes = json::array();
  const double xy[][2] = {{0, 0}, {10, 0}, {10, 10}, {0, 10}, {3, 3}, {7, 3}, {7, 7}, {3, 7}, {20, 20}, {25, 20}, {12, 0}, {14, 2}, {12, 4}};
  for (int i = 0; i < 13; ++i) nodes.push_back({{"token", "n" + std::to_string(i)}, {"x", xy[i][0]}, {"y", xy[i][1]}});
  json m = {{"version", "1.3"}, {"canvas_edge", {100.0, 100.0}}, {"node", nodes}};
  m["polygon"] = json::array({{{"token", "p0"},
                               {"exterior_node_tokens", {"n0", "n1", "n2", "n3"}},
                               {"holes", json::array({{{"node_tokens", {"n4", "n5", "n6", "n7"}}}})}},
                              {{"token", "p1"}, {"exterior_node_tokens", {"n10", "n11", "n12"}}, {"holes", json::array()}}});
  m["line"] = json::array({{{"token", "l0"}, {"node_tokens", {"n8", "n9"}}}});
  for (const char* layer : {"road_segment", "road_block", "ped_crossing", "walkway", "stop_line", "carpark_area", "traffic_light"}) {
    m[layer] = json::array();
  }
  m["drivable_area"] = json::array({{{"token", "da0"}, {"polygon_tokens", {"p0", "p1"}}}});
  m["lane"] = json::array({{{"token", "lane-0"}, {"polygon_token", "p0"}, {"lane_type", "CAR"}}});
  m["lane_connector"] = json::array({{{"token", "lc-0"}, {"polygon_token", "p1"}}});
  m["road_divider"] = json::array({{{"token", "rd0"}, {"line_token", "l0"}}});
  m["lane_divider"] = json::array({{{"token", "ld0"}, {"line_token", "l0"}}});
  m["arcline_path_3"] = {{"lane-0", json::array({{{"start_pose", {1.0, 1.0, 0.0}}, {"end_pose", {9.0, 1.0, 0.0}},
                                                 {"shape", "LSR"}, {"radius", 999.0}, {"segment_length", {0.0, 8.0, 0.0}}}})},
                         {"lc-0", json::array({{{"start_pose", {12.0, 0.0, 1.0}}, {"end_pose", {12.0, 4.0, 3.0}},
                                               {"shape", "LRL"}, {"radius", 2.0}, {"segment_length", {1.0, 2.0, 0.5}}}})}};
  m["connectivity"] = {{"lane-0", {{"incoming", json::array()}, {"outgoing", {"lc-0"}}}},
                       {"lc-0", {{"incoming", {"lane-0"}}, {"outgoing", json::array()}}}};
  return m;
}

void use_map(const MapExpansion& m) {
  for (const Box& box : {Box{-5, -5, 30, 30}, Box{2, 2, 4, 4}, Box{1e5, 1e5, 1e5 + 50, 1e5 + 50},
                         Box{-1e300, -1e300, 1e300, 1e300}}) {
    for (int l = 0; l < kMapLayerCount; ++l) {
      m.records_in_box(static_cast<MapLayer>(l), box);
      m.records_in_box(static_cast<MapLayer>(l), box, QueryMode::kBoundsOverlap);
    }
    for (const LaneCenterline& lane : m.lanes_in_box(box, 0.5)) {
      for (const auto& pose : lane.poses) {
        if (!std::isfinite(pose.position.x) || !std::isfinite(pose.position.y) || !std::isfinite(pose.yaw_rad)) {
          throw std::logic_error("a non-finite centerline pose of " + lane.token);
        }
      }
    }
  }
}

TEST(DataFuzz, MapExpansionMutationsLoadOrFailCleanly) {
  const fs::path dir = covernet::testing::temp_dir("data_fuzz_map");
  const fs::path path = dir / "fuzz-map.json";
  const std::vector<std::string> seeds = {fuzz_map().dump(), fuzz_map().dump(1)};
  fuzz::run(seeds, fuzz::scaled(3000), 21,
            {"map_expansion", path.string(),
             {"byte ", "layer '", "node ", "polygon ", "line ", "record ", "arcline_path_3 ", "connectivity ",
              "canvas_edge", "version", "map expansion object", "drivable_area ", "lane ", "lane_connector ",
              "road_divider ", "lane_divider "}},
            [&](const std::string& in) {
              write_text(path, in);
              use_map(MapExpansion::load(path));
            });
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- prediction splits

TEST(DataFuzz, SplitFileMutationsLoadOrFailCleanly) {
  const fs::path dir = covernet::testing::temp_dir("data_fuzz_split");
  const fs::path pred = dir / "maps" / "prediction";
  fs::create_directories(pred);
  const std::string a = std::string(32, 'a') + "_" + std::string(32, '1'), b = std::string(32, 'b') + "_" + std::string(32, '2');
  const std::string scenes = json{{"world-1", {a}}, {"world-2", {b, a}}, {"scene-0103", {b}}}.dump(1);
  const std::string splits = json{{"train", {"world-2", "world-9"}}, {"val", {"world-1"}}, {"holdout", json::array()}}.dump();
  // Each load parses both files again: the names, one split of splits.json, one official.
  const auto load_all = [&] {
    available_split_names(dir);
    load_prediction_split(dir, "train");
    load_prediction_split(dir, "mini_val");
  };
  const std::vector<std::string> locators = {"byte ", "split '", "scene '", "expected {"};
  write_text(pred / "splits.json", splits);
  fuzz::run({scenes}, fuzz::scaled(1500), 31, {"prediction_scenes", (pred / "prediction_scenes.json").string(), locators},
            [&](const std::string& in) {
              write_text(pred / "prediction_scenes.json", in);
              load_all();
            });
  write_text(pred / "prediction_scenes.json", scenes);
  fuzz::run({splits}, fuzz::scaled(1500), 32, {"splits", (pred / "splits.json").string(), locators},
            [&](const std::string& in) {
              write_text(pred / "splits.json", in);
              load_all();
            });
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- regressions

TEST(DataFuzzRegression, NumbersBelowADoublesRangeAreZeroNotInfinite) {
  // from_chars reports 1e-400 "out of range" like 1e400; it was read as infinity.
  double x = -1.0, y = -1.0;
  parse_json_records(R"([{"a": 1e-400, "b": -1e-400}])", "u.json", "t", [&](const FlatRecord& r) {
    x = r.number("a");
    y = r.number("b");
  });
  EXPECT_EQ(x, 0.0);
  EXPECT_EQ(y, 0.0);
  EXPECT_TRUE(std::signbit(y));
  const std::string e = error_of([] { parse_json_records(R"([{"a": -1e400}])", "o.json", "t", [](const FlatRecord& r) { r.number("a"); }); });
  EXPECT_NE(e.find("o.json: t record 0: field 'a' is not finite"), std::string::npos) << e;
}

class FuzzedTinyTables : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = covernet::testing::temp_dir("data_fuzz_regress"); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string error(const TinyWorld& w) {
    w.write(dir_);
    LoadOptions options;
    options.load_ego_pose = true;
    return error_of([&] { Tables::load(dir_, "v1.0-tiny", options); });
  }
  fs::path dir_;
  TinyWorld world_;
};

TEST_F(FuzzedTinyTables, AnUnmutatedWorldLoads) { EXPECT_EQ(error(world_), "(no error)"); }

TEST_F(FuzzedTinyTables, PrevAndNextCyclesAreRefused) {
  // sample 2's prev points at sample 4: a walk back from sample 4 would loop 4 -> 3 -> 2 -> 4.
  TinyWorld w = world_;
  w.tables["sample"][2]["prev"] = TinyWorld::sample(4);
  std::string e = error(w);
  EXPECT_NE(e.find("sample record 2 (token " + TinyWorld::sample(2) + "): field 'prev' links sample " +
                   TinyWorld::sample(4) + " of timestamp"),
            std::string::npos) << e;
  EXPECT_NE(e.find("not earlier"), std::string::npos) << e;
  // An annotation linked to itself.
  w = world_;
  w.tables["sample_annotation"][3]["next"] = TinyWorld::annotation(3);
  e = error(w);
  EXPECT_NE(e.find("sample_annotation record 3 (token " + TinyWorld::annotation(3) + "): field 'next' links annotation"),
            std::string::npos) << e;
  EXPECT_NE(e.find("not later"), std::string::npos) << e;
}

TEST_F(FuzzedTinyTables, CoordinatesSizesRotationsAndTimestampsAreBounded) {
  const auto expect = [&](const char* table, int record, const char* field, const json& value, const std::string& what) {
    TinyWorld w = world_;
    w.tables[table][record][field] = value;
    const std::string e = error(w);
    EXPECT_NE(e.find(std::string(table) + " record " + std::to_string(record)), std::string::npos) << e;
    EXPECT_NE(e.find(std::string("field '") + field + "' " + what), std::string::npos) << e;
  };
  expect("sample_annotation", 1, "translation", {1e300, 0.0, 0.0}, "holds 1.0000000000000001e+300, farther than 1e6 m");
  expect("sample_annotation", 1, "size", {1.9, -4.5, 1.6}, "holds -4.5, not a size in [0, 1000] m");
  expect("sample_annotation", 1, "size", {1.9, 1e9, 1.6}, "holds 1000000000, not a size");
  expect("sample_annotation", 2, "rotation", {0.0, 0.0, 0.0, 0.0}, "is the zero quaternion");
  // 1e-200 passed the old zero test, then quaternion_yaw's w*w underflowed to 0 and threw
  // std::invalid_argument from the helper.
  expect("sample_annotation", 2, "rotation", {1e-200, 0.0, 0.0, 0.0}, "has norm 9.9999999999999998e-201; a rotation quaternion has norm 1");
  expect("sample_annotation", 2, "rotation", {2.0, 0.0, 0.0, 0.0}, "has norm 2;");
  expect("ego_pose", 0, "rotation", {0.5, 0.5, 0.5, 0.4}, "has norm");
  expect("ego_pose", 0, "translation", {0.0, -2e6, 0.0}, "holds -2000000, farther than 1e6 m");
  // Timestamps: differences of int64 beyond 2^62 overflow (UB) in the helper.
  expect("sample", 0, "timestamp", std::numeric_limits<std::int64_t>::min(),
         "-9223372036854775808 is not a timestamp in [0, 2^53] microseconds");
  expect("sample", 5, "timestamp", std::numeric_limits<std::int64_t>::max(), "9223372036854775807 is not a timestamp");
  expect("ego_pose", 0, "timestamp", -1, "-1 is not a timestamp");
  // A unit quaternion within float32 rounding stays accepted.
  TinyWorld w = world_;
  w.tables["sample_annotation"][2]["rotation"] = {0.99999994, 0.0, 0.0, 0.0};
  EXPECT_EQ(error(w), "(no error)");
}

TEST_F(FuzzedTinyTables, MapNamesThatAreNotPlainFileNamesAreRefused) {
  for (const char* location : {"../x", "a/b", "..", ".hidden", "a\\b", ""}) {
    TinyWorld w = world_;
    w.tables["log"][0]["location"] = location;
    const std::string e = error(w);
    EXPECT_NE(e.find("log.json: log record 0 (token " + covernet::testing::tiny_token('a', 2) +
                     "): field 'location' (a map name) '" + location + "' cannot be a file name"),
              std::string::npos) << e;
  }
}

TEST(DataFuzzRegression, MapExpansionRefusesUnsafeMapNames) {
  // The name joins maps/expansion/: "../x" would read DIR/maps/x.json.
  const fs::path dir = covernet::testing::temp_dir("data_fuzz_mapname");
  fs::create_directories(dir / "maps" / "expansion");
  write_text(dir / "maps" / "x.json", fuzz_map().dump());
  write_text(dir / "maps" / "expansion" / "good.json", fuzz_map().dump());
  EXPECT_EQ(MapExpansion::load(dir, "good").name(), "good");
  for (const char* name : {"../x", "a/b", "..", "/etc/passwd"}) {
    const std::string e = error_of([&] { MapExpansion::load(dir, name); });
    EXPECT_NE(e.find((dir / "maps" / "expansion").string() + ": map name '" + name + "' cannot be a file name"),
              std::string::npos) << e;
  }
  fs::remove_all(dir);
}

class MapRegression : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = covernet::testing::temp_dir("data_fuzz_mapreg"); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string error(const std::string& text) {
    write_text(dir_ / "m.json", text);
    return error_of([&] { use_map(MapExpansion::load(dir_ / "m.json")); });
  }
  fs::path dir_;
};

TEST_F(MapRegression, GeometryLayersThatAreNotListsAreRefused) {
  // 'node' as an object: layer[i] threw nlohmann's type_error, not an InputError.
  for (const char* layer : {"node", "polygon", "line"}) {
    json m = fuzz_map();
    m[layer] = {{"a", 1}};
    EXPECT_NE(error(m.dump()).find("m.json: layer '" + std::string(layer) + "' is not a list"), std::string::npos) << layer;
  }
}

TEST_F(MapRegression, NumbersBeyondADoubleAreAnInputError) {
  // nlohmann throws out_of_range (not parse_error) for 1e400; it escaped as another type.
  std::string text = fuzz_map().dump();
  text.replace(text.find("100.0"), 5, "1e400");
  const std::string e = error(text);
  EXPECT_NE(e.find("m.json: number 1e400 near byte " + std::to_string(text.find("1e400")) +
                   " is beyond the range of a double"),
            std::string::npos) << e;
}

TEST_F(MapRegression, FarCoordinatesAreRefused) {
  // A node at 1e300 m made the grid index cast 1e298 cells to int64 (UB) and allocate.
  json m = fuzz_map();
  m["node"][9]["x"] = 1e300;
  EXPECT_NE(error(m.dump()).find("m.json: node n9: x = 1.0000000000000001e+300 is farther than 1e6 m"), std::string::npos);
  m = fuzz_map();
  m["arcline_path_3"]["lane-0"][0]["start_pose"][1] = -5e6;
  EXPECT_NE(error(m.dump()).find("arcline_path_3 lane-0 path 0: start_pose = -5000000 is farther"), std::string::npos);
}

TEST_F(MapRegression, ArclinesThatWouldDiscretizeEndlesslyAreRefused) {
  json m = fuzz_map();
  m["arcline_path_3"]["lane-0"][0]["segment_length"] = {0.0, 1e300, 0.0};
  EXPECT_NE(error(m.dump()).find("arcline_path_3 lane-0 path 0: segment_length 1.0000000000000001e+300 is longer than 10 km"),
            std::string::npos);
  m = fuzz_map();
  m["arcline_path_3"]["lc-0"][0]["radius"] = 1e-320;  // 1 / radius is infinite
  EXPECT_NE(error(m.dump()).find("arcline_path_3 lc-0 path 0: radius 9.9998886718268301e-321 is not >= 0.001 m"),
            std::string::npos);
}

TEST(GridIndexBounds, ManyMapWideBoxesStayCheapAndAnswerLikeABruteForceScan) {
  // 2000 boxes spanning 2000 km x 2000 km: registered cell by cell at 20 m that was
  // 1e10 cells per box. Large boxes are kept aside and the grid coarsened; answers are
  // unchanged.
  std::vector<Box> boxes;
  for (int i = 0; i < 2000; ++i) boxes.push_back({-1e6 + i, -1e6, 1e6, 1e6 - i});
  for (int i = 0; i < 200; ++i) boxes.push_back({i * 7.0, i * 3.0, i * 7.0 + 5.0, i * 3.0 + 5.0});
  const GridIndex grid(boxes, 20.0);
  for (const Box& q : {Box{0, 0, 10, 10}, Box{-1e6, -1e6, -1e6 + 1, -1e6 + 1}, Box{999990, 999990, 2e6, 2e6},
                       Box{300, 100, 400, 200}, Box{-1e300, -1e300, 1e300, 1e300},
                       Box{std::nan(""), 0, 1, 1}}) {
    std::vector<std::uint32_t> brute;
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      if (boxes[i].overlaps(q)) brute.push_back(static_cast<std::uint32_t>(i));
    }
    EXPECT_EQ(grid.query(q), brute) << q.x_min << " " << q.y_min;
  }
}

TEST(DataFuzzRegression, DeeplyNestedSplitEntriesAreRefusedWithoutRecursion) {
  // The entry was shown with json::dump(), which recurses: 100 000 levels overflowed the
  // stack.
  const fs::path dir = covernet::testing::temp_dir("data_fuzz_deep");
  fs::create_directories(dir / "maps" / "prediction");
  write_text(dir / "maps" / "prediction" / "prediction_scenes.json",
             R"({"scene-0103": [)" + std::string(100000, '[') + std::string(100000, ']') + "]}");
  const std::string e = error_of([&] { load_prediction_split(dir, "mini_val"); });
  EXPECT_NE(e.find("prediction_scenes.json: scene 'scene-0103': entry 0 (a array) is not"), std::string::npos) << e;
  write_text(dir / "maps" / "prediction" / "splits.json", R"({"val": [1e999]})");
  EXPECT_NE(error_of([&] { load_prediction_split(dir, "val"); }).find("splits.json: number 1e999 near byte 9 is beyond the range"),
            std::string::npos);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- the NaN policy, end to end

TEST(NanPolicyEndToEnd, NoPreviousAnnotationOrAGapBecomeZeroWithAFlag) {
  // From a dataroot on disk: sample 0 has no previous annotation; sample 3 follows a
  // 2 s gap (> max_time_diff 1.5 s); sample 4 has a previous one 0.5 s before it, but
  // acceleration needs the velocity at sample 3, which the gap makes unknown.
  const fs::path dir = covernet::testing::temp_dir("data_nan_policy");
  TinyWorld().write(dir);
  const Tables tables = Tables::load(dir, "v1.0-tiny");
  const PredictHelper helper(tables);
  const auto kinematics = [&](int sample) {
    const AgentSample s = helper.agent_sample(TinyWorld::agent(sample));
    return std::pair{s, model_input_kinematics(s)};
  };
  for (int sample : {0, 3}) {
    const auto [s, k] = kinematics(sample);
    EXPECT_FALSE(s.speed_mps) << sample;
    EXPECT_FALSE(s.acceleration_mps2) << sample;
    EXPECT_FALSE(s.heading_change_rate_radps) << sample;
    EXPECT_EQ(k.speed_mps, 0.0f);
    EXPECT_EQ(k.acceleration_mps2, 0.0f);
    EXPECT_EQ(k.heading_change_rate_radps, 0.0f);
    EXPECT_EQ(k.speed_valid, 0.0f);
    EXPECT_EQ(k.acceleration_valid, 0.0f);
    EXPECT_EQ(k.heading_change_rate_valid, 0.0f);
  }
  {
    // Sample 4: speed |(36,1)-(30,1)| / 0.5 s = 12 m/s; heading (3.1 - 0.3) / 0.5 s = 5.6 rad/s;
    // acceleration unknown (the velocity at sample 3 is).
    const auto [s, k] = kinematics(4);
    ASSERT_TRUE(s.speed_mps);
    EXPECT_NEAR(*s.speed_mps, 12.0, 1e-9);
    EXPECT_EQ(k.speed_valid, 1.0f);
    EXPECT_FLOAT_EQ(k.speed_mps, 12.0f);
    EXPECT_NEAR(k.heading_change_rate_radps, 5.6, 1e-5);
    EXPECT_EQ(k.heading_change_rate_valid, 1.0f);
    EXPECT_FALSE(s.acceleration_mps2);
    EXPECT_EQ(k.acceleration_mps2, 0.0f);
    EXPECT_EQ(k.acceleration_valid, 0.0f);
  }
  {
    // Sample 5: acceleration (|(43,1)-(36,1)|/0.5 - 12) / 0.5 = (14 - 12) / 0.5 = 4 m/s^2.
    const auto [s, k] = kinematics(5);
    EXPECT_EQ(k.acceleration_valid, 1.0f);
    EXPECT_NEAR(k.acceleration_mps2, 4.0, 1e-5);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::data::nuscenes
