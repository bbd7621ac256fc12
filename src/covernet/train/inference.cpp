// InferenceModel, and the model run it shares with the learned Predictor (predictor.cpp):
// CPU float inputs -> the model's device -> modes ranked by probability, agent frame.

#include "covernet/train/inference.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/predict/prediction.hpp"
#include "covernet/train/device.hpp"
#include "covernet/train/trainer.hpp"

namespace covernet::train {

namespace {

std::string shape(const torch::Tensor& t) {
  std::string s = "[";
  for (std::int64_t i = 0; i < t.dim(); ++i) s += (i ? ", " : "") + std::to_string(t.size(i));
  return s + "]";
}

void check_top(int top) {
  if (top < 1) throw InputError("top = " + std::to_string(top) + ": must be >= 1 (modes kept per prediction)");
}

}  // namespace

std::vector<AgentModes> run_ranked(model::TrajectoryModelImpl& model, const float* images, const float* state,
                                   std::int64_t n, int rows, int cols, int top,
                                   const std::function<std::string(std::int64_t)>& name_of) {
  std::vector<AgentModes> out;
  if (n == 0) return out;
  // from_blob does not copy; to_device copies onto the model's device (a GPU for a model
  // trained or loaded there) and leaves CPU tensors as they are. The float arrays are
  // only read: the const_cast is libtorch's signature, not a write.
  const torch::Device device = device_of(model);
  const model::ModelOutput output =
      model.forward(to_device(torch::from_blob(const_cast<float*>(images), {n, 3, rows, cols}, torch::kFloat32), device),
                    to_device(torch::from_blob(const_cast<float*>(state), {n, kStateSize}, torch::kFloat32), device));
  // Results back on the CPU in double: probabilities are ranked and renormalised there.
  const torch::Tensor modes = output.modes.to(torch::kCPU, torch::kFloat64).contiguous();
  const torch::Tensor probabilities = output.probabilities.to(torch::kCPU, torch::kFloat64).contiguous();
  if (modes.dim() != 4 || modes.size(0) != n || modes.size(3) != 2 || probabilities.dim() != 2 ||
      probabilities.size(0) != n || probabilities.size(1) != modes.size(1)) {
    throw std::runtime_error("model output of unexpected shape: modes " + shape(modes) + ", probabilities " +
                             shape(probabilities) + " for a batch of " + std::to_string(n));
  }
  const std::int64_t m = modes.size(1), t = modes.size(2);
  const double* mp = modes.data_ptr<double>();
  const double* pp = probabilities.data_ptr<double>();
  out.reserve(static_cast<std::size_t>(n));
  for (std::int64_t b = 0; b < n; ++b) {
    std::vector<double> p(pp + b * m, pp + (b + 1) * m);
    for (double v : p) {
      if (!std::isfinite(v) || v < 0.0) {
        throw std::runtime_error(located(name_of(b), "the model gave a probability that is negative or not finite"));
      }
    }
    const std::vector<std::size_t> order = predict::modes_by_probability(p);
    const std::size_t keep = std::min<std::size_t>(order.size(), static_cast<std::size_t>(top));
    double sum = 0.0;
    for (std::size_t k = 0; k < keep; ++k) sum += p[order[k]];
    AgentModes agent;
    for (std::size_t k = 0; k < keep; ++k) {
      const auto mode = static_cast<std::int64_t>(order[k]);
      std::vector<geometry::Vec2> points(static_cast<std::size_t>(t));
      for (std::int64_t i = 0; i < t; ++i) {
        points[static_cast<std::size_t>(i)] = {mp[((b * m + mode) * t + i) * 2], mp[((b * m + mode) * t + i) * 2 + 1]};
      }
      agent.modes.push_back(std::move(points));
      // A model whose kept probabilities are all 0 (every mass on modes beyond `top` is
      // impossible, as these are the most probable): uniform, so the sum stays 1.
      agent.probabilities.push_back(sum > 0.0 ? p[order[k]] / sum : 1.0 / static_cast<double>(keep));
    }
    out.push_back(std::move(agent));
  }
  return out;
}

struct InferenceModel::Impl {
  std::shared_ptr<model::TrajectoryModelImpl> model;
  raster::RasterOptions raster;
  std::string kind;
  std::int64_t horizon = 0;
  torch::Device device{torch::kCPU};
};

InferenceModel::InferenceModel(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {
  if (!impl_ || !impl_->model) throw std::invalid_argument("InferenceModel: no model");
}

InferenceModel make_inference_model(std::shared_ptr<model::TrajectoryModelImpl> model,
                                    const raster::RasterOptions& raster) {
  if (!model) throw std::invalid_argument("make_inference_model: no model");
  const model::ModelConfig& config = model->config();
  if (config.input_rows != raster.rows() || config.input_cols != raster.cols()) {
    throw InputError("the model takes " + std::to_string(config.input_rows) + "x" +
                     std::to_string(config.input_cols) + " rasters, its raster options draw " +
                     std::to_string(raster.rows()) + "x" + std::to_string(raster.cols()));
  }
  // Eval mode once, here, and never switched back: that is what lets predict() run on
  // several threads at once (a mode switch is a write to every module).
  model->eval();
  auto impl = std::make_shared<InferenceModel::Impl>();
  impl->device = device_of(*model);
  impl->model = std::move(model);
  impl->raster = raster;
  impl->kind = std::string(config::name(config.kind));
  impl->horizon = config.horizon_points;
  return InferenceModel(std::move(impl));
}

InferenceModel InferenceModel::load(const std::filesystem::path& checkpoint, const std::string& device) {
  const torch::Device on = resolve_device(device, "device");
  LoadedModel loaded = load_checkpoint_model(checkpoint);
  loaded.model->to(on);
  if (loaded.config.channels_last) to_channels_last(*loaded.model);
  return make_inference_model(loaded.model, loaded.config.raster);
}

const raster::RasterOptions& InferenceModel::raster_options() const { return impl_->raster; }
int InferenceModel::rows() const { return impl_->raster.rows(); }
int InferenceModel::cols() const { return impl_->raster.cols(); }
std::string InferenceModel::kind() const { return impl_->kind; }
std::int64_t InferenceModel::horizon() const { return impl_->horizon; }
std::string InferenceModel::device() const { return impl_->device.str(); }

AgentModes InferenceModel::predict(const AgentInput& agent, int top) const {
  return std::move(predict_batch({&agent, 1}, top).front());
}

std::vector<AgentModes> InferenceModel::predict_batch(std::span<const AgentInput> agents, int top) const {
  check_top(top);
  const int rows = this->rows(), cols = this->cols();
  const std::size_t plane = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  const auto where = [](std::int64_t b) { return "agent " + std::to_string(b); };
  std::vector<float> images(agents.size() * 3 * plane), state(agents.size() * kStateSize);
  for (std::size_t b = 0; b < agents.size(); ++b) {
    const AgentInput& a = agents[b];
    if (a.rgb.size() != plane * 3) {
      throw InputError(located(where(static_cast<std::int64_t>(b)),
                               "the raster has " + std::to_string(a.rgb.size()) + " bytes; the model takes " +
                                   std::to_string(rows) + " x " + std::to_string(cols) + " x 3 = " +
                                   std::to_string(plane * 3) + " (RGB, row-major)"));
    }
    rgb_to_chw(a.rgb, rows, cols, images.data() + b * 3 * plane);
    const auto row = model_state(a.state);
    std::copy(row.begin(), row.end(), state.begin() + static_cast<std::ptrdiff_t>(b * kStateSize));
  }
  // The models' forward checks the state rows (model/model_inputs.hpp's NaN policy) and
  // names the row; say which agent that is in our terms too.
  torch::NoGradGuard no_grad;
  try {
    return run_ranked(*impl_->model, images.data(), state.data(), static_cast<std::int64_t>(agents.size()), rows,
                      cols, top, where);
  } catch (const InputError& e) {
    throw InputError(std::string("predict_batch: ") + e.what());
  }
}

}  // namespace covernet::train
