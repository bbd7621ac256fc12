#pragma once
// A prediction conditioned on staying on the road: of its modes, those that leave the
// drivable area (mode_off_road, the devkit's own OffRoadRate test) lose their
// probability, and the rest rank first. Beyond the paper, whose CoverNet ranks its set by
// the network alone: the HD map the raster is drawn from also says where a vehicle does
// not drive, and a set-based model has many elements over kerbs and buildings that the
// network, trained on a few hundred agents, cannot rule out. P'(mode) is P(mode) times
// 1[mode on the road], renormalised: a hard map prior. A recorded future that does leave
// the mask (a parking lot, a driveway) is then predicted worse; the study measures both.
//
// Cost: the test fits a spline and checks 200 points a mode, so the modes are tested from
// the most probable down only until `keep` on-road modes are found.

#include <cstddef>
#include <memory>

#include "covernet/eval/evaluate.hpp"
#include "covernet/eval/off_road.hpp"
#include "covernet/predict/prediction.hpp"
#include "covernet/predict/predictor.hpp"

namespace covernet::eval {

struct OnRoadFirstOptions {
  // Modes out: the `keep` most probable on-road modes; when fewer exist, the off-road modes
  // tested on the way fill up to `keep`. 0: test every mode and keep them all.
  std::size_t keep = predict::kMaxSubmissionModes;
  OffRoadOptions off_road;

  std::string validate() const;  // empty when usable
};

struct OnRoadFirstResult {
  predict::Prediction prediction;
  std::size_t tested = 0;    // modes tested
  std::size_t off_road = 0;  // of them, off the road
};

// The prediction re-ranked:
// - walking its modes in the devkit's ranking order (predict::modes_by_probability), each
//   is tested until `keep` on-road modes are found (or none is left);
// - out come those on-road modes in that order with their probabilities renormalised to
//   sum to 1, then, to fill up to `keep`, the off-road modes tested on the way, each with
//   probability 0, listed least probable first: among equal probabilities the devkit
//   ranks the later mode first, so that they rank in their original order after every
//   on-road mode;
// - a prediction with no on-road mode among those tested comes back unchanged (there is
//   nothing to prefer), as does one whose modes are all tested on the road when keep is 0.
// Throws InputError for a prediction that does not validate (probabilities, modes).
OnRoadFirstResult on_road_first(const predict::Prediction& prediction, const DrivableArea& area,
                                const OnRoadFirstOptions& options = {});

// `inner` with each prediction passed through on_road_first on the drivable area of the
// sample's map (`areas(sample.map_name)`; a map it has no area for is passed through
// unchanged). Calls into `areas` come from the thread that calls predict.
std::unique_ptr<predict::Predictor> make_on_road_first_predictor(std::unique_ptr<predict::Predictor> inner,
                                                                 DrivableAreaLookup areas,
                                                                 OnRoadFirstOptions options = {});

// The one wiring of on-road ranking, for `covernet predict --on-road-first` and the
// experiment's evaluation.on_road_first: a learned model is asked for
// modes_before_on_road_ranking(on_road_first, top) modes (all of them when the ranking
// follows, so that the drivable area chooses among the whole set, else `top`), and
// with_on_road_ranking then keeps the `top` most probable on-road ones (`inner` itself
// when !on_road_first). `top` >= 1.
int modes_before_on_road_ranking(bool on_road_first, int top);
std::unique_ptr<predict::Predictor> with_on_road_ranking(std::unique_ptr<predict::Predictor> inner,
                                                         bool on_road_first, int top, DrivableAreaLookup areas);

}  // namespace covernet::eval
