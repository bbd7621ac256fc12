// The report on hand-written inputs: the tables cell by cell, the choice of Fig. 4's
// models and agents, and what write_report puts in RUN_DIR (files, results.json,
// results.md, index.html, the PNGs' sizes).

#include "covernet/experiment/report.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "../support/pictures.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/machine.hpp"
#include "covernet/experiment/learned.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/raster/png.hpp"
#include "covernet/trajset/set_io.hpp"
#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::experiment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A row as the eval stage writes it (experiment.cpp), with numbers chosen so that each
// cell's rounding is visible.
json cv_row() {
  return {{"model", "cv"},           {"label", "Const. vel."},   {"kind", "constant_velocity_heading"},
          {"modes", 1},              {"n", 30},                  {"minADE_1", 1.234},
          {"minADE_5", 1.0},         {"minADE_10", 2.345678},    {"minADE_15", 12.5},
          {"FDE", 2.5},              {"HitRate_5_2m", 0.12345},  {"MissRate_5_2m", 0.87655},
          {"OffRoadRate", 0.9996},   {"hit_rate_by_k", {0.1, 0.2, 0.3}},
          {"predictions", "models/cv/predictions.json"}};
}

// A row with the learned metrics missing or null.
json oracle_row() {
  return {{"model", "oracle"},   {"label", "Oracle <&>"}, {"kind", "physics_oracle"}, {"modes", 4},
          {"n", 30},             {"minADE_1", 0.5},       {"minADE_5", nullptr},      {"FDE", 0.004},
          {"HitRate_5_2m", 1.0}, {"MissRate_5_2m", 0.0},  {"OffRoadRate", nullptr},   {"hit_rate_by_k", {0.5, 1.0}},
          {"predictions", "models/oracle/predictions.json"}};
}

constexpr const char* kHeader =
    "| Model | Modes | minADE_1 | minADE_5 | minADE_10 | minADE_15 | FDE | HitRate_5,2m | MissRate_5,2m (devkit) "
    "| OffRoadRate | n |\n";
constexpr const char* kSeparator = "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
// Rates with 3 decimals, other numbers with 2, integers in full, missing or null as "–".
constexpr const char* kCvLine = "| Const. vel. | 1 | 1.23 | 1.00 | 2.35 | 12.50 | 2.50 | 0.123 | 0.877 | 1.000 | 30 |\n";
constexpr const char* kOracleLine = "| Oracle <&> | 4 | 0.50 | – | – | – | 0.00 | 1.000 | 0.000 | – | 30 |\n";

TEST(ReportTable, ColumnsNameTheHitDistance) {
  const auto columns = table_columns(1.5);
  ASSERT_EQ(columns.size(), 11u);
  EXPECT_EQ(columns[0].title, "Model");
  EXPECT_EQ(columns[0].key, "label");
  EXPECT_EQ(columns[7].title, "HitRate_5,1.5m");
  EXPECT_EQ(columns[7].key, "HitRate_5_1.5m");
  EXPECT_EQ(columns[8].key, "MissRate_5_2m");  // the devkit's fixed 2 m
  EXPECT_EQ(columns[10].key, "n");
}

TEST(ReportTable, RowsAgainstHandWrittenMarkdown) {
  EXPECT_EQ(markdown_table({cv_row(), oracle_row()}, 2.0), std::string(kHeader) + kSeparator + kCvLine + kOracleLine);
  EXPECT_EQ(markdown_table({}, 2.0), std::string(kHeader) + kSeparator);
}

TEST(ReportTable, SpreadOverSeedsAndIntervalsOverAgents) {
  json row = cv_row();
  row["std"] = {{"minADE_1", 0.0512}, {"HitRate_5_2m", 0.01}};
  row["ci95"] = {{"minADE_1", {1.1, 1.3749}}, {"MissRate_5_2m", {0.8, 0.95}}};
  const std::string table = markdown_table({row}, 2.0);
  EXPECT_NE(table.find("| Const. vel. | 1 | 1.23 ± 0.05 [1.10, 1.37] | 1.00 | 2.35 | 12.50 | 2.50 | 0.123 ± 0.010 | "
                       "0.877 [0.800, 0.950] | 1.000 | 30 |"),
            std::string::npos)
      << table;
}

TEST(ReportTable, TheHitRateColumnFollowsTheDistance) {
  json row = cv_row();
  row["HitRate_5_4m"] = 0.5;  // the 2 m value is not the one shown at 4 m
  const std::string table = markdown_table({row}, 4.0);
  EXPECT_NE(table.find("| HitRate_5,4m |"), std::string::npos) << table;
  EXPECT_NE(table.find("| 2.50 | 0.500 | 0.877 |"), std::string::npos) << table;
}

TEST(ReportTable, SetsTableWithCoveragePercentages) {
  const std::vector<json> sets = {
      {{"name", "fixed_eps4"}, {"kind", "fixed"}, {"epsilon_m", 4.0}, {"k", 12},
       {"val_coverage", {{{"covered", 0.5}}, {{"covered", 0.98765}}}}},
      {{"name", "hybrid_eps2.5"}, {"kind", "hybrid"}, {"epsilon_m", 2.5}, {"k", 20}, {"k_dynamic", 5},
       {"val_coverage", {{{"covered", 1.0}}, {{"covered", 0.0}}}}},
      {{"name", "fixed_k8"}, {"kind", "fixed"}, {"epsilon_m", 0.123456}, {"k", 8}, {"k_dynamic", 3},
       {"val_coverage", {{{"covered", 0.0004}}, {{"covered", 0.9996}}}}}};
  EXPECT_EQ(sets_markdown(sets, {2.0, 4.0}),
            "| set | kind | epsilon (m) | size | val coverage @2 m | val coverage @4 m |\n"
            "|---|---|---|---|---|---|\n"
            "| fixed_eps4 | fixed | 4 | 12 | 50.0% | 98.8% |\n"
            "| hybrid_eps2.5 | hybrid | 2.5 | 20 (5 dynamic) | 100.0% | 0.0% |\n"
            "| fixed_k8 | fixed | 0.123 | 8 | 0.0% | 100.0% |\n");  // k_dynamic shown for hybrids only
}

std::vector<std::string> models_of(const std::vector<const json*>& rows) {
  std::vector<std::string> out;
  for (const json* r : rows) out.push_back(r->at("model"));
  return out;
}

json row_of(const std::string& model, const std::string& kind) { return {{"model", model}, {"kind", kind}}; }

TEST(ReportSets, HeldOutFigurePlotsEveryKindThatHasCoverage) {
  COVERNET_SKIP_WITHOUT_PICTURES();
  // Two fixed sets, a hybrid and a speed-conditioned one (its x is the per-agent mean, not
  // its largest bin); the plot's pixels are viz's business (tests/viz). A set without
  // coverage is left out, and with none left there is no figure.
  const std::vector<json> sets = {
      {{"name", "fixed_eps2"}, {"kind", "fixed"}, {"k", 40}, {"val_coverage", {{{"covered", 0.6}}, {{"covered", 0.9}}}}},
      {{"name", "fixed_eps4"}, {"kind", "fixed"}, {"k", 3}, {"val_coverage", {{{"covered", 0.25}}, {{"covered", 0.75}}}}},
      {{"name", "hybrid_eps4"}, {"kind", "hybrid"}, {"k", 12}, {"val_coverage", {{{"covered", 0.4}}, {{"covered", 0.8}}}}},
      {{"name", "speed"}, {"kind", "speed_conditioned"}, {"k", 900}, {"elements_per_agent_mean", 300.0},
       {"val_coverage", {{{"covered", 0.7}}, {{"covered", 0.95}}}}},
      {{"name", "no_coverage"}, {"kind", "dynamic"}, {"k", 5}}};
  const fs::path dir = testing::temp_dir("report_pareto");
  ASSERT_TRUE(write_sets_pareto(sets, {2.0, 4.0}, 0, dir / "at2.png"));
  ASSERT_TRUE(write_sets_pareto(sets, {2.0, 4.0}, 1, dir / "at4.png"));
  const raster::Image two = raster::read_png(dir / "at2.png"), four = raster::read_png(dir / "at4.png");
  EXPECT_EQ(std::pair(two.cols, two.rows), (std::pair{800, 560}));
  EXPECT_NE(two.rgb, four.rgb);  // other coverages, another plot
  EXPECT_FALSE(write_sets_pareto({sets.back()}, {2.0, 4.0}, 0, dir / "none.png"));
  EXPECT_FALSE(fs::exists(dir / "none.png"));
  EXPECT_FALSE(write_sets_pareto(sets, {2.0, 4.0, 8.0}, 2, dir / "none.png"));  // no coverage at 8 m
}

TEST(ReportExamples, ConfiguredModelsInTheirOrder) {
  const std::vector<json> rows = {row_of("cv", "constant_velocity_heading"), row_of("oracle", "physics_oracle"),
                                  row_of("net", "covernet")};
  EvaluationConfig ev;
  ev.example_models = {"oracle", "missing", "cv"};
  EXPECT_EQ(models_of(example_rows(ev, rows)), (std::vector<std::string>{"oracle", "cv"}));
}

TEST(ReportExamples, DefaultIsFourModelsLearnedFirstInRowOrder) {
  const EvaluationConfig ev;
  // Two learned models and three physics ones: both learned, then the first two physics
  // ones, shown in the rows' order.
  const std::vector<json> mixed = {row_of("cv", "constant_velocity_heading"), row_of("mtp", "mtp"),
                                   row_of("oracle", "physics_oracle"), row_of("cv2", "constant_velocity_heading"),
                                   row_of("net", "covernet")};
  EXPECT_EQ(models_of(example_rows(ev, mixed)), (std::vector<std::string>{"cv", "mtp", "oracle", "net"}));
  // Five learned models: the first four; physics ones are left out.
  const std::vector<json> learned = {row_of("cv", "constant_velocity_heading"), row_of("a", "covernet"),
                                     row_of("b", "multipath"), row_of("c", "mtp"), row_of("d", "covernet"),
                                     row_of("e", "covernet")};
  EXPECT_EQ(models_of(example_rows(ev, learned)), (std::vector<std::string>{"a", "b", "c", "d"}));
  EXPECT_TRUE(example_rows(ev, {}).empty());
}

TEST(ReportExamples, AgentsSpreadOverTheTopSixtyPercentByOffset) {
  // Ten candidates, offsets 0..9 m (given out of order). Sorted by offset, largest first:
  // t9, t8, ..., t0. Three picks at quantiles 0.02, 0.22, 0.42 of ten: positions 0, 2, 4.
  std::vector<std::pair<double, std::string>> candidates;
  for (int i : {3, 7, 0, 9, 1, 5, 8, 2, 6, 4}) {
    std::string token = "t";  // (not "t" + to_string: GCC 12's false -Wrestrict at -O3)
    token += std::to_string(i);
    candidates.push_back({i, token});
  }
  EXPECT_EQ(example_tokens(candidates, 3), (std::vector<std::string>{"t9", "t7", "t5"}));
  // One pick: the largest offset. Equal offsets order by token.
  EXPECT_EQ(example_tokens({{1.0, "b"}, {2.0, "c"}, {2.0, "a"}}, 1), (std::vector<std::string>{"a"}));
  // Two candidates, five asked: quantiles 0.02 and 0.32 of two both land on the first.
  EXPECT_EQ(example_tokens({{1.0, "x"}, {2.0, "y"}}, 5), (std::vector<std::string>{"y"}));
  EXPECT_TRUE(example_tokens(candidates, 0).empty());
  EXPECT_TRUE(example_tokens({}, 3).empty());
}

// write_report on a run directory holding only a fixed set's file.
class WriteReport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::temp_dir("report_test");
    config_.name = "tiny <&>";
    config_.source = "tiny.json";
    config_.data.val_split = "val";
    config_.sets.coverage_epsilons_m = {2.0, 4.0};
    config_.evaluation.hit_distance_m = 2.0;
    // Three trajectories of two points each.
    fs::create_directories(dir_ / "sets");
    trajset::write_trajectory_set_npy(dir_ / "sets/fixed_eps4.npy",
                                      trajset::TrajectorySet(3, 2, {0, 1, 0, 2, 1, 1, 2, 2, -1, 1, -2, 2}));
    in_.config = &config_;
    in_.run_dir = dir_;
    in_.rows = {cv_row(), oracle_row()};
    in_.pending = {{"mtp", "needs the libtorch build"}};
    in_.sets = {{{"name", "fixed_eps4"}, {"kind", "fixed"}, {"epsilon_m", 4.0}, {"k", 3},
                 {"file", "sets/fixed_eps4.npy"}, {"val_coverage", {{{"covered", 0.25}}, {{"covered", 0.75}}}}}};
    in_.curve = {{"epsilon", {2.0, 4.0}}, {"fixed", {9, 3}}, {"hybrid", {7, 2}}, {"hybrid_dynamic", {4, 1}},
                 {"n_candidates", 40}};
    in_.data = {{"val_samples", 30}};
    in_.show_progress = false;
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  ExperimentConfig config_;
  ReportInput in_;
};

// Every test of this fixture but the next two looks at figures.
class WriteReportFigures : public WriteReport {
 protected:
  void SetUp() override {
    WriteReport::SetUp();
    COVERNET_SKIP_WITHOUT_PICTURES();
  }
};

// A build without cairo writes the same tables, no figures, and says why where the figures
// would be (in a build with cairo the figures are there and the sentence is not).
TEST_F(WriteReport, WithoutCairoTheTablesStayAndTheFiguresAreExplained) {
  const std::vector<std::string> written = write_report(in_);
  const std::string md = io::read_file(dir_ / "results.md");
  const std::string html = io::read_file(dir_ / "index.html");
  const json r = json::parse(io::read_file(dir_ / "results.json"));
  EXPECT_NE(md.find(std::string(kHeader) + kSeparator + kCvLine + kOracleLine), std::string::npos) << md;
  EXPECT_EQ(r.at("rows").size(), 2u);
  const bool explained = md.find("No figures: this build of covernet has no cairo") != std::string::npos;
  if (viz::pictures_available()) {
    EXPECT_FALSE(explained) << md;
    EXPECT_FALSE(r.at("figures").empty());
  } else {
    EXPECT_TRUE(explained) << md;
    EXPECT_NE(html.find("No figures: this build of covernet has no cairo"), std::string::npos) << html;
    EXPECT_TRUE(r.at("figures").empty());
    EXPECT_FALSE(fs::exists(dir_ / "figures"));
    EXPECT_EQ(std::set<std::string>(written.begin(), written.end()),
              (std::set<std::string>{"results.md", "results.json", "index.html"}));
  }
}

TEST_F(WriteReportFigures, WritesTheFilesItLists) {
  const std::vector<std::string> written = write_report(in_);
  const std::set<std::string> expected = {"figures/coverage_curve.png",    "figures/sets_heldout_2m.png",
                                          "figures/sets_heldout_4m.png",   "figures/hit_rate_vs_k.png",
                                          "figures/set_fixed_eps4.png",    "results.md",
                                          "results.json",                  "index.html"};
  EXPECT_EQ(std::set<std::string>(written.begin(), written.end()), expected);
  EXPECT_EQ(written.size(), expected.size());
  for (const auto& f : written) EXPECT_TRUE(fs::exists(dir_ / f)) << f;
  // No PredictHelper: no example pictures.
  EXPECT_FALSE(fs::exists(dir_ / "figures/examples.png"));
}

TEST_F(WriteReportFigures, FiguresHaveTheirSizes) {
  write_report(in_);
  auto size_of = [&](const char* f) {
    const raster::Image im = raster::read_png(dir_ / f);
    return std::pair{im.cols, im.rows};
  };
  // The line plots at viz's default 800 x 560; the set pictures at 420 x 480.
  EXPECT_EQ(size_of("figures/coverage_curve.png"), (std::pair{800, 560}));
  EXPECT_EQ(size_of("figures/hit_rate_vs_k.png"), (std::pair{800, 560}));
  EXPECT_EQ(size_of("figures/sets_heldout_2m.png"), (std::pair{800, 560}));
  EXPECT_EQ(size_of("figures/set_fixed_eps4.png"), (std::pair{420, 480}));
}

TEST_F(WriteReportFigures, ResultsJsonHoldsTheInputsAndTheFigures) {
  write_report(in_);
  const json r = json::parse(io::read_file(dir_ / "results.json"));
  EXPECT_EQ(r.at("name"), "tiny <&>");
  EXPECT_EQ(r.at("config"), "tiny.json");
  ASSERT_EQ(r.at("columns").size(), 11u);
  EXPECT_EQ(r.at("columns")[7], (json{{"title", "HitRate_5,2m"}, {"key", "HitRate_5_2m"}}));
  EXPECT_EQ(r.at("rows"), json({cv_row(), oracle_row()}));
  EXPECT_EQ(r.at("pending"), json::parse(R"([{"model": "mtp", "why": "needs the libtorch build"}])"));
  EXPECT_EQ(r.at("sets"), json(in_.sets));
  EXPECT_EQ(r.at("curve"), in_.curve);
  EXPECT_EQ(r.at("data"), in_.data);
  std::vector<std::string> files;
  for (const json& f : r.at("figures")) {
    files.push_back(f.at("file"));
    EXPECT_FALSE(f.at("caption").get<std::string>().empty()) << f;
  }
  EXPECT_EQ(files, (std::vector<std::string>{"figures/coverage_curve.png", "figures/sets_heldout_2m.png",
                                             "figures/sets_heldout_4m.png", "figures/hit_rate_vs_k.png",
                                             "figures/set_fixed_eps4.png"}));
}

TEST_F(WriteReportFigures, ResultsMarkdownHasTheTablesThePendingListAndTheFigures) {
  write_report(in_);
  const std::string md = io::read_file(dir_ / "results.md");
  EXPECT_EQ(md.rfind("# tiny <&>: results\n", 0), 0u) << md;
  EXPECT_NE(md.find("2 model(s) evaluated on the val split (synth data)"), std::string::npos) << md;
  EXPECT_NE(md.find(std::string(kHeader) + kSeparator + kCvLine + kOracleLine), std::string::npos) << md;
  EXPECT_NE(md.find("\n- mtp: needs the libtorch build\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| fixed_eps4 | fixed | 4 | 3 | 25.0% | 75.0% |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("](figures/coverage_curve.png)"), std::string::npos) << md;
  EXPECT_NE(md.find("](figures/hit_rate_vs_k.png)"), std::string::npos) << md;
  EXPECT_NE(md.find("### Sets on futures they never saw: val coverage within 2 m against elements per agent\n\n"
                    "![Sets on futures they never saw: val coverage within 2 m against elements per agent]"
                    "(figures/sets_heldout_2m.png)"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("### Fig. 7: trajectory sets\n\n![fixed_eps4: 3 trajectories (eps 4 m)](figures/set_fixed_eps4.png)"),
            std::string::npos)
      << md;
}

TEST_F(WriteReportFigures, IndexHtmlEscapesAndLinksRelatively) {
  write_report(in_);
  const std::string html = io::read_file(dir_ / "index.html");
  EXPECT_NE(html.find("<title>tiny &lt;&amp;&gt; results</title>"), std::string::npos);
  EXPECT_EQ(html.find("tiny <&>"), std::string::npos);
  EXPECT_NE(html.find("<tr><td>Oracle &lt;&amp;&gt;</td><td>4</td><td>0.50</td><td>–</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>1.000</td>"), std::string::npos);  // cv's OffRoadRate 0.9996
  EXPECT_NE(html.find("<li>mtp: needs the libtorch build</li>"), std::string::npos);
  EXPECT_NE(html.find("<tr><td>fixed_eps4</td><td>fixed</td><td>4</td><td>3</td><td>25.0%</td><td>75.0%</td></tr>"),
            std::string::npos);
  for (const char* f : {"figures/coverage_curve.png", "figures/hit_rate_vs_k.png", "figures/set_fixed_eps4.png"}) {
    EXPECT_NE(html.find(std::string("src=\"") + f + "\""), std::string::npos) << f;
  }
  EXPECT_NE(html.find("href=\"results.md\""), std::string::npos);
  EXPECT_NE(html.find("href=\"results.json\""), std::string::npos);
}

// Where a result came from travels with it: the CPU and the libtorch build, and a model
// trained elsewhere says so.
TEST_F(WriteReport, TheMachineIsRecordedAndAModelTrainedElsewhereIsNamed) {
  const core::MachineInfo here = core::this_machine();
  in_.trained_on = {{"train/covernet", machine_record()},
                    {"train/mtp", {{"cpu", "Some GPU Host CPU"}, {"logical_cores", 64},
                                   {"learned_models", "libtorch 2.11.0, CUDA, 8 GPUs visible"}}}};
  write_report(in_);
  const json r = json::parse(io::read_file(dir_ / "results.json"));
  EXPECT_EQ(r.at("machine").at("cpu"), here.cpu);
  EXPECT_EQ(r.at("machine").at("logical_cores"), here.logical_cores);
  EXPECT_EQ(r.at("machine").at("learned_models"), learned_models_backend());
  EXPECT_EQ(r.at("trained_on"), in_.trained_on);
  const std::string md = io::read_file(dir_ / "results.md");
  EXPECT_NE(md.find("Written on " + here.cpu + " (" + std::to_string(here.logical_cores) + " logical cores), " +
                    learned_models_backend() + "."),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("train/mtp ran on Some GPU Host CPU, libtorch 2.11.0, CUDA, 8 GPUs visible."), std::string::npos);
  EXPECT_EQ(md.find("train/covernet ran on"), std::string::npos) << "trained here: not repeated";
  EXPECT_NE(io::read_file(dir_ / "index.html").find("train/mtp ran on Some GPU Host CPU"), std::string::npos);
}

TEST_F(WriteReport, NothingToPlotLeavesThePlotsOut) {
  in_.rows.clear();
  in_.sets.clear();
  in_.curve = nullptr;
  in_.pending.clear();
  const std::vector<std::string> written = write_report(in_);
  EXPECT_EQ(std::set<std::string>(written.begin(), written.end()),
            (std::set<std::string>{"results.md", "results.json", "index.html"}));
  const json r = json::parse(io::read_file(dir_ / "results.json"));
  EXPECT_TRUE(r.at("rows").empty());
  EXPECT_TRUE(r.at("pending").empty());
  EXPECT_TRUE(r.at("figures").empty());
  EXPECT_TRUE(r.at("curve").is_null());
  const std::string md = io::read_file(dir_ / "results.md");
  EXPECT_NE(md.find(std::string(kHeader) + kSeparator + "\n"), std::string::npos) << md;
  EXPECT_EQ(md.find("Fig. 7"), std::string::npos) << md;
}

}  // namespace
}  // namespace covernet::experiment
