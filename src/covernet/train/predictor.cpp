// The learned Predictor: raster -> model (eval mode, no gradients) -> modes ranked by
// probability -> global frame.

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
    std::vector<AgentModes> ranked;
    {
      torch::NoGradGuard no_grad;
      const bool was_training = model_->is_training();
      model_->eval();
      ranked = run_ranked(*model_, images.data(), state.data(), n, rows_, cols_, top_,
                          [&](std::int64_t b) { return samples[static_cast<std::size_t>(b)].token(); });
      if (was_training) model_->train();
    }
    out.reserve(samples.size());
    for (std::size_t b = 0; b < samples.size(); ++b) {
      const data::AgentSample& s = samples[b];
      const geometry::AgentFrame frame(s.position(), s.rotation);
      predict::Prediction pred;
      pred.instance_token = s.instance_token;
      pred.sample_token = s.sample_token;
      for (const auto& local : ranked[b].modes) pred.modes.push_back(frame.to_global(local));
      pred.probabilities = std::move(ranked[b].probabilities);
      out.push_back(std::move(pred));
    }
    return out;
  }

 private:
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
