// The `covernet trajset` contract: exact spellings, a JSON summary as the last stdout
// line, and bad input that exits non-zero naming the file and writes nothing.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../support/test_paths.hpp"
#include "covernet/viz/canvas.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/distance.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/set_file.hpp"
#include "covernet/trajset/set_io.hpp"
#include "run_cli.hpp"

namespace covernet {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_cli;

class TrajsetCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = covernet::testing::temp_dir("cli_trajset");
    trajset::CandidateSamplerOptions options;
    options.count = 1500;
    options.seed = 3;
    trajset::write_trajectory_set_npy(dir_ / "cand.npy", trajset::sample_candidates(options).futures);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  testing::CliResult run(const std::string& args) const { return run_cli(args, dir_.string()); }
  fs::path dir_;
};

TEST_F(TrajsetCli, FixedWritesTheSetAndSummarises) {
  const auto r = run("trajset fixed --candidates " + path("cand.npy") + " --epsilon 2 --out " +
                     path("set.npy"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.last_line());
  EXPECT_EQ(summary.at("n_candidates"), 1500);
  EXPECT_EQ(summary.at("epsilon"), 2.0);
  EXPECT_GT(summary.at("seconds").get<double>(), 0.0);
  const auto set = trajset::read_trajectory_set(path("set.npy"));
  EXPECT_EQ(summary.at("k").get<std::size_t>(), set.size());

  // Coverage of the candidates by their own cover at its epsilon is total.
  const auto c = run("trajset coverage --set " + path("set.npy") + " --trajectories " +
                     path("cand.npy") + " --epsilon 1,2 --metric max");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const json cov = json::parse(c.last_line());
  EXPECT_EQ(cov.at("n"), 1500);
  EXPECT_EQ(cov.at("epsilon"), json({1.0, 2.0}));
  EXPECT_LT(cov.at("covered")[0].get<double>(), 1.0);
  EXPECT_EQ(cov.at("covered")[1].get<double>(), 1.0);

  const auto info = run("trajset info --set " + path("set.npy"));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(json::parse(info.last_line()).at("k"), summary.at("k"));
  EXPECT_GT(json::parse(info.last_line()).at("closest_pair_max_distance_m").get<double>(), 0.0);

  // The paper's variant picks only uncovered candidates: elements are > epsilon apart.
  const auto paper = run("trajset fixed --candidates " + path("cand.npy") +
                         " --epsilon 2 --uncovered-only --out " + path("paper.npy"));
  ASSERT_EQ(paper.exit_code, 0) << paper.err;
  const auto paper_info = run("trajset info --set " + path("paper.npy"));
  EXPECT_GT(json::parse(paper_info.last_line()).at("closest_pair_max_distance_m").get<double>(), 2.0);
}

TEST_F(TrajsetCli, RandomizedIsReproducible) {
  const std::string base = "trajset fixed --candidates " + path("cand.npy") +
                           " --epsilon 4 --randomized --seed 7 --out ";
  ASSERT_EQ(run(base + path("a.npy")).exit_code, 0);
  ASSERT_EQ(run(base + path("b.npy")).exit_code, 0);
  EXPECT_EQ(testing::slurp(path("a.npy")), testing::slurp(path("b.npy")));
}

TEST_F(TrajsetCli, CurveAndSample) {
  const auto s = run("trajset sample --count 300 --seed 1 --out " + path("f.npy") +
                     " --states-out " + path("s.npy"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_EQ(io::read_npy_f32(path("s.npy")).shape, (std::vector<std::size_t>{300, 3}));
  const auto c = run("trajset curve --candidates " + path("f.npy") + " --epsilons 2,4,8 --out " +
                     path("curve.json"));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const json curve = json::parse(c.last_line());
  EXPECT_EQ(curve, json::parse(testing::slurp(path("curve.json"))));
  ASSERT_EQ(curve.at("fixed").size(), 3u);
  EXPECT_GT(curve.at("fixed")[0], curve.at("fixed")[2]);
}

void expect_failure(const testing::CliResult& r, const std::string& fragment) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
}

TEST_F(TrajsetCli, BadInputFailsClearlyAndWritesNothing) {
  const std::string out = path("never.npy");
  expect_failure(run("trajset fixed --candidates " + path("missing.npy") + " --epsilon 2 --out " + out),
                 path("missing.npy") + ": no such file");
  expect_failure(run("trajset fixed --candidates " + path("cand.npy") + " --epsilon 0 --out " + out),
                 "--epsilon");
  expect_failure(run("trajset fixed --candidates " + path("cand.npy") + " --epsilon -1 --out " + out),
                 "--epsilon");

  io::write_npy(path("nan.npy"), {1, 2, 2}, std::vector<float>{0, 0, NAN, 1});
  expect_failure(run("trajset fixed --candidates " + path("nan.npy") + " --epsilon 2 --out " + out),
                 path("nan.npy") + ": trajectory 0, point 1, x is NaN");

  io::write_npy(path("flat.npy"), {4, 6}, std::vector<float>(24, 0.0f));
  expect_failure(run("trajset fixed --candidates " + path("flat.npy") + " --epsilon 2 --out " + out),
                 "shape (4, 6)");

  // A pickle holding a dict: an opcode our reader refuses.
  std::ofstream(path("dict.pkl"), std::ios::binary) << std::string("\x80\x03}q\x00.", 6);
  expect_failure(run("trajset fixed --candidates " + path("dict.pkl") + " --epsilon 2 --out " + out),
                 "unsupported pickle opcode 0x7d");

  expect_failure(run("trajset fixed --candidates " + path("cand.npy") + " --epsilon 2 --out " +
                     path("no/such/dir/set.npy")),
                 "does not exist");
  expect_failure(run("trajset coverage --set " + path("cand.npy") + " --trajectories " +
                     path("cand.npy") + " --epsilon 2 --metric l1"),
                 "--metric");
  EXPECT_FALSE(fs::exists(out));
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

// A PNG's size from its IHDR chunk (the full decode is tested in tests/viz).
struct PngHeader {
  bool signature = false;
  std::uint32_t width = 0, height = 0;
  std::size_t bytes = 0;
};
PngHeader png_header(const std::string& path) {
  const std::string data = testing::slurp(path);
  PngHeader h;
  h.bytes = data.size();
  if (data.size() < 24) return h;
  h.signature = data.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 && data.compare(12, 4, "IHDR") == 0;
  auto be32 = [&](std::size_t at) {
    return (std::uint32_t(std::uint8_t(data[at])) << 24) | (std::uint32_t(std::uint8_t(data[at + 1])) << 16) |
           (std::uint32_t(std::uint8_t(data[at + 2])) << 8) | std::uint32_t(std::uint8_t(data[at + 3]));
  };
  h.width = be32(16);
  h.height = be32(20);
  return h;
}

class DynamicCli : public TrajsetCli {
 protected:
  void SetUp() override {
    TrajsetCli::SetUp();
    trajset::CandidateSamplerOptions options;
    options.count = 800;
    options.seed = 12;
    const auto sampled = trajset::sample_candidates(options);
    trajset::write_trajectory_set_npy(dir_ / "f.npy", sampled.futures);
    io::write_npy(dir_ / "s.npy", {800, 3}, sampled.states);
    futures_ = sampled.futures;
    speeds_ = trajset::speeds_from_states(sampled.states, 800, "s");
  }
  std::string inputs() const { return " --candidates " + path("f.npy") + " --states " + path("s.npy"); }
  trajset::TrajectorySet futures_;
  std::vector<float> speeds_;
};

// A coarse grid keeps these runs short.
const std::string kGrid = " --grid lat=-4:4:0.5,lon=-4:3:0.5 --quiet";

TEST_F(DynamicCli, DynamicHybridExpand) {
  const auto d = run("trajset dynamic" + inputs() + " --epsilon 2" + kGrid + " --out " + path("dyn.json"));
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const json ds = json::parse(d.last_line());
  EXPECT_EQ(ds.at("n_candidates"), 800);
  EXPECT_EQ(ds.at("n_profiles_grid"), 17 * 15);
  const auto dyn = trajset::read_dynamic_set(path("dyn.json"));
  EXPECT_FALSE(dyn.hybrid);
  EXPECT_EQ(ds.at("k").get<std::size_t>(), dyn.profiles.size());
  EXPECT_GT(ds.at("coverage").get<double>(), 0.2);
  EXPECT_LT(ds.at("coverage").get<double>(), 1.0);
  // The claimed coverage is what the saved set gives when materialised per candidate.
  const auto nearest = trajset::nearest_in_dynamic_set(dyn, futures_, speeds_);
  std::size_t covered = 0;
  for (double v : nearest) covered += trajset::within(v, 2.0);
  EXPECT_EQ(covered, ds.at("covered").get<std::size_t>());

  // The paper's order: the profile greedy of `dynamic`, then a fixed cover of the rest.
  const auto h = run("trajset hybrid" + inputs() + " --epsilon 2" + kGrid + " --order profiles-first --out " +
                     path("hyb.json"));
  ASSERT_EQ(h.exit_code, 0) << h.err;
  const json hs = json::parse(h.last_line());
  EXPECT_EQ(hs.at("coverage"), 1.0);
  EXPECT_EQ(hs.at("built_by"), "profiles-first");
  EXPECT_EQ(hs.at("k"), hs.at("k_dynamic").get<std::size_t>() + hs.at("k_fixed").get<std::size_t>());
  EXPECT_EQ(hs.at("k_dynamic"), ds.at("k"));  // the same greedy over profiles
  // The default, joint: never larger, and it covers every candidate (measured again).
  const auto j = run("trajset hybrid" + inputs() + " --epsilon 2" + kGrid + " --out " + path("joint.json"));
  ASSERT_EQ(j.exit_code, 0) << j.err;
  const json js = json::parse(j.last_line());
  EXPECT_EQ(js.at("order"), "joint");
  EXPECT_LE(js.at("k").get<std::size_t>(), hs.at("k").get<std::size_t>());
  const auto joint_set = trajset::read_dynamic_set(path("joint.json"));
  EXPECT_EQ(joint_set.size(), js.at("k").get<std::size_t>());
  for (double v : trajset::nearest_in_dynamic_set(joint_set, futures_, speeds_)) ASSERT_TRUE(trajset::within(v, 2.0));
  expect_failure(run("trajset hybrid" + inputs() + " --epsilon 2" + kGrid + " --order paper --out " + path("x.json")),
                 "--order paper: must be joint or profiles-first");
  EXPECT_FALSE(std::filesystem::exists(path("x.json")));
  const auto hyb = trajset::read_dynamic_set(path("hyb.json"));
  for (double v : trajset::nearest_in_dynamic_set(hyb, futures_, speeds_)) ASSERT_TRUE(trajset::within(v, 2.0));

  const auto e = run("trajset expand --set " + path("hyb.json") + " --speed 7.5 --accel 0.3 --yaw-rate 0.01 --out " +
                     path("at.npy"));
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const json es = json::parse(e.last_line());
  EXPECT_EQ(es.at("k"), hs.at("k"));
  const auto at = trajset::read_trajectory_set(path("at.npy"));
  EXPECT_EQ(at.size(), hyb.size());
  EXPECT_EQ(at.horizon(), 12u);
  EXPECT_EQ(at.values(), hyb.materialise(7.5).values());

  // Same input, same files.
  ASSERT_EQ(run("trajset hybrid" + inputs() + " --epsilon 2" + kGrid + " --order profiles-first --out " +
                path("hyb2.json"))
                .exit_code,
            0);
  EXPECT_EQ(testing::slurp(path("hyb.json")), testing::slurp(path("hyb2.json")));

  const auto p = run("trajset plot --set " + path("hyb.json") + " --speed 7.5 --out " + path("hyb.png"));
  if (!viz::pictures_available()) {  // a build without cairo refuses and says why
    expect_failure(p, "no cairo");
    return;
  }
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const PngHeader png = png_header(path("hyb.png"));
  ASSERT_TRUE(png.signature);
  EXPECT_EQ(png.width, 640u);
  EXPECT_EQ(png.height, 720u);
  EXPECT_GT(png.bytes, 10000u);  // a blank picture compresses to a few hundred bytes
  expect_failure(run("trajset plot --set " + path("hyb.json") + " --out " + path("x.png")), "--speed");
}

TEST_F(DynamicCli, GeneralizationMeasuresEveryFamilyOnHeldOutFutures) {
  // Held-out futures: another draw of the sampler.
  trajset::CandidateSamplerOptions options;
  options.count = 300;
  options.seed = 99;
  const auto other = trajset::sample_candidates(options);
  trajset::write_trajectory_set_npy(dir_ / "t.npy", other.futures);
  io::write_npy(dir_ / "ts.npy", {300, 3}, other.states);
  const std::string args = " --train " + path("f.npy") + " --states " + path("s.npy") + " --test " + path("t.npy") +
                           " --test-states " + path("ts.npy") + " --epsilons 2,4 --at 1,2,4" + kGrid;
  const bool pictures = viz::pictures_available();
  if (!pictures) expect_failure(run("trajset generalization" + args + " --out " + path("gen.json") + " --png " +
                                    path("gen.png")), "--png: this build of covernet has no cairo");
  const auto g = run("trajset generalization" + args + " --out " + path("gen.json") + (pictures ? " --png " + path("gen.png") : ""));
  ASSERT_EQ(g.exit_code, 0) << g.err;
  const json r = json::parse(g.last_line());
  EXPECT_EQ(r, json::parse(testing::slurp(path("gen.json"))));
  EXPECT_EQ(r.at("n_train"), 800);
  EXPECT_EQ(r.at("n_test"), 300);
  ASSERT_EQ(r.at("rows").size(), 8u);  // 4 families x 2 epsilons
  // The fixed row at 2 m is the fixed cover of the train futures, measured by `coverage`.
  const json& fixed2 = r.at("rows")[0];
  EXPECT_EQ(fixed2.at("family"), "fixed");
  ASSERT_EQ(run("trajset fixed --candidates " + path("f.npy") + " --epsilon 2 --out " + path("fx.npy")).exit_code, 0);
  const auto c = run("trajset coverage --set " + path("fx.npy") + " --trajectories " + path("t.npy") + " --epsilon 1,2,4");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const json cov = json::parse(c.last_line());
  EXPECT_EQ(fixed2.at("elements_per_agent"), trajset::read_trajectory_set(path("fx.npy")).size());
  EXPECT_EQ(fixed2.at("held_out_coverage").at("2"), cov.at("covered")[1]);
  for (const char* d : {"1", "2", "4"}) {
    if (!pictures) break;
    const PngHeader png = png_header(path(std::string("gen_at") + d + "m.png"));
    ASSERT_TRUE(png.signature) << d;
    EXPECT_EQ(png.width, 800u);
  }
  expect_failure(run("trajset generalization" + args + " --families fixed,lstm --out " + path("bad.json")),
                 "'lstm' is not one of");
  EXPECT_FALSE(std::filesystem::exists(path("bad.json")));
}

TEST_F(DynamicCli, SpeedConditionedSetBuildsCoversAndExpandsPerBin) {
  const auto b = run("trajset speed" + inputs() + " --epsilon 2 --edges 4,8 --min-candidates 50" + kGrid +
                     " --out " + path("speed.json"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const json bs = json::parse(b.last_line());
  const auto set = trajset::read_speed_conditioned_set(path("speed.json"));
  ASSERT_EQ(bs.at("bins"), set.bins.size());
  EXPECT_EQ(bs.at("coverage"), 1.0);  // every candidate covered by its own bin
  // Elements per agent: the mean over the candidates of their own bin's size.
  double sum = 0.0;
  for (float v : speeds_) sum += static_cast<double>(set.size_at(v));
  EXPECT_DOUBLE_EQ(bs.at("elements_per_agent").at("mean").get<double>(), sum / 800.0);
  // `coverage` measures the file the same way, and per agent it is smaller than one
  // fixed cover of every speed.
  const auto c = run("trajset coverage --set " + path("speed.json") + " --trajectories " + path("f.npy") +
                     " --states " + path("s.npy") + " --epsilon 2 --quiet");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const json cs = json::parse(c.last_line());
  EXPECT_EQ(cs.at("kind"), "speed_conditioned");
  EXPECT_EQ(cs.at("covered")[0], 1.0);
  EXPECT_DOUBLE_EQ(cs.at("elements_per_agent").at("mean").get<double>(), sum / 800.0);
  ASSERT_EQ(run("trajset fixed --candidates " + path("f.npy") + " --epsilon 2 --quiet --out " + path("fx.npy")).exit_code,
            0);
  EXPECT_LT(cs.at("elements_per_agent").at("mean").get<double>(),
            static_cast<double>(trajset::read_trajectory_set(path("fx.npy")).size()));
  // expand gives the bin of the speed asked for.
  const auto e = run("trajset expand --set " + path("speed.json") + " --speed 9 --out " + path("at9.npy"));
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(json::parse(e.last_line()).at("bin"), set.bin_index(9.0));
  EXPECT_EQ(trajset::read_trajectory_set(path("at9.npy")).values(), set.materialise(9.0).values());
  if (viz::pictures_available()) {
    ASSERT_EQ(run("trajset plot --set " + path("speed.json") + " --speed 2 --out " + path("speed.png")).exit_code, 0);
    EXPECT_TRUE(png_header(path("speed.png")).signature);
  }
  // Augmented: twice the candidates with --mirror, coverage still of the recorded ones.
  const auto m = run("trajset speed" + inputs() + " --epsilon 2 --edges 4,8 --mirror" + kGrid + " --out " +
                     path("speed_m.json"));
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_EQ(json::parse(m.last_line()).at("n_built_from"), 1600);
  EXPECT_EQ(json::parse(m.last_line()).at("n_candidates"), 800);
  expect_failure(run("trajset speed" + inputs() + " --epsilon 2 --edges 8,4" + kGrid + " --out " + path("x.json")),
                 "strictly increasing");
  expect_failure(run("trajset speed" + inputs() + " --epsilon 2 --family hybrid --min-gain 2" + kGrid + " --out " +
                     path("x.json")),
                 "applies to fixed bins only");
  expect_failure(run("trajset speed" + inputs() + " --epsilon 2 --family hybrid --refine 1" + kGrid + " --out " +
                     path("x.json")),
                 "refine_iterations = 1: applies to fixed bins only");
  EXPECT_FALSE(std::filesystem::exists(path("x.json")));
  // --refine: each bin's elements move to the means of what they cover, the bins and
  // their sizes stay.
  const auto r = run("trajset speed" + inputs() + " --epsilon 2 --edges 4,8 --min-candidates 50 --refine 2" + kGrid +
                     " --out " + path("speed_r.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.last_line()).at("refine"), 2);
  const auto refined = trajset::read_speed_conditioned_set(path("speed_r.json"));
  ASSERT_EQ(refined.bins.size(), set.bins.size());
  for (std::size_t i = 0; i < set.bins.size(); ++i) {
    EXPECT_EQ(refined.bins[i].size(), set.bins[i].size()) << i;
    EXPECT_NE(refined.bins[i].fixed.values(), set.bins[i].fixed.values()) << i;
  }
  // The held-out protocol with the speed families and augmentation.
  const std::string g_args = " --train " + path("f.npy") + " --states " + path("s.npy") + " --test " + path("f.npy") +
                             " --test-states " + path("s.npy") + " --epsilons 2 --families fixed,speed_fixed" +
                             " --speed-edges 4,8 --speed-min-candidates 50 --augment-mirror" + kGrid;
  const auto g = run("trajset generalization" + g_args + " --ceiling");
  ASSERT_EQ(g.exit_code, 0) << g.err;
  const json gs = json::parse(g.last_line());
  EXPECT_EQ(gs.at("n_built_from"), 1600);
  // Tested on its own futures, which are among the candidates: every one is 0 m away.
  const json ceiling = gs.at("candidate_ceiling");
  EXPECT_EQ(ceiling.at("all"), json({{"1", 1.0}, {"2", 1.0}, {"4", 1.0}}));
  EXPECT_EQ(ceiling.at("speed_bin"), json({{"1", 1.0}, {"2", 1.0}, {"4", 1.0}}));
  EXPECT_EQ(ceiling.at("speed_bins"), 3);
  EXPECT_FALSE(json::parse(run("trajset generalization" + g_args).last_line()).contains("candidate_ceiling"));
  const json& speed_row = gs.at("rows")[1];
  EXPECT_EQ(speed_row.at("family"), "speed_fixed");
  EXPECT_EQ(speed_row.at("train_coverage"), 1.0);
  EXPECT_GE(speed_row.at("elements_per_agent_max").get<double>(), speed_row.at("elements_per_agent").get<double>());
}

TEST_F(DynamicCli, CurveWithStatesAddsHybridAndWritesAPlot) {
  const bool pictures = viz::pictures_available();
  const auto c = run("trajset curve" + inputs() + " --epsilons 2,4" + kGrid + " --out " + path("curve.json") +
                     (pictures ? " --png " + path("curve.png") : ""));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const json curve = json::parse(c.last_line());
  EXPECT_EQ(curve, json::parse(testing::slurp(path("curve.json"))));
  ASSERT_EQ(curve.at("hybrid").size(), 2u);
  for (std::size_t e = 0; e < 2; ++e) {
    EXPECT_EQ(curve.at("hybrid")[e], curve.at("hybrid_dynamic")[e].get<std::size_t>() +
                                         curve.at("hybrid_fixed")[e].get<std::size_t>());
    EXPECT_LT(curve.at("hybrid")[e].get<std::size_t>(), curve.at("fixed")[e].get<std::size_t>());
    EXPECT_EQ(curve.at("joint")[e], curve.at("joint_dynamic")[e].get<std::size_t>() +
                                        curve.at("joint_fixed")[e].get<std::size_t>());
  }
  // --keep-redundant: the raw greedy, which is the kept picks plus the dropped ones.
  const auto raw = run("trajset curve" + inputs() + " --epsilons 2,4" + kGrid + " --keep-redundant --quiet");
  ASSERT_EQ(raw.exit_code, 0) << raw.err;
  const json raw_curve = json::parse(raw.last_line());
  for (std::size_t e = 0; e < 2; ++e) {
    EXPECT_EQ(raw_curve.at("joint_dropped")[e], 0);
    EXPECT_EQ(raw_curve.at("joint")[e], curve.at("joint")[e].get<std::size_t>() +
                                            curve.at("joint_dropped")[e].get<std::size_t>());
  }
  // The fixed numbers are those of the fixed-only curve.
  const auto f = run("trajset curve --candidates " + path("f.npy") + " --epsilons 2,4 --quiet");
  ASSERT_EQ(f.exit_code, 0) << f.err;
  EXPECT_EQ(json::parse(f.last_line()).at("fixed"), curve.at("fixed"));
  EXPECT_FALSE(json::parse(f.last_line()).contains("hybrid"));

  if (!pictures) {  // the plot is refused before any work, naming the flag
    expect_failure(run("trajset curve --candidates " + path("f.npy") + " --epsilons 2 --png " + path("curve.png")),
                   "--png: this build of covernet has no cairo");
    EXPECT_FALSE(std::filesystem::exists(path("curve.png")));
    return;
  }
  const PngHeader png = png_header(path("curve.png"));
  ASSERT_TRUE(png.signature);
  EXPECT_EQ(png.width, 800u);
  EXPECT_EQ(png.height, 560u);
  EXPECT_GT(png.bytes, 10000u);
}

TEST_F(DynamicCli, BadInputFailsClearlyAndWritesNothing) {
  const std::string out = " --out " + path("never.json");
  io::write_npy(path("s_short.npy"), {799, 3}, std::vector<float>(799 * 3, 1.0f));
  expect_failure(run("trajset dynamic --candidates " + path("f.npy") + " --states " + path("s_short.npy") +
                     " --epsilon 2" + kGrid + out),
                 path("s_short.npy") + ": holds 799 states for 800 candidates");
  io::write_npy(path("s_flat.npy"), {800, 2}, std::vector<float>(1600, 1.0f));
  expect_failure(run("trajset hybrid --candidates " + path("f.npy") + " --states " + path("s_flat.npy") +
                     " --epsilon 2" + kGrid + out),
                 "shape (800, 2)");
  std::vector<float> states(800 * 3, 1.0f);
  states[3 * 17] = NAN;
  io::write_npy(path("s_nan.npy"), {800, 3}, states);
  expect_failure(run("trajset dynamic --candidates " + path("f.npy") + " --states " + path("s_nan.npy") +
                     " --epsilon 2" + kGrid + out),
                 path("s_nan.npy") + ": row 17: speed is NaN");
  expect_failure(run("trajset dynamic" + inputs() + " --epsilon 0" + kGrid + out), "--epsilon");
  expect_failure(run("trajset dynamic" + inputs() + " --epsilon 2 --grid lat=1:0:1" + out), "--grid");
  expect_failure(run("trajset dynamic --candidates " + path("missing.npy") + " --states " + path("s.npy") +
                     " --epsilon 2" + out),
                 path("missing.npy") + ": no such file");
  expect_failure(run("trajset dynamic" + inputs() + " --epsilon 2 --wheelbase -1" + kGrid + out), "wheelbase_m");
  expect_failure(run("trajset curve" + inputs() + " --epsilons 2,-1" + kGrid), "--epsilons");
  expect_failure(run("trajset expand --set " + path("missing.json") + " --speed 3 --out " + path("x.npy")),
                 "missing.json");
  expect_failure(run("trajset expand --set " + path("f.npy") + " --speed 3 --out " + path("x.npy")),
                 "not valid JSON");
  ASSERT_EQ(run("trajset dynamic" + inputs() + " --epsilon 4" + kGrid + " --out " + path("ok.json")).exit_code, 0);
  expect_failure(run("trajset expand --set " + path("ok.json") + " --speed -2 --out " + path("x.npy")), "--speed");
  EXPECT_FALSE(fs::exists(path("never.json")));
  EXPECT_FALSE(fs::exists(path("x.npy")));
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

// A small hybrid set written by the library: a few straight and turning profiles and
// every 20th future as the fixed part.
trajset::DynamicSet small_hybrid(const trajset::TrajectorySet& futures) {
  trajset::DynamicSet set;
  for (double lat : {-1.0, 0.0, 1.0}) {
    for (double lon : {-1.0, 0.0, 1.0}) set.profiles.push_back(trajset::ControlProfile::constant(lat, lon));
  }
  std::vector<std::size_t> every;
  for (std::size_t i = 0; i < futures.size(); i += 20) every.push_back(i);
  set.fixed = futures.subset(every);
  set.hybrid = true;
  set.epsilon_m = 2.0;
  return set;
}

TEST_F(DynamicCli, CoverageOfAHybridSetAtEachTrajectorysSpeed) {
  ASSERT_EQ(run("trajset hybrid" + inputs() + " --epsilon 2" + kGrid + " --out " + path("hyb.json")).exit_code, 0);
  const auto r = run("trajset coverage --set " + path("hyb.json") + " --trajectories " + path("f.npy") +
                     " --states " + path("s.npy") + " --epsilon 1,2 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json cov = json::parse(r.last_line());
  const auto hyb = trajset::read_dynamic_set(path("hyb.json"));
  EXPECT_EQ(cov.at("kind"), "hybrid");
  EXPECT_EQ(cov.at("n"), 800);
  EXPECT_EQ(cov.at("k").get<std::size_t>(), hyb.size());
  EXPECT_EQ(cov.at("k_dynamic").get<std::size_t>(), hyb.profiles.size());
  EXPECT_EQ(cov.at("k_fixed").get<std::size_t>(), hyb.fixed.size());
  EXPECT_EQ(cov.at("metric"), "max");
  EXPECT_EQ(cov.at("epsilon"), json({1.0, 2.0}));
  EXPECT_EQ(cov.at("covered")[1], 1.0);  // a hybrid set covers the candidates it was built on
  EXPECT_LT(cov.at("covered")[0].get<double>(), 1.0);
  EXPECT_EQ(cov.at("elements_per_agent").at("mean").get<double>(), static_cast<double>(hyb.size()));
  EXPECT_EQ(cov.at("elements_per_agent").at("max").get<std::size_t>(), hyb.size());
  EXPECT_EQ(cov.at("state_used"), json({"speed"}));
  // The figures are the library's, to the bit.
  const trajset::StateCoverage c =
      trajset::coverage_of_dynamic_set(hyb, futures_, speeds_, {1.0, 2.0}, trajset::Metric::kMax, false);
  const json& d = cov.at("nearest_distance_m");
  EXPECT_EQ(cov.at("covered"), json(c.covered));
  EXPECT_EQ(d.at("min").get<double>(), c.distance.min_m);
  EXPECT_EQ(d.at("p10").get<double>(), c.distance.p10_m);
  EXPECT_EQ(d.at("p50").get<double>(), c.distance.p50_m);
  EXPECT_EQ(d.at("p90").get<double>(), c.distance.p90_m);
  EXPECT_EQ(d.at("p95").get<double>(), c.distance.p95_m);
  EXPECT_EQ(d.at("p99").get<double>(), c.distance.p99_m);
  EXPECT_EQ(d.at("max").get<double>(), c.distance.max_m);
  EXPECT_EQ(d.at("mean").get<double>(), c.distance.mean_m);
  EXPECT_EQ(cov.at("mean_nearest_distance_m"), d.at("mean"));
  EXPECT_TRUE(trajset::within(c.distance.max_m, 2.0));
  EXPECT_LE(c.distance.p50_m, c.distance.p90_m);
}

TEST_F(DynamicCli, CoverageAtOneSharedSpeedIsExpandThenFixedCoverage) {
  trajset::write_dynamic_set(path("small.json"), small_hybrid(futures_));
  std::vector<float> states;
  for (int i = 0; i < 800; ++i) states.insert(states.end(), {7.5f, 0.3f, 0.01f});
  io::write_npy(path("s75.npy"), {800, 3}, states);
  const std::string rest = " --trajectories " + path("f.npy") + " --epsilon 1,2,4 --metric mean --quiet";
  const auto dyn = run("trajset coverage --set " + path("small.json") + " --states " + path("s75.npy") + rest);
  ASSERT_EQ(dyn.exit_code, 0) << dyn.err;
  const auto e = run("trajset expand --set " + path("small.json") + " --speed 7.5 --out " + path("at.npy"));
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const auto fix = run("trajset coverage --set " + path("at.npy") + rest);
  ASSERT_EQ(fix.exit_code, 0) << fix.err;
  const json a = json::parse(dyn.last_line()), b = json::parse(fix.last_line());
  EXPECT_EQ(a.at("kind"), "hybrid");
  EXPECT_EQ(b.at("kind"), "fixed");
  for (const char* key : {"covered", "nearest_distance_m", "mean_nearest_distance_m", "k", "n", "elements_per_agent"}) {
    EXPECT_EQ(a.at(key), b.at(key)) << key;
  }
  EXPECT_GT(a.at("covered")[2].get<double>(), a.at("covered")[0].get<double>());
  // --states with a fixed set: checked, and ignored (a fixed set is the same at every speed).
  const auto with_states = run("trajset coverage --set " + path("at.npy") + " --states " + path("s.npy") + rest);
  ASSERT_EQ(with_states.exit_code, 0) << with_states.err;
  const json w = json::parse(with_states.last_line());
  EXPECT_EQ(w.at("covered"), b.at("covered"));
  EXPECT_EQ(w.at("nearest_distance_m"), b.at("nearest_distance_m"));
  EXPECT_EQ(w.at("state_used"), json::array());
}

TEST_F(DynamicCli, CoverageBadInputNamesTheFlagOrFileAndWritesNothing) {
  trajset::write_dynamic_set(path("small.json"), small_hybrid(futures_));
  io::write_npy(path("s_short.npy"), {799, 3}, std::vector<float>(799 * 3, 1.0f));
  io::write_npy(path("s_flat.npy"), {800, 2}, std::vector<float>(1600, 1.0f));
  std::vector<float> states(800 * 3, 1.0f);
  states[3 * 17] = NAN;
  io::write_npy(path("s_nan.npy"), {800, 3}, states);
  states[3 * 17] = 1.0f;
  states[3 * 5] = -2.0f;
  io::write_npy(path("s_neg.npy"), {800, 3}, states);
  io::write_npy(path("f6.npy"), {800, 6, 2}, std::vector<float>(800 * 12, 0.0f));
  std::vector<float> nan_futures = futures_.values();
  nan_futures[2] = NAN;
  io::write_npy(path("f_nan.npy"), {800, 12, 2}, nan_futures);
  std::vector<std::string> before;
  for (const auto& entry : fs::directory_iterator(dir_)) before.push_back(entry.path().filename().string());

  const auto coverage = [&](const std::string& set, const std::string& rest) {
    return run("trajset coverage --set " + path(set) + " --epsilon 2 --quiet" + rest);
  };
  const std::string futures = " --trajectories " + path("f.npy");
  const auto no_states = coverage("small.json", futures);
  expect_failure(no_states, "--states");
  expect_failure(no_states, path("small.json"));
  const auto short_states = coverage("small.json", futures + " --states " + path("s_short.npy"));
  expect_failure(short_states, path("s_short.npy") + ": has shape (799, 3), expected (800, 3)");
  expect_failure(short_states, path("f.npy"));
  // Row counts are checked with a fixed set too, though its states are not used.
  expect_failure(coverage("cand.npy", futures + " --states " + path("s_short.npy")), path("s_short.npy"));
  expect_failure(coverage("small.json", futures + " --states " + path("s_flat.npy")), "shape (800, 2)");
  expect_failure(coverage("small.json", futures + " --states " + path("s_nan.npy")),
                 path("s_nan.npy") + ": row 17: speed is NaN");
  expect_failure(coverage("small.json", futures + " --states " + path("s_neg.npy")),
                 path("s_neg.npy") + ": row 5: speed");
  expect_failure(coverage("small.json", futures + " --states " + path("missing.npy")),
                 path("missing.npy") + ": no such file");
  expect_failure(coverage("small.json", " --trajectories " + path("f6.npy") + " --states " + path("s.npy")),
                 path("f6.npy") + ": has 6 points per trajectory");
  expect_failure(coverage("small.json", " --trajectories " + path("f_nan.npy") + " --states " + path("s.npy")),
                 path("f_nan.npy") + ": trajectory 0, point 1, x is NaN");
  expect_failure(coverage("missing.json", futures + " --states " + path("s.npy")), "missing.json");
  expect_failure(run("trajset coverage --set " + path("small.json") + futures + " --states " + path("s.npy") +
                     " --epsilon 2,0"),
                 "--epsilon");

  std::vector<std::string> after;
  for (const auto& entry : fs::directory_iterator(dir_)) after.push_back(entry.path().filename().string());
  for (auto* names : {&before, &after}) {
    std::erase_if(*names, [](const std::string& name) { return name == "cli.out" || name == "cli.err"; });
    std::sort(names->begin(), names->end());
  }
  EXPECT_EQ(after, before);
}

TEST_F(TrajsetCli, ReadsThePublishedSets) {
  COVERNET_REQUIRE_SHARED("trajsets/epsilon_4.pkl");
  const auto r = run("trajset info --set " + (covernet::testing::shared_data() / "trajsets/epsilon_4.pkl").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json info = json::parse(r.last_line());
  EXPECT_EQ(info.at("k"), 415);
  EXPECT_EQ(info.at("horizon"), 12);
}

}  // namespace
}  // namespace covernet
