#pragma once
// Moving a fixed set's elements to the middle of what they cover (beyond the paper).
//
// A greedy cover's elements are recorded futures, each the candidate that covered the
// most; it sits wherever that future happened to be in its group, often near the group's
// edge. refine_to_means runs Lloyd iterations on the set: each candidate within epsilon
// (max point-wise L2, distance.hpp's `within`) of some element is assigned to its nearest
// element (ties to the lowest index, as nearest_elements), and each element that was
// assigned a candidate moves to their point-wise mean (summed in double); an element
// with none stays. A future the candidates never held is then more often near an element:
// measured on the built-in world's unseen city, a speed-conditioned fixed set of 827
// elements per agent covered 45.0% of the unseen futures within 1 m after 3 iterations
// against 33.2% before, and 90.1% within 2 m against 89.4% (docs/trajsets.md).
//
// The result is no longer a cover of the candidates at epsilon (a mean can leave some of
// its group beyond epsilon), and its elements are no longer recorded futures. The order
// and the number of elements are kept.

#include <cstddef>

#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

// `iterations` = 0 returns `set` unchanged. Throws InputError when the horizons differ,
// the set is empty or epsilon_m is not a finite number > 0.
TrajectorySet refine_to_means(const TrajectorySet& set, const TrajectorySet& candidates, double epsilon_m,
                              std::size_t iterations);

}  // namespace covernet::trajset
