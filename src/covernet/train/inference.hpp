#pragma once
// The inference entry point for a C++ program that embeds covernet (docs/library.md
// "Inference"): a trained checkpoint (RUN_DIR/best.pt of `covernet train` or of an
// experiment's model) as a function from one agent's input raster and state to its modes,
// with probabilities, in the agent frame.
//
// Nothing of nuScenes is needed: the caller draws the raster (raster::Rasterizer with
// raster_options(), or its own renderer drawing the same picture) and gives the agent's
// kinematics. This header is torch-free, so a consumer's own sources compile without
// libtorch's headers; the program links covernet::train (and so libtorch).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "covernet/data/agent_sample.hpp"
#include "covernet/geometry/pose2.hpp"
#include "covernet/raster/raster_options.hpp"

namespace covernet::train {

// One agent's input.
struct AgentInput {
  // rows x cols x 3 bytes, row-major RGB (raster::Image's layout): the raster of the
  // checkpoint's raster_options(), the agent at its anchor, heading up.
  std::span<const std::uint8_t> rgb;
  // Speed m/s, longitudinal acceleration m/s^2, heading change rate rad/s, each with a
  // validity flag (1 known, 0 unknown: then the value must be 0). data::model_input_kinematics
  // gives it from an AgentSample; model/model_inputs.hpp has the NaN policy.
  data::ModelKinematics state;
};

// One agent's prediction: at most `top` modes, most probable first.
struct AgentModes {
  // Each mode: horizon points at 0.5 s steps after the present, agent frame (+x right,
  // +y ahead of the agent, metres).
  std::vector<std::vector<geometry::Vec2>> modes;
  // One per mode, renormalised to sum to 1 over the kept modes.
  std::vector<double> probabilities;
};

// A trained model ready to predict. Copies share the model. predict() and predict_batch()
// are const and may be called from several threads at once: the model stays in eval mode
// and runs without gradients.
class InferenceModel {
 public:
  // Reads a checkpoint written by the trainer (best.pt or last.pt) and puts the model on
  // `device` (auto, cpu, cuda, cuda:N: train/device.hpp; auto takes a GPU when this
  // libtorch has one). InputError for a missing, damaged or foreign file, or a device this
  // process does not have.
  static InferenceModel load(const std::filesystem::path& checkpoint, const std::string& device = "auto");

  // The raster the model was trained on: size, resolution, the agent's anchor, layers.
  const raster::RasterOptions& raster_options() const;
  int rows() const;  // raster rows (pixels)
  int cols() const;  // raster columns (pixels)
  std::string kind() const;      // covernet, mtp, multipath, ... (config/kinds.hpp spelling)
  std::int64_t horizon() const;  // points per mode
  std::string device() const;    // where it runs, libtorch's spelling ("cpu", "cuda:0")

  // The `top` most probable modes (>= 1; fewer when the model has fewer). InputError when
  // the raster is not rows() x cols() x 3 bytes or the state breaks the NaN policy.
  AgentModes predict(const AgentInput& agent, int top = 25) const;
  // Many agents in one forward pass, in order; the errors name the agent's index.
  std::vector<AgentModes> predict_batch(std::span<const AgentInput> agents, int top = 25) const;

  struct Impl;  // train/inference.cpp; make_inference_model (trainer.hpp) builds one

  explicit InferenceModel(std::shared_ptr<const Impl> impl);

 private:
  std::shared_ptr<const Impl> impl_;
};

}  // namespace covernet::train
