#include "covernet/config/kinds.hpp"

#include <gtest/gtest.h>

namespace covernet::config {
namespace {

// Every spelling reads back as its value and every value writes its spelling: the
// config files, CLI flags and JSON outputs (docs/training.md, docs/experiment.md).
template <typename E>
void expect_round_trip(std::initializer_list<std::pair<E, const char*>> expected) {
  ASSERT_EQ(spellings<E>().size(), expected.size());
  for (const auto& [value, text] : expected) {
    EXPECT_EQ(name(value), text);
    ASSERT_TRUE(parse<E>(text).has_value()) << text;
    EXPECT_EQ(*parse<E>(text), value) << text;
  }
}

TEST(Kinds, EachHasOneSpelling) {
  expect_round_trip<ModelKind>({{ModelKind::kCoverNet, "covernet"}, {ModelKind::kMtp, "mtp"},
                                {ModelKind::kMultiPath, "multipath"}});
  expect_round_trip<Backbone>({{Backbone::kResNet18, "resnet18"}, {Backbone::kResNet34, "resnet34"},
                               {Backbone::kResNet50, "resnet50"}, {Backbone::kTiny, "tiny"}});
  expect_round_trip<Optimizer>({{Optimizer::kSgd, "sgd"}, {Optimizer::kAdam, "adam"}});
  expect_round_trip<DataSource>({{DataSource::kSynth, "synth"}, {DataSource::kNuScenes, "nuscenes"}});
  expect_round_trip<SetKind>({{SetKind::kFixed, "fixed"}, {SetKind::kDynamic, "dynamic"}, {SetKind::kHybrid, "hybrid"}});
  expect_round_trip<PredictorKind>({{PredictorKind::kConstantVelocityHeading, "constant_velocity_heading"},
                                    {PredictorKind::kPhysicsOracle, "physics_oracle"},
                                    {PredictorKind::kMtp, "mtp"},
                                    {PredictorKind::kMultiPath, "multipath"},
                                    {PredictorKind::kCoverNet, "covernet"}});
  expect_round_trip<PhysicsElement>({{PhysicsElement::kNone, "none"},
                                     {PhysicsElement::kConstantVelocityHeading, "constant_velocity_heading"}});
}

TEST(Kinds, UnknownSpellingsAreRefusedAndListed) {
  EXPECT_FALSE(parse<ModelKind>("CoverNet").has_value());  // case matters, as in the devkit's names
  EXPECT_FALSE(parse<Optimizer>("").has_value());
  EXPECT_EQ(choices<Optimizer>(), "sgd, adam");
  EXPECT_EQ(choices<DataSource>(), "synth, nuscenes");
}

TEST(Kinds, LearnedKindOfAPredictor) {
  EXPECT_EQ(learned_kind(PredictorKind::kCoverNet), ModelKind::kCoverNet);
  EXPECT_EQ(learned_kind(PredictorKind::kMtp), ModelKind::kMtp);
  EXPECT_EQ(learned_kind(PredictorKind::kMultiPath), ModelKind::kMultiPath);
  EXPECT_FALSE(learned_kind(PredictorKind::kPhysicsOracle).has_value());
  EXPECT_FALSE(learned_kind(PredictorKind::kConstantVelocityHeading).has_value());
}

}  // namespace
}  // namespace covernet::config
