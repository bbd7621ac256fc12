// The `covernet synth` contract: the flags of issue 5, a JSON summary as the last stdout
// line, the PNG overview, determinism across runs, and bad flags that exit non-zero.

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "../support/test_paths.hpp"
#include "covernet/viz/canvas.hpp"
#include "run_cli.hpp"

namespace covernet {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_cli;

TEST(SynthCli, WritesADatarootAndSummarises) {
  const fs::path dir = covernet::testing::temp_dir("cli_synth");
  const std::string out = (dir / "root").string(), png = (dir / "overview.png").string();
  // The overview is a picture: a build without cairo refuses it, naming the flag.
  const bool pictures = viz::pictures_available();
  if (!pictures) {
    const auto refused = run_cli("synth --out " + out + " --scenes 3 --seed 5 --png " + png + " --quiet", dir.string());
    EXPECT_NE(refused.exit_code, 0);
    EXPECT_NE(refused.err.find("--png: this build of covernet has no cairo"), std::string::npos) << refused.err;
    EXPECT_FALSE(fs::exists(out));
  }
  const auto r = run_cli("synth --out " + out + " --scenes 3 --seed 5" + (pictures ? " --png " + png : "") + " --quiet",
                         dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(r.last_line());
  EXPECT_EQ(s["scenes"], 3);
  EXPECT_EQ(s["samples"], 120);
  EXPECT_GT(s["annotations"].get<int>(), 120 * 20);
  EXPECT_EQ(s["split"]["train"]["scenes"].get<int>() + s["split"]["val"]["scenes"].get<int>(), 3);
  EXPECT_EQ(s["split"]["train"]["samples"].get<int>() + s["split"]["val"]["samples"].get<int>(),
            s["prediction_samples"].get<int>());
  EXPECT_GT(s["prediction_samples"].get<int>(), 300);
  EXPECT_TRUE(s["seconds"].is_number());
  EXPECT_TRUE(fs::exists(fs::path(out) / "v1.0-synth" / "sample_annotation.json"));
  EXPECT_TRUE(fs::exists(fs::path(out) / "maps" / "prediction" / "splits.json"));
  if (pictures) {
    ASSERT_TRUE(fs::exists(png));
    EXPECT_GT(fs::file_size(png), 10000u);
  }

  // Same seed again, other version name: identical annotations; other seed: different.
  const std::string again = (dir / "again").string(), other = (dir / "other").string();
  ASSERT_EQ(run_cli("synth --out " + again + " --scenes 3 --seed 5 --version v1.0-x --quiet", dir.string()).exit_code, 0);
  ASSERT_EQ(run_cli("synth --out " + other + " --scenes 3 --seed 6 --quiet", dir.string()).exit_code, 0);
  EXPECT_EQ(testing::slurp(out + "/v1.0-synth/sample_annotation.json"),
            testing::slurp(again + "/v1.0-x/sample_annotation.json"));
  EXPECT_NE(testing::slurp(out + "/v1.0-synth/sample_annotation.json"),
            testing::slurp(other + "/v1.0-synth/sample_annotation.json"));
  fs::remove_all(dir);
}

TEST(SynthCli, RejectsBadFlagsNamingThem) {
  const fs::path dir = covernet::testing::temp_dir("cli_synth_bad");
  auto r = run_cli("synth --out " + (dir / "root").string() + " --scenes 0", dir.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("scenes"), std::string::npos) << r.err;
  r = run_cli("synth --out " + (dir / "root").string() + " --seconds 3", dir.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("scene_seconds"), std::string::npos) << r.err;
  r = run_cli("synth --out " + (dir / "root").string() + " --png " + (dir / "missing" / "x.png").string(), dir.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--png"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "root"));  // nothing written before the flags are checked
  r = run_cli("synth --scenes 2", dir.string());
  EXPECT_NE(r.exit_code, 0);  // --out is required
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet
