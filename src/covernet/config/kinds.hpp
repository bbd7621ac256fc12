#pragma once
// The kinds a config names, as enums with one spelling each (the spelling of config files,
// CLI flags and JSON outputs). parse<E>(text) reads a spelling, name(e) writes it,
// choices<E>() lists them for messages ("covernet, mtp, multipath").
// FadeMode (raster/raster_options.hpp) and trajset::Metric (the matching) have their own
// parse and name helpers in their modules.

#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace covernet::config {

// The learned models (model/models.hpp).
enum class ModelKind { kCoverNet, kMtp, kMultiPath };
// The image backbones (model/backbone.hpp); kTiny is a small net for tests and demos.
enum class Backbone { kResNet18, kResNet34, kResNet50, kTiny };
enum class Optimizer { kSgd, kAdam };
// Mixed precision of a training step (train/device.hpp): none (float32), bf16 autocast,
// or fp16 autocast with a dynamic loss scale.
enum class MixedPrecision { kNone, kBf16, kFp16 };
// What training does when its estimated step memory exceeds what the device has
// (train/memory_plan.hpp): split the batch into more micro-batches, refuse, or not check.
enum class MemoryFit { kMicroBatches, kRefuse, kOff };
// Where an experiment's data come from: the built-in synthetic world or a dataroot.
enum class DataSource { kSynth, kNuScenes };
// The trajectory-set families of paper §3.2-3.3.
enum class SetKind { kFixed, kDynamic, kHybrid };
// What an experiment's model entry is: a physics baseline or a learned model.
enum class PredictorKind { kConstantVelocityHeading, kPhysicsOracle, kMtp, kMultiPath, kCoverNet };
// A state-dependent element a CoverNet adds to its set (model/models.hpp): none, or the
// constant-velocity-and-heading trajectory at the agent's speed (predict/physics.hpp).
enum class PhysicsElement { kNone, kConstantVelocityHeading };

template <typename E>
struct Spelling {
  E value;
  std::string_view name;
};

// The spellings of each enum, in documentation order.
template <typename E>
std::span<const Spelling<E>> spellings();

template <>
std::span<const Spelling<ModelKind>> spellings();
template <>
std::span<const Spelling<Backbone>> spellings();
template <>
std::span<const Spelling<Optimizer>> spellings();
template <>
std::span<const Spelling<MixedPrecision>> spellings();
template <>
std::span<const Spelling<MemoryFit>> spellings();
template <>
std::span<const Spelling<DataSource>> spellings();
template <>
std::span<const Spelling<SetKind>> spellings();
template <>
std::span<const Spelling<PredictorKind>> spellings();
template <>
std::span<const Spelling<PhysicsElement>> spellings();

template <typename E>
std::optional<E> parse(std::string_view text) {
  for (const Spelling<E>& s : spellings<E>()) {
    if (s.name == text) return s.value;
  }
  return std::nullopt;
}

template <typename E>
std::string_view name(E value) {
  for (const Spelling<E>& s : spellings<E>()) {
    if (s.value == value) return s.name;
  }
  return "?";
}

template <typename E>
std::string choices() {
  std::string out;
  for (const Spelling<E>& s : spellings<E>()) out += (out.empty() ? "" : ", ") + std::string(s.name);
  return out;
}

// The learned kind of a predictor kind (nullopt for the physics baselines).
std::optional<ModelKind> learned_kind(PredictorKind kind);

}  // namespace covernet::config
