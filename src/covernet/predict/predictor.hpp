#pragma once
// What every predictor offers, from the physics baselines to the learned models
// (CoverNet, MTP, MultiPath in model/): one agent at one sample in, one Prediction in
// the global frame out.

#include <span>
#include <string>
#include <vector>

#include "covernet/data/agent_sample.hpp"
#include "covernet/predict/prediction.hpp"

namespace covernet::predict {

class Predictor {
 public:
  virtual ~Predictor() = default;

  // The name the CLI knows it by, e.g. "constant_velocity_heading".
  virtual std::string name() const = 0;

  // The prediction for `sample`, carrying its instance and sample tokens. Implementations
  // must return a Prediction that passes validate() with their own mode count: finite
  // global coordinates, one probability per mode. Throws InputError when the sample
  // lacks what the predictor needs (e.g. the ground-truth future for an oracle).
  virtual Prediction predict(const data::AgentSample& sample) const = 0;

  // Many samples at once; learned models override it to batch on their device.
  virtual std::vector<Prediction> predict_batch(std::span<const data::AgentSample> samples) const {
    std::vector<Prediction> out;
    out.reserve(samples.size());
    for (const auto& s : samples) out.push_back(predict(s));
    return out;
  }
};

}  // namespace covernet::predict
