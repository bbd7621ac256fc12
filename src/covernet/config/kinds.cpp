#include "covernet/config/kinds.hpp"

namespace covernet::config {

namespace {

constexpr std::array<Spelling<ModelKind>, 3> kModelKinds{
    {{ModelKind::kCoverNet, "covernet"}, {ModelKind::kMtp, "mtp"}, {ModelKind::kMultiPath, "multipath"}}};
constexpr std::array<Spelling<Backbone>, 4> kBackbones{{{Backbone::kResNet18, "resnet18"},
                                                        {Backbone::kResNet34, "resnet34"},
                                                        {Backbone::kResNet50, "resnet50"},
                                                        {Backbone::kTiny, "tiny"}}};
constexpr std::array<Spelling<Optimizer>, 2> kOptimizers{{{Optimizer::kSgd, "sgd"}, {Optimizer::kAdam, "adam"}}};
constexpr std::array<Spelling<MixedPrecision>, 3> kMixedPrecisions{
    {{MixedPrecision::kNone, "none"}, {MixedPrecision::kBf16, "bf16"}, {MixedPrecision::kFp16, "fp16"}}};
constexpr std::array<Spelling<MemoryFit>, 3> kMemoryFits{
    {{MemoryFit::kMicroBatches, "micro_batches"}, {MemoryFit::kRefuse, "refuse"}, {MemoryFit::kOff, "off"}}};
constexpr std::array<Spelling<DataSource>, 2> kDataSources{
    {{DataSource::kSynth, "synth"}, {DataSource::kNuScenes, "nuscenes"}}};
constexpr std::array<Spelling<SetKind>, 3> kSetKinds{
    {{SetKind::kFixed, "fixed"}, {SetKind::kDynamic, "dynamic"}, {SetKind::kHybrid, "hybrid"}}};
constexpr std::array<Spelling<PredictorKind>, 5> kPredictorKinds{
    {{PredictorKind::kConstantVelocityHeading, "constant_velocity_heading"},
     {PredictorKind::kPhysicsOracle, "physics_oracle"},
     {PredictorKind::kMtp, "mtp"},
     {PredictorKind::kMultiPath, "multipath"},
     {PredictorKind::kCoverNet, "covernet"}}};
constexpr std::array<Spelling<PhysicsElement>, 2> kPhysicsElements{
    {{PhysicsElement::kNone, "none"}, {PhysicsElement::kConstantVelocityHeading, "constant_velocity_heading"}}};

}  // namespace

template <>
std::span<const Spelling<ModelKind>> spellings() { return kModelKinds; }
template <>
std::span<const Spelling<Backbone>> spellings() { return kBackbones; }
template <>
std::span<const Spelling<Optimizer>> spellings() { return kOptimizers; }
template <>
std::span<const Spelling<MixedPrecision>> spellings() { return kMixedPrecisions; }
template <>
std::span<const Spelling<MemoryFit>> spellings() { return kMemoryFits; }
template <>
std::span<const Spelling<DataSource>> spellings() { return kDataSources; }
template <>
std::span<const Spelling<SetKind>> spellings() { return kSetKinds; }
template <>
std::span<const Spelling<PredictorKind>> spellings() { return kPredictorKinds; }
template <>
std::span<const Spelling<PhysicsElement>> spellings() { return kPhysicsElements; }

std::optional<ModelKind> learned_kind(PredictorKind kind) {
  switch (kind) {
    case PredictorKind::kMtp: return ModelKind::kMtp;
    case PredictorKind::kMultiPath: return ModelKind::kMultiPath;
    case PredictorKind::kCoverNet: return ModelKind::kCoverNet;
    default: return std::nullopt;
  }
}

}  // namespace covernet::config
