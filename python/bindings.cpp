// covernet._covernet: the CPython extension under the `covernet` package
// (docs/python.md). It converts numpy arrays to the library's values and back and leaves
// names, shapes and defaults to the pure-Python layer (covernet/*.py). This file holds the
// module, its error translation and the trajset and metrics parts; the nuScenes, raster,
// prediction and whole-submission evaluation parts are bindings_nuscenes.cpp,
// bindings_raster.cpp, bindings_predict.cpp and bindings_eval.cpp (bindings.hpp).
//
// Conventions:
// - Trajectory sets are float32 [K, T, 2], C order, as TrajectorySet holds them. Arrays
//   coming back own their C++ buffer (a capsule), so no copy is made on the way out; on
//   the way in a TrajectorySet owns its floats, so the candidates are copied once (numpy
//   casts other dtypes and layouts to float32 C order first).
// - Everything that computes or touches a file runs with the GIL released.
// - covernet::InputError becomes ValueError with the library's message (the one the CLI
//   prints); a path that does not exist becomes FileNotFoundError with that message (and
//   errno ENOENT).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "bindings.hpp"
#include "covernet/core/error.hpp"
#include "covernet/eval/metrics.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/distance.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/set_file.hpp"
#include "covernet/trajset/set_io.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"
#include "covernet/trajset/trajectory_set.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace {

using covernet::InputError;
using covernet::located;
using namespace covernet::trajset;
using covernet_python::MissingFile;
using covernet_python::owning_array;
using covernet_python::reading;

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string shape_text(const py::array& a) {
  std::string out = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) {
    if (d > 0) out += ", ";
    out += std::to_string(a.shape(d));
  }
  return out + (a.ndim() == 1 ? ",)" : ")");
}

// `array` as a TrajectorySet (a copy: the set owns its floats); `name` locates errors.
// Call with the GIL held.
TrajectorySet to_set(const FloatArray& array, const std::string& name) {
  if (array.ndim() != 3 || array.shape(2) != 2) {
    throw InputError(located(name, "has shape " + shape_text(array) + ", expected (K, T, 2)"));
  }
  const auto k = static_cast<std::size_t>(array.shape(0));
  const auto t = static_cast<std::size_t>(array.shape(1));
  std::vector<float> xy(array.data(), array.data() + array.size());
  TrajectorySet set(k, t, std::move(xy));
  return set;
}

// Speeds, one per trajectory: a 1-d array of speeds (m/s), or states [N, 3] (speed,
// accel, yaw rate) as `covernet trajset synth --states-out` writes them.
std::vector<float> to_speeds(const FloatArray& array, const std::string& name) {
  if (array.ndim() == 1) return {array.data(), array.data() + array.size()};
  if (array.ndim() == 2 && array.shape(1) == 3) {
    return speeds_from_states({array.data(), static_cast<std::size_t>(array.size())},
                              static_cast<std::size_t>(array.shape(0)), name);
  }
  throw InputError(located(name, "has shape " + shape_text(array) +
                                     ", expected (N,) speeds or (N, 3) states (speed, accel, yaw rate)"));
}

Metric to_metric(const std::string& name) {
  const auto metric = parse_metric(name);
  if (!metric) throw InputError("metric: '" + name + "' is not one of max, mean, rms");
  return *metric;
}

// [K, T, 2] float32 owning the set's buffer (no copy).
py::array_t<float> set_array(TrajectorySet&& set) {
  const std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(set.size()),
                                       static_cast<py::ssize_t>(set.horizon()), 2};
  if (set.empty()) return py::array_t<float>(shape);
  auto* owner = new TrajectorySet(std::move(set));
  py::capsule base(owner, [](void* p) { delete static_cast<TrajectorySet*>(p); });
  return py::array_t<float>(shape, owner->data(), base);
}

py::array_t<std::int64_t> index_array(const std::vector<std::size_t>& indices) {
  std::vector<std::int64_t> out(indices.begin(), indices.end());
  const auto n = static_cast<py::ssize_t>(out.size());
  return owning_array(std::move(out), {n});
}

py::tuple nearest_tuple(Nearest&& nearest) {
  const auto n = static_cast<py::ssize_t>(nearest.distance_m.size());
  auto elements = index_array(nearest.element);
  return py::make_tuple(owning_array(std::move(nearest.distance_m), {n}), elements);
}

// (covered, distance_m, element, mean_elements, max_elements)
py::tuple state_coverage_tuple(StateCoverage&& c) {
  const auto e = static_cast<py::ssize_t>(c.covered.size());
  py::tuple nearest = nearest_tuple(std::move(c.nearest));
  return py::make_tuple(owning_array(std::move(c.covered), {e}), nearest[0], nearest[1], c.mean_elements,
                        c.max_elements);
}

// The trajectories and speeds of a state coverage, checked as the CLI checks them.
struct StateInputs {
  TrajectorySet trajectories;
  std::vector<float> speeds;
};
StateInputs state_inputs(const FloatArray& trajectories, const FloatArray& speeds, std::size_t horizon) {
  StateInputs in{to_set(trajectories, "trajectories"), to_speeds(speeds, "speeds")};
  if (in.trajectories.horizon() != horizon && !in.trajectories.empty()) {
    throw InputError(located("trajectories", "has " + std::to_string(in.trajectories.horizon()) +
                                                 " points per trajectory, the set has " + std::to_string(horizon)));
  }
  return in;
}

// The set of a DynamicSet or SpeedConditionedSet at `speed_mps`, [K, T, 2].
template <class StateSet>
py::array_t<float> expand(const StateSet& self, double speed_mps) {
  TrajectorySet set;
  {
    py::gil_scoped_release release;
    set = self.materialise(speed_mps);
  }
  return set_array(std::move(set));
}

// Coverage of trajectories, each at its own speed: coverage_of_dynamic_set or
// coverage_of_speed_conditioned_set, as `covernet trajset coverage --states`.
template <class StateSet>
py::tuple state_coverage(const StateSet& self, const FloatArray& trajectories, const FloatArray& speeds,
                         const std::vector<double>& epsilons_m, const std::string& metric_name) {
  const Metric metric = to_metric(metric_name);
  StateInputs in = state_inputs(trajectories, speeds, self.horizon());
  StateCoverage c;
  {
    py::gil_scoped_release release;
    if constexpr (std::is_same_v<StateSet, DynamicSet>) {
      c = coverage_of_dynamic_set(self, in.trajectories, in.speeds, epsilons_m, metric, false);
    } else {
      c = coverage_of_speed_conditioned_set(self, in.trajectories, in.speeds, epsilons_m, metric, false);
    }
  }
  return state_coverage_tuple(std::move(c));
}

// A set file read with the GIL released (a missing file is FileNotFoundError), and written.
template <class StateSet>
StateSet read_state_set(const std::string& path) {
  py::gil_scoped_release release;
  return reading(path, [&] {
    if constexpr (std::is_same_v<StateSet, DynamicSet>) {
      return read_dynamic_set(path);
    } else {
      return read_speed_conditioned_set(path);
    }
  });
}
template <class StateSet>
void save_state_set(const StateSet& self, const std::string& path) {
  py::gil_scoped_release release;
  if constexpr (std::is_same_v<StateSet, DynamicSet>) {
    write_dynamic_set(path, self);
  } else {
    write_speed_conditioned_set(path, self);
  }
}

// ---- metrics: one row per (prediction, mode), through eval/metrics.hpp ------------

enum class Per { kMean, kMax, kFinal };

// trajs, ground_truth: [N, T, 2] float64 -> [N]: the distance of row n's mode to row n's
// ground truth, as eval::mean_distances / max_distances / final_distances compute it.
py::array_t<double> row_distances(const DoubleArray& trajs, const DoubleArray& ground_truth, Per per) {
  if (trajs.ndim() != 3 || trajs.shape(2) != 2 || ground_truth.ndim() != 3 ||
      trajs.shape(0) != ground_truth.shape(0) || trajs.shape(1) != ground_truth.shape(1) ||
      ground_truth.shape(2) != 2 || trajs.shape(1) == 0) {
    throw InputError("stacked_trajs has shape " + shape_text(trajs) + ", stacked_ground_truth " +
                     shape_text(ground_truth) + ": expected the same (..., T, 2) with T >= 1");
  }
  const auto n = static_cast<std::size_t>(trajs.shape(0));
  const auto t = static_cast<std::size_t>(trajs.shape(1));
  const double* a = trajs.data();
  const double* b = ground_truth.data();
  std::vector<double> out(n);
  {
    py::gil_scoped_release release;
    covernet::eval::Prediction p;
    p.probabilities = {1.0};
    p.modes.resize(1);
    p.modes[0].resize(t);
    covernet::eval::Trajectory gt(t);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < t; ++j) {
        p.modes[0][j] = {a[(i * t + j) * 2], a[(i * t + j) * 2 + 1]};
        gt[j] = {b[(i * t + j) * 2], b[(i * t + j) * 2 + 1]};
      }
      switch (per) {
        case Per::kMean: out[i] = covernet::eval::mean_distances(p, gt).front(); break;
        case Per::kMax: out[i] = covernet::eval::max_distances(p, gt).front(); break;
        case Per::kFinal: out[i] = covernet::eval::final_distances(p, gt).front(); break;
      }
    }
  }
  return owning_array(std::move(out), {static_cast<py::ssize_t>(n)});
}

// metric, probabilities: [B, M] float64 -> [B, M]: per row, eval::min_over_top_modes
// (element j is the minimum over the j + 1 most probable modes, the devkit's ranking).
py::array_t<double> min_over_top_modes(const DoubleArray& metric, const DoubleArray& probabilities) {
  if (metric.ndim() != 2 || probabilities.ndim() != 2 || metric.shape(0) != probabilities.shape(0) ||
      metric.shape(1) != probabilities.shape(1)) {
    throw InputError("metric_results has shape " + shape_text(metric) + ", mode_probabilities " +
                     shape_text(probabilities) + ": expected the same (B, M)");
  }
  const auto rows = static_cast<std::size_t>(metric.shape(0));
  const auto m = static_cast<std::size_t>(metric.shape(1));
  const double* v = metric.data();
  const double* p = probabilities.data();
  std::vector<double> out(rows * m);
  {
    py::gil_scoped_release release;
    for (std::size_t r = 0; r < rows; ++r) {
      const std::vector<double> row = covernet::eval::min_over_top_modes(
          std::vector<double>(v + r * m, v + (r + 1) * m), std::vector<double>(p + r * m, p + (r + 1) * m));
      std::copy(row.begin(), row.end(), out.begin() + static_cast<std::ptrdiff_t>(r * m));
    }
  }
  return owning_array(std::move(out), {static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(m)});
}

}  // namespace

PYBIND11_MODULE(_covernet, m) {
  m.doc() = "covernet's C++ core (trajset, eval, data, raster); use the covernet package.";

  py::register_exception_translator([](std::exception_ptr error) {
    try {
      if (error) std::rethrow_exception(error);
    } catch (const MissingFile& e) {
      // errno is set, filename is not: OSError's str() would then no longer be the message.
      py::object exc = py::module_::import("builtins").attr("FileNotFoundError")(e.what());
      exc.attr("errno") = ENOENT;
      PyErr_SetObject(PyExc_FileNotFoundError, exc.ptr());
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  // ---- fixed sets ----------------------------------------------------------------
  m.def(
      "read_trajectory_set",
      [](const std::string& path) {
        TrajectorySet set;
        {
          py::gil_scoped_release release;
          set = reading(path, [&] { return read_trajectory_set(path); });
        }
        return set_array(std::move(set));
      },
      py::arg("path"), "A .npy or .pkl trajectory set as float32 [K, T, 2] (trajset/set_io.hpp).");

  m.def(
      "write_trajectory_set",
      [](const std::string& path, const FloatArray& set) {
        TrajectorySet s = to_set(set, "set");
        py::gil_scoped_release release;
        write_trajectory_set_npy(path, s);
      },
      py::arg("path"), py::arg("set"), "Writes float32 [K, T, 2] .npy atomically, as the CLI writes sets.");

  m.def(
      "fixed_cover",
      [](const FloatArray& candidates, double epsilon_m, bool randomized, std::uint64_t seed, int repeats,
         bool uncovered_only, std::size_t min_gain) {
        const TrajectorySet set = to_set(candidates, "candidates");
        if (set.empty()) throw InputError(located("candidates", "holds no trajectories"));
        set.check_finite("candidates");
        FixedCoverOptions options;
        options.epsilon_m = epsilon_m;
        options.randomized = randomized;
        options.seed = seed;
        options.repeats = repeats;
        options.uncovered_only = uncovered_only;
        options.min_gain = min_gain;
        options.show_progress = false;
        FixedCoverResult result;
        {
          py::gil_scoped_release release;
          result = greedy_cover(set, options);
        }
        return index_array(result.chosen);
      },
      py::arg("candidates"), py::arg("epsilon_m"), py::arg("randomized"), py::arg("seed"), py::arg("repeats"),
      py::arg("uncovered_only"), py::arg("min_gain"),
      "Greedy cover (trajset/fixed_cover.hpp): candidate indices in pick order, int64.");

  m.def(
      "coverage",
      [](const FloatArray& set_array_in, const FloatArray& trajectories_in, const std::vector<double>& epsilons_m,
         const std::string& metric_name) {
        const Metric metric = to_metric(metric_name);
        const TrajectorySet set = to_set(set_array_in, "set");
        const TrajectorySet trajectories = to_set(trajectories_in, "trajectories");
        if (set.empty()) throw InputError(located("set", "holds no trajectories"));
        if (trajectories.horizon() != set.horizon() && !trajectories.empty()) {
          throw InputError(located("trajectories", "has " + std::to_string(trajectories.horizon()) +
                                                       " points per trajectory, the set has " +
                                                       std::to_string(set.horizon())));
        }
        set.check_finite("set");
        trajectories.check_finite("trajectories");
        Nearest nearest;
        std::vector<double> covered;
        {
          py::gil_scoped_release release;
          nearest = nearest_elements(set, trajectories, metric, false);
          covered = coverage_at(nearest, epsilons_m);
        }
        const auto e = static_cast<py::ssize_t>(covered.size());
        py::tuple n = nearest_tuple(std::move(nearest));
        return py::make_tuple(owning_array(std::move(covered), {e}), n[0], n[1]);
      },
      py::arg("set"), py::arg("trajectories"), py::arg("epsilons_m"), py::arg("metric"),
      "(covered per epsilon, nearest distance per trajectory, nearest element per trajectory).");

  // ---- state-dependent sets --------------------------------------------------------
  py::class_<DynamicSet>(m, "DynamicSet", "A dynamic or hybrid set (trajset/dynamic_set.hpp).")
      .def_static("read", &read_state_set<DynamicSet>, py::arg("path"))
      .def("save", &save_state_set<DynamicSet>, py::arg("path"))
      .def("expand", &expand<DynamicSet>, py::arg("speed_mps"))
      .def(
          "expand_many",
          [](const DynamicSet& self, const FloatArray& speeds_in) {
            if (speeds_in.ndim() != 1) {
              throw InputError(located("speeds", "has shape " + shape_text(speeds_in) + ", expected (B,)"));
            }
            std::vector<float> speeds(speeds_in.data(), speeds_in.data() + speeds_in.size());
            std::vector<float> out;
            {
              py::gil_scoped_release release;
              out = self.materialise_many(speeds);
            }
            return owning_array(std::move(out), {static_cast<py::ssize_t>(speeds.size()),
                                                 static_cast<py::ssize_t>(self.size()),
                                                 static_cast<py::ssize_t>(self.horizon()), 2});
          },
          py::arg("speeds_mps"))
      .def(
          "size_at",
          [](const DynamicSet& self, double speed_mps) {
            if (!std::isfinite(speed_mps) || speed_mps < 0.0) {
              throw InputError("speed_mps = " + std::to_string(speed_mps) + ": must be a finite speed >= 0 m/s");
            }
            return self.size();  // the same at every speed
          },
          py::arg("speed_mps"))
      .def("coverage", &state_coverage<DynamicSet>, py::arg("trajectories"), py::arg("speeds"), py::arg("epsilons_m"),
           py::arg("metric"))
      .def_property_readonly("size", &DynamicSet::size)
      .def_property_readonly("horizon", &DynamicSet::horizon)
      .def_property_readonly("hybrid", [](const DynamicSet& self) { return self.hybrid; })
      .def_property_readonly("epsilon_m", [](const DynamicSet& self) { return self.epsilon_m; })
      .def_property_readonly("num_profiles", [](const DynamicSet& self) { return self.profiles.size(); })
      .def_property_readonly("fixed", [](const DynamicSet& self) { return set_array(TrajectorySet(self.fixed)); });

  py::class_<SpeedConditionedSet>(m, "SpeedConditionedSet",
                                  "A speed-conditioned set (trajset/speed_conditioned_set.hpp).")
      .def_static("read", &read_state_set<SpeedConditionedSet>, py::arg("path"))
      .def_static("from_dynamic_set", [](const DynamicSet& set) { return SpeedConditionedSet::from_dynamic_set(set); },
                  py::arg("set"))
      .def("save", &save_state_set<SpeedConditionedSet>, py::arg("path"))
      .def("expand", &expand<SpeedConditionedSet>, py::arg("speed_mps"))
      .def("size_at", &SpeedConditionedSet::size_at, py::arg("speed_mps"))
      .def("bin_index", &SpeedConditionedSet::bin_index, py::arg("speed_mps"))
      .def("coverage", &state_coverage<SpeedConditionedSet>, py::arg("trajectories"), py::arg("speeds"),
           py::arg("epsilons_m"), py::arg("metric"))
      .def_property_readonly("max_size", &SpeedConditionedSet::max_size)
      .def_property_readonly("horizon", &SpeedConditionedSet::horizon)
      .def_property_readonly("edges_mps", [](const SpeedConditionedSet& self) { return self.edges_mps; })
      .def_property_readonly("bins", [](const SpeedConditionedSet& self) { return self.bins; })
      .def_property_readonly("family",
                             [](const SpeedConditionedSet& self) { return std::string(bin_family_name(self.family)); })
      .def_property_readonly("epsilon_m", [](const SpeedConditionedSet& self) { return self.epsilon_m; })
      .def_property_readonly("overlap_mps", [](const SpeedConditionedSet& self) { return self.overlap_mps; });

  // ---- metrics ------------------------------------------------------------------
  m.def(
      "mean_distances", [](const DoubleArray& a, const DoubleArray& b) { return row_distances(a, b, Per::kMean); },
      py::arg("trajs"), py::arg("ground_truth"), "[N, T, 2] x [N, T, 2] -> [N]: eval::mean_distances per row.");
  m.def(
      "max_distances", [](const DoubleArray& a, const DoubleArray& b) { return row_distances(a, b, Per::kMax); },
      py::arg("trajs"), py::arg("ground_truth"), "[N, T, 2] x [N, T, 2] -> [N]: eval::max_distances per row.");
  m.def(
      "final_distances", [](const DoubleArray& a, const DoubleArray& b) { return row_distances(a, b, Per::kFinal); },
      py::arg("trajs"), py::arg("ground_truth"), "[N, T, 2] x [N, T, 2] -> [N]: eval::final_distances per row.");
  m.def("min_over_top_modes", &min_over_top_modes, py::arg("metric_results"), py::arg("mode_probabilities"),
        "[B, M] x [B, M] -> [B, M]: eval::min_over_top_modes per row.");

  covernet_python::bind_nuscenes(m);
  covernet_python::bind_raster(m);
  covernet_python::bind_predict(m);
  covernet_python::bind_eval(m);
}
