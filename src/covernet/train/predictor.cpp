// The learned Predictor: raster -> model (eval mode, no gradients) -> modes ranked by
// probability -> global frame.

#include <cmath>

#include "covernet/core/error.hpp"
#include "covernet/geometry/frames.hpp"
#include "covernet/train/device.hpp"
#include "covernet/train/trainer.hpp"

namespace covernet::train {

namespace {

class LearnedPredictor final : public predict::Predictor {
 public:
  LearnedPredictor(std::shared_ptr<model::TrajectoryModelImpl> model, RenderFn render, int rows, int cols, int top,
                   std::string name, std::shared_ptr<void> keep_alive)
      : model_(std::move(model)),
        render_(std::move(render)),
        rows_(rows),
        cols_(cols),
        top_(top),
        name_(std::move(name)),
        keep_alive_(std::move(keep_alive)) {
    if (!model_ || !render_ || rows_ < 1 || cols_ < 1 || top_ < 1) {
      throw std::invalid_argument("make_learned_predictor: needs a model, a raster source, a size and top >= 1");
    }
  }

  std::string name() const override { return name_; }

  predict::Prediction predict(const data::AgentSample& sample) const override {
    return std::move(predict_batch({&sample, 1}).front());
  }

  std::vector<predict::Prediction> predict_batch(std::span<const data::AgentSample> samples) const override {
    std::vector<predict::Prediction> out;
    if (samples.empty()) return out;
    const auto n = static_cast<std::int64_t>(samples.size());
    const std::size_t image_floats = 3 * static_cast<std::size_t>(rows_) * static_cast<std::size_t>(cols_);
    std::vector<float> images(samples.size() * image_floats), state(samples.size() * kStateSize);
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(rows_) * cols_ * 3);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      std::fill(rgb.begin(), rgb.end(), 0);
      render_(samples[i], rgb);
      rgb_to_chw(rgb, rows_, cols_, images.data() + i * image_floats);
      const auto s = model_state(samples[i]);
      std::copy(s.begin(), s.end(), state.begin() + i * kStateSize);
    }
    torch::Tensor modes, probabilities;
    {
      torch::NoGradGuard no_grad;
      const bool was_training = model_->is_training();
      model_->eval();
      // The model's device (a GPU for a model trained or loaded there); results back on
      // the CPU in double.
      const torch::Device device = device_of(*model_);
      const model::ModelOutput output =
          model_->forward(to_device(torch::from_blob(images.data(), {n, 3, rows_, cols_}, torch::kFloat32), device),
                          to_device(torch::from_blob(state.data(), {n, kStateSize}, torch::kFloat32), device));
      if (was_training) model_->train();
      modes = output.modes.to(torch::kCPU, torch::kFloat64).contiguous();
      probabilities = output.probabilities.to(torch::kCPU, torch::kFloat64).contiguous();
    }
    if (modes.dim() != 4 || modes.size(0) != n || modes.size(3) != 2 || probabilities.dim() != 2 ||
        probabilities.size(0) != n || probabilities.size(1) != modes.size(1)) {
      throw std::runtime_error("model output of unexpected shape: modes " + shape(modes) + ", probabilities " +
                               shape(probabilities) + " for a batch of " + std::to_string(n));
    }
    const std::int64_t m = modes.size(1), t = modes.size(2);
    const double* mp = modes.data_ptr<double>();
    const double* pp = probabilities.data_ptr<double>();
    out.reserve(samples.size());
    for (std::int64_t b = 0; b < n; ++b) {
      const data::AgentSample& s = samples[b];
      const geometry::AgentFrame frame(s.position(), s.rotation);
      std::vector<double> p(pp + b * m, pp + (b + 1) * m);
      for (double& v : p) {
        if (!std::isfinite(v) || v < 0.0) {
          throw std::runtime_error(located(s.token(), "the model gave a probability that is negative or not finite"));
        }
      }
      const std::vector<std::size_t> order = predict::modes_by_probability(p);
      const std::size_t keep = std::min<std::size_t>(order.size(), static_cast<std::size_t>(top_));
      predict::Prediction pred;
      pred.instance_token = s.instance_token;
      pred.sample_token = s.sample_token;
      double sum = 0.0;
      for (std::size_t k = 0; k < keep; ++k) sum += p[order[k]];
      for (std::size_t k = 0; k < keep; ++k) {
        const std::size_t mode = order[k];
        std::vector<geometry::Vec2> local(static_cast<std::size_t>(t));
        for (std::int64_t i = 0; i < t; ++i) {
          local[i] = {mp[((b * m + mode) * t + i) * 2], mp[((b * m + mode) * t + i) * 2 + 1]};
        }
        pred.modes.push_back(frame.to_global(local));
        pred.probabilities.push_back(sum > 0.0 ? p[mode] / sum : 1.0 / static_cast<double>(keep));
      }
      out.push_back(std::move(pred));
    }
    return out;
  }

 private:
  static std::string shape(const torch::Tensor& t) {
    std::string s = "[";
    for (std::int64_t i = 0; i < t.dim(); ++i) s += (i ? ", " : "") + std::to_string(t.size(i));
    return s + "]";
  }

  std::shared_ptr<model::TrajectoryModelImpl> model_;
  RenderFn render_;
  int rows_, cols_, top_;
  std::string name_;
  std::shared_ptr<void> keep_alive_;
};

}  // namespace

std::unique_ptr<predict::Predictor> make_learned_predictor(std::shared_ptr<model::TrajectoryModelImpl> model,
                                                           RenderFn render, int rows, int cols, int top,
                                                           std::string name, std::shared_ptr<void> keep_alive) {
  return std::make_unique<LearnedPredictor>(std::move(model), std::move(render), rows, cols, top, std::move(name),
                                            std::move(keep_alive));
}

}  // namespace covernet::train
