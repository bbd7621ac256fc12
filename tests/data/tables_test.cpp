#include "covernet/data/nuscenes/tables.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <ctime>
#include <functional>
#include <fstream>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "tiny_dataroot.hpp"

namespace covernet::data::nuscenes {
namespace {

namespace fs = std::filesystem;
using covernet::testing::TinyWorld;

class TinyTables : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = covernet::testing::temp_dir("data_tables"); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string load_error(const TinyWorld& w) {
    w.write(dir_);
    try {
      Tables::load(dir_, "v1.0-tiny");
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
  std::string file(const std::string& table) const { return (dir_ / "v1.0-tiny" / (table + ".json")).string(); }
  fs::path dir_;
};

TEST_F(TinyTables, LoadsAndLinks) {
  TinyWorld w;
  w.write(dir_);
  LoadOptions options;
  options.load_ego_pose = true;
  const Tables t = Tables::load(dir_, "v1.0-tiny", options);
  ASSERT_EQ(t.sample.size(), 6u);
  ASSERT_EQ(t.sample_annotation.size(), 6u);
  EXPECT_EQ(t.ego_pose.size(), 1u);
  const auto s2 = t.find_sample(*Token::parse(TinyWorld::sample(2)));
  ASSERT_TRUE(s2);
  EXPECT_EQ(t.sample[*s2].timestamp_us, TinyWorld::kT0Us + 1000000);
  EXPECT_EQ(t.sample[t.sample[*s2].prev].token.str(), TinyWorld::sample(1));
  EXPECT_EQ(t.map_name_of_sample(*s2), "boston-seaport");
  const auto a = t.annotation_of(0, *s2);
  ASSERT_TRUE(a);
  EXPECT_EQ(t.sample_annotation[*a].token.str(), TinyWorld::annotation(2));
  EXPECT_EQ(t.sample_annotation[*a].translation[0], 11.0);
  EXPECT_EQ(t.category_of_annotation(*a), "vehicle.car");
  EXPECT_EQ(t.sample_annotation[t.sample_annotation[*a].next].token.str(), TinyWorld::annotation(3));
  ASSERT_EQ(t.annotations_of_sample(*s2).size(), 1u);
  EXPECT_EQ(t.annotations_of_sample(*s2)[0], *a);
  EXPECT_EQ(t.find_scene_by_name("scene-a"), RecordIndex{0});
  EXPECT_FALSE(t.find_scene_by_name("scene-b"));
}

TEST_F(TinyTables, MissingTableNamesTheFile) {
  TinyWorld w;
  w.tables.erase("instance");
  EXPECT_EQ(load_error(w), file("instance") + ": missing: table 'instance' of v1.0-tiny is required");
}

TEST_F(TinyTables, DanglingTokenNamesRecordFieldAndTable) {
  TinyWorld w;
  w.tables["sample_annotation"][3]["sample_token"] = covernet::testing::tiny_token('b', 99);
  EXPECT_EQ(load_error(w), file("sample_annotation") + ": sample_annotation record 3 (token " +
                               TinyWorld::annotation(3) + "): field 'sample_token' names " +
                               covernet::testing::tiny_token('b', 99) + ", which is not in sample.json");
  TinyWorld w2;
  w2.tables["sample_annotation"][2]["next"] = covernet::testing::tiny_token('c', 77);
  EXPECT_NE(load_error(w2).find("sample_annotation record 2 (token " + TinyWorld::annotation(2) +
                                "): field 'next' names"),
            std::string::npos);
  TinyWorld w3;
  w3.tables["scene"][0]["log_token"] = covernet::testing::tiny_token('a', 9);
  EXPECT_NE(load_error(w3).find("scene record 0"), std::string::npos);
}

TEST_F(TinyTables, DuplicateTokensAndCrossedTracksAreErrors) {
  TinyWorld w;
  w.tables["sample"][4]["token"] = TinyWorld::sample(1);
  EXPECT_NE(load_error(w).find("sample record 4 (token " + TinyWorld::sample(1) + "): token appears twice"),
            std::string::npos);
}

TEST_F(TinyTables, TruncatedTableNamesTheFile) {
  TinyWorld w;
  w.write(dir_);
  const std::string text = w.tables["sample_annotation"].dump(1);
  std::ofstream(file("sample_annotation")) << text.substr(0, text.size() / 2);
  try {
    Tables::load(dir_, "v1.0-tiny");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(file("sample_annotation") + ": malformed JSON near byte"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(TinyTables, MissingVersionFolder) {
  try {
    Tables::load(dir_, "v1.0-none");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("v1.0-none: no such folder"), std::string::npos);
  }
}

// Everything Tables holds about the annotations, as text, for comparing two loads.
std::string annotations_of(const Tables& t) {
  std::string out;
  for (std::size_t i = 0; i < t.sample_annotation.size(); ++i) {
    const AnnotationRecord& a = t.sample_annotation[i];
    out += a.token.str() + " " + std::to_string(a.sample) + " " + std::to_string(a.instance) + " " +
           std::to_string(a.prev) + " " + std::to_string(a.next);
    for (const double v : a.translation) out += " " + std::to_string(v);
    for (const double v : a.size_m) out += " " + std::to_string(v);
    for (const double v : a.rotation) out += " " + std::to_string(v);
    out += " of " + std::to_string(*t.annotation_of(a.instance, a.sample)) + "\n";
  }
  for (const InstanceRecord& inst : t.instance) {
    out += std::to_string(inst.first_annotation) + ".." + std::to_string(inst.last_annotation) + "\n";
  }
  for (std::size_t s = 0; s < t.sample.size(); ++s) {
    for (const RecordIndex a : t.annotations_of_sample(static_cast<RecordIndex>(s))) out += std::to_string(a) + " ";
  }
  return out;
}

LoadOptions threads(bool two) {
  LoadOptions o;
  o.two_threads_from_bytes = two ? 1 : SIZE_MAX;  // 1: even the tiny table is split
  return o;
}

// sample_annotation.json on two threads loads exactly what one thread loads, whether the
// file lists each track in order (its links resolved as the records go by) or not (left
// to the index), and the links across the split are resolved.
TEST_F(TinyTables, TwoThreadsLoadWhatOneDoes) {
  for (const bool shuffled : {false, true}) {
    TinyWorld w;
    if (shuffled) {
      auto& anns = w.tables["sample_annotation"];
      std::swap(anns[1], anns[2]);
      std::swap(anns[4], anns[5]);
    }
    w.write(dir_);
    const Tables one = Tables::load(dir_, "v1.0-tiny", threads(false));
    const Tables two = Tables::load(dir_, "v1.0-tiny", threads(true));
    EXPECT_EQ(annotations_of(two), annotations_of(one)) << (shuffled ? "shuffled" : "in order");
    ASSERT_EQ(one.sample_annotation.size(), 6u);
  }
}

// A defect anywhere in sample_annotation.json is reported by the two-thread load word
// for word as by the one-thread load: in either half, in the scan or in the links.
TEST_F(TinyTables, TwoThreadsReportTheOneThreadError) {
  using covernet::testing::tiny_token;
  const std::vector<std::function<void(TinyWorld&)>> defects = {
      [](TinyWorld& w) { w.tables["sample_annotation"][4]["next"] = tiny_token('c', 77); },
      [](TinyWorld& w) { w.tables["sample_annotation"][1]["prev"] = tiny_token('c', 78); },
      [](TinyWorld& w) { w.tables["sample_annotation"][5]["rotation"] = nlohmann::json::array({1, 1, 0, 0}); },
      [](TinyWorld& w) { w.tables["sample_annotation"][0]["size"] = "big"; },
      [](TinyWorld& w) { w.tables["sample_annotation"][3]["token"] = TinyWorld::annotation(1); },
      [](TinyWorld& w) {
        w.tables["sample_annotation"][4]["next"] = TinyWorld::annotation(2);  // a cycle, across the halves
      },
  };
  for (std::size_t d = 0; d < defects.size(); ++d) {
    TinyWorld w;
    defects[d](w);
    w.write(dir_);
    std::array<std::string, 2> errors;
    for (const bool two : {false, true}) {
      try {
        Tables::load(dir_, "v1.0-tiny", threads(two));
        errors[two] = "(no error)";
      } catch (const InputError& e) {
        errors[two] = e.what();
      }
    }
    EXPECT_NE(errors[0], "(no error)") << "defect " << d;
    EXPECT_EQ(errors[1], errors[0]) << "defect " << d;
  }
}

TEST(MiniTables, LoadsRealMiniOnTwoThreadsAsOnOne) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini/sample_annotation.json");
  const auto root = covernet::testing::shared_data() / "nuscenes-mini-real";
  const Tables one = Tables::load(root, "v1.0-mini", threads(false));
  const Tables two = Tables::load(root, "v1.0-mini", threads(true));
  EXPECT_EQ(annotations_of(two), annotations_of(one));
}

TEST(MiniTables, LoadsRealMiniFastWithItsCounts) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini/sample_annotation.json");
  // CPU time, not wall time: the machine may be shared with other builds.
  const std::clock_t start = std::clock();
  const Tables t = Tables::load(covernet::testing::shared_data() / "nuscenes-mini-real", "v1.0-mini");
  const double s = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
  EXPECT_EQ(t.scene.size(), 10u);
  EXPECT_EQ(t.sample.size(), 404u);
  EXPECT_EQ(t.sample_annotation.size(), 18389u);
  EXPECT_EQ(t.instance.size(), 905u);
  EXPECT_LT(s, 1.0);
  // Every instance's first..last chain visits nbr_annotations annotations.
  for (const InstanceRecord& inst : t.instance) {
    std::uint32_t n = 0;
    for (RecordIndex a = inst.first_annotation; a != kNoRecord; a = t.sample_annotation[a].next) ++n;
    ASSERT_EQ(n, inst.nbr_annotations) << inst.token.str();
  }
}

}  // namespace
}  // namespace covernet::data::nuscenes
