#pragma once
// Reading and writing trajectory sets and candidate trajectories:
//   .npy  float32 or float64 [K, T, 2], C order (what numpy users have)
//   .pkl  a Python pickle of nested lists [K][T][2] of numbers, as the published
//         CoverNet sets (epsilon_{2,4,8}.pkl) — read only, by our strict reader.
// Every reader checks shape and finiteness and names the file and record at fault.

#include <filesystem>

#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

// By extension: .npy or .pkl (anything else is an InputError).
TrajectorySet read_trajectory_set(const std::filesystem::path& path);
TrajectorySet read_trajectory_set_npy(const std::filesystem::path& path);
TrajectorySet read_trajectory_set_pickle(const std::filesystem::path& path);

// Writes float32 [K, T, 2] atomically.
void write_trajectory_set_npy(const std::filesystem::path& path, const TrajectorySet& set);

}  // namespace covernet::trajset
