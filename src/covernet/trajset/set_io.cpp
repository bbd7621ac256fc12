#include "covernet/trajset/set_io.hpp"

#include <cmath>
#include <limits>

#include "covernet/core/error.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/io/pickle.hpp"

namespace covernet::trajset {

namespace {
constexpr std::size_t kMaxPicklePoints = std::size_t{1} << 25;  // 256 MiB of float32 (x, y)
}  // namespace

TrajectorySet read_trajectory_set(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".npy") return read_trajectory_set_npy(path);
  if (ext == ".pkl" || ext == ".pickle") return read_trajectory_set_pickle(path);
  throw InputError(located(path.string(), "unknown trajectory file type '" + ext +
                                              "' (expected .npy or .pkl)"));
}

TrajectorySet read_trajectory_set_npy(const std::filesystem::path& path) {
  io::NpyArray<float> array = io::read_npy_f32(path);
  const auto& shape = array.shape;
  if (shape.size() != 3 || shape[2] != 2 || shape[1] == 0) {
    throw InputError(located(path.string(), "shape " + io::shape_string(shape) +
                                                " is not [K, T, 2] trajectories with T >= 1"));
  }
  TrajectorySet set(shape[0], shape[1], std::move(array.values));
  set.check_finite(path.string());
  return set;
}

TrajectorySet read_trajectory_set_pickle(const std::filesystem::path& path) {
  const std::string file = path.string();
  const auto root = io::read_pickle(path);
  auto list_at = [&](const io::PickleValue& v, const std::string& record) -> const io::PickleList& {
    if (!v.is_list()) throw InputError(located(file, record + " is a number, expected a list"));
    return v.list();
  };
  const io::PickleList& rows = list_at(*root, "the top level");
  std::size_t horizon = 0;
  std::vector<float> xy;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string rec = "trajectory " + std::to_string(i);
    const io::PickleList& points = list_at(*rows[i], rec);
    if (i == 0) {
      horizon = points.size();
      // The pickle memo lets every row be one shared list, so K * T is not bounded by
      // the file's size: cap it (the published sets hold 26 472 points).
      if (static_cast<double>(rows.size()) * static_cast<double>(horizon) > kMaxPicklePoints) {
        throw InputError(located(file, std::to_string(rows.size()) + " trajectories of " + std::to_string(horizon) +
                                           " points: more than " + std::to_string(kMaxPicklePoints) +
                                           " points in all"));
      }
    }
    if (points.size() != horizon || horizon == 0) {
      throw InputError(located(file, rec + " has " + std::to_string(points.size()) +
                                         " points, trajectory 0 has " + std::to_string(horizon)));
    }
    for (std::size_t t = 0; t < points.size(); ++t) {
      const std::string prec = rec + ", point " + std::to_string(t);
      const io::PickleList& coords = list_at(*points[t], prec);
      if (coords.size() != 2) {
        throw InputError(located(file, prec + " has " + std::to_string(coords.size()) +
                                           " coordinates, expected 2 (x, y)"));
      }
      for (const auto& c : coords) {
        if (!c->is_number()) throw InputError(located(file, prec + " holds a list, expected numbers"));
        const double v = c->number();
        if (!std::isfinite(v) || std::abs(v) > std::numeric_limits<float>::max()) {
          throw InputError(located(file, prec + " holds " + std::to_string(v) +
                                             ", not a finite float32"));
        }
        xy.push_back(static_cast<float>(v));
      }
    }
  }
  return TrajectorySet(rows.size(), horizon, std::move(xy));
}

void write_trajectory_set_npy(const std::filesystem::path& path, const TrajectorySet& set) {
  io::write_npy(path, {set.size(), set.horizon(), 2}, set.values());
}

}  // namespace covernet::trajset
