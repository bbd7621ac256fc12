// Seeded mutation fuzzing of checkpoints (tests/io/mutation_fuzz.hpp): a real last.pt of
// the tiny model with its bytes mutated (the header and CRC must catch every change), and
// its payload mutated under a recomputed, valid CRC (as a buggy writer or a hand-edited
// file would give), which libtorch's archive reader and our meta checks must refuse with
// an InputError naming the file — never a crash, a c10::Error or a json::exception.

#include <gtest/gtest.h>

#include <fstream>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/train/checkpoint.hpp"
#include "covernet/train/trainer.hpp"
#include "../io/mutation_fuzz.hpp"
#include "../support/test_paths.hpp"
#include "tiny_model.hpp"

namespace covernet::train {
namespace {

namespace fs = std::filesystem;
namespace fuzz = covernet::testing::fuzz;

// One epoch of the tiny model: RUN_DIR/last.pt and best.pt.
fs::path tiny_run(const std::string& name) {
  const fs::path dir = covernet::testing::temp_dir(name);
  TrainConfig c = testing::tiny_config();
  c.epochs = 1;
  TrainInputs in = testing::tiny_inputs(8, 3, 4);
  in.make_model = testing::make_tiny_model;
  RunOptions options;
  options.show_progress = false;
  set_compute_threads(c.threads);
  train_on(c, in, dir, options);
  return dir;
}

TEST(CheckpointFuzz, EveryChangedByteIsCaughtByTheHeaderOrTheCrc) {
  const fs::path dir = tiny_run("ckpt_fuzz_header");
  const std::string original = io::read_file(dir / "last.pt");
  ASSERT_GT(original.size(), kCheckpointHeaderBytes);
  const fs::path target = dir / "mutated.pt";
  int intact = 0;
  fuzz::run({original}, fuzz::scaled(600), 41,
            {"checkpoint_header", target.string(), {"byte", "version", "CRC-32"}, false},
            [&](const std::string& input) {
              std::ofstream(target, std::ios::binary | std::ios::trunc) << input;
              const std::string payload = read_checkpoint_file(target);
              // What reads back intact must be the original: a mutation the CRC missed
              // would be silent corruption.
              if (payload != original.substr(kCheckpointHeaderBytes)) {
                throw std::logic_error("a changed checkpoint passed the header and CRC checks");
              }
              ++intact;
            });
  EXPECT_GT(intact, 0);
  fs::remove_all(dir);
}

TEST(CheckpointFuzz, ADamagedArchiveUnderAValidCrcIsAnInputError) {
  const fs::path dir = tiny_run("ckpt_fuzz_payload");
  const std::string payload = read_checkpoint_file(dir / "last.pt");
  const fs::path target = dir / "mutated.pt";
  fuzz::run({payload}, fuzz::scaled(300), 42,
            {"checkpoint_payload", target.string(), {"archive", "checkpoint meta", "weights", "config"}, false},
            [&](const std::string& input) {
              write_checkpoint_file(target, input, {.keep_previous = false});
              const LoadedModel m = load_checkpoint_model(target, testing::make_tiny_model);
              // What loads must be usable: a forward pass on one raster.
              torch::NoGradGuard no_grad;
              m.model->forward(torch::zeros({1, 3, testing::kTinyRows, testing::kTinyCols}),
                               torch::zeros({1, kStateSize}));
            });
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::train
