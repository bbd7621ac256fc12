// covernet._covernet, the prediction part (covernet.physics, covernet.devkit.physics,
// covernet.devkit.metrics.OffRoadRate): the physics baselines of covernet::predict and
// the devkit's OffRoadRate of covernet::eval.
//
// - Kinematics cross as the devkit's KinematicsData tuple (x, y, vx, vy, ax, ay, speed,
//   yaw_rate, acceleration, yaw), so that the Python layer can keep the devkit's
//   `_kinematics_from_tokens` step (its unit tests patch it) and hand the tuple to the
//   library's four motion models as they are.
// - The oracle's choice among the four paths is repeated here over the library's paths:
//   predict::PhysicsOracle::predict takes an AgentSample, not kinematics and a ground
//   truth (same rule: smallest Frobenius norm, the first in the devkit's order on a tie).
// - Whole splits (`predict_physics`) go through predict::make_physics_predictor on the
//   helper's agent samples, as `covernet predict` does.
// - Drivable areas are eval::load_tiled_drivable_area (the devkit's mask, pixel for pixel,
//   without building it), as `covernet evaluate` loads them.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/agent_sample.hpp"
#include "covernet/eval/off_road.hpp"
#include "covernet/eval/tiled_drivable_area.hpp"
#include "covernet/predict/physics.hpp"

namespace covernet_python {

namespace {

using covernet::InputError;
using covernet::data::AgentSample;
using covernet::geometry::Vec2;
namespace predict = covernet::predict;
namespace eval = covernet::eval;

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Kinematics10 = std::array<double, 10>;

Kinematics10 to_tuple(const predict::Kinematics& k) {
  return {k.x_m, k.y_m, k.vx_mps, k.vy_mps, k.ax_mps2, k.ay_mps2, k.speed_mps, k.yaw_rate_radps,
          k.acceleration_mps2, k.yaw_rad};
}

predict::Kinematics from_tuple(const Kinematics10& t) {
  predict::Kinematics k;
  k.x_m = t[0];
  k.y_m = t[1];
  k.vx_mps = t[2];
  k.vy_mps = t[3];
  k.ax_mps2 = t[4];
  k.ay_mps2 = t[5];
  k.speed_mps = t[6];
  k.yaw_rate_radps = t[7];
  k.acceleration_mps2 = t[8];
  k.yaw_rad = t[9];
  return k;
}

predict::PhysicsOptions physics_options(double seconds_ahead, int frequency_hz) {
  predict::PhysicsOptions o;
  o.seconds_ahead = seconds_ahead;
  o.frequency_hz = frequency_hz;
  if (const std::string problem = o.validate(); !problem.empty()) throw InputError(problem);
  return o;
}

// The library's model `name` (the devkit's function names, without the underscore).
predict::Trajectory model_path(const std::string& name, const predict::Kinematics& k, const predict::PhysicsOptions& o) {
  if (name == "constant_velocity_heading") return predict::constant_velocity_heading(k, o);
  if (name == "constant_acceleration_and_heading") return predict::constant_acceleration_heading(k, o);
  if (name == "constant_speed_and_yaw_rate") return predict::constant_speed_yaw_rate(k, o);
  if (name == "constant_magnitude_accel_and_yaw_rate") return predict::constant_magnitude_acceleration_yaw_rate(k, o);
  throw InputError("model: '" + name +
                   "' is not one of constant_velocity_heading, constant_acceleration_and_heading, "
                   "constant_speed_and_yaw_rate, constant_magnitude_accel_and_yaw_rate");
}

py::array_t<double> path_array(const std::vector<predict::Trajectory>& paths) {
  const std::size_t t = paths.empty() ? 0 : paths.front().size();
  std::vector<double> out;
  out.reserve(paths.size() * t * 2);
  for (const auto& path : paths) {
    for (const Vec2& p : path) {
      out.push_back(p.x);
      out.push_back(p.y);
    }
  }
  return owning_array(std::move(out), {static_cast<py::ssize_t>(paths.size()), static_cast<py::ssize_t>(t), 2});
}

// modes [M, T, 2] float64 as a Prediction's modes (`name` locates errors).
predict::Prediction to_prediction(const DoubleArray& modes, const std::string& name) {
  if (modes.ndim() != 3 || modes.shape(2) != 2 || modes.shape(0) == 0 || modes.shape(1) == 0) {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < modes.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(modes.shape(d));
    throw InputError(name + " has shape " + shape + (modes.ndim() == 1 ? ",)" : ")") +
                     ", expected (modes, T, 2) with modes, T >= 1");
  }
  const auto m = static_cast<std::size_t>(modes.shape(0)), t = static_cast<std::size_t>(modes.shape(1));
  const double* v = modes.data();
  predict::Prediction p;
  p.modes.assign(m, predict::Trajectory(t));
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < t; ++j) {
      p.modes[i][j] = {v[(i * t + j) * 2], v[(i * t + j) * 2 + 1]};
    }
  }
  p.probabilities.assign(m, 1.0);
  return p;
}

eval::OffRoadOptions off_road_options(std::size_t number_of_points, double smoothing_m2) {
  eval::OffRoadOptions o;
  o.number_of_points = number_of_points;
  o.smoothing_m2 = smoothing_m2;
  if (const std::string problem = o.validate(); !problem.empty()) throw InputError(problem);
  return o;
}

}  // namespace

void bind_predict(py::module_& m) {
  m.def(
      "physics_kinematics",
      [](const AgentSample& s) { return to_tuple(predict::kinematics_from_sample(s)); }, py::arg("sample"),
      "The devkit's KinematicsData of an agent sample (predict::kinematics_from_sample): (x, y, vx, vy, ax, ay, "
      "speed, yaw_rate, acceleration, yaw), NaN as 0.");

  m.def(
      "physics_path",
      [](const std::string& name, const Kinematics10& kinematics, double seconds_ahead, int frequency_hz) {
        const predict::PhysicsOptions o = physics_options(seconds_ahead, frequency_hz);
        std::vector<predict::Trajectory> paths(1);
        {
          py::gil_scoped_release release;
          paths[0] = model_path(name, from_tuple(kinematics), o);
        }
        return path_array(paths);
      },
      py::arg("model"), py::arg("kinematics"), py::arg("seconds_ahead"), py::arg("frequency_hz"),
      "[1, T, 2] float64 global: one of the library's four motion models (predict/physics.hpp).");

  m.def(
      "physics_oracle_path",
      [](const Kinematics10& kinematics, const DoubleArray& ground_truth, double seconds_ahead, int frequency_hz) {
        const predict::PhysicsOptions o = physics_options(seconds_ahead, frequency_hz);
        const auto n = o.timesteps();
        if (ground_truth.ndim() != 2 || ground_truth.shape(1) != 2 || static_cast<std::size_t>(ground_truth.shape(0)) != n) {
          throw InputError("ground_truth: expected (" + std::to_string(n) + ", 2) points (" +
                           std::to_string(seconds_ahead) + " s at " + std::to_string(frequency_hz) + " Hz)");
        }
        const double* gt = ground_truth.data();
        std::vector<predict::Trajectory> best(1);
        std::size_t chosen = 0;
        {
          py::gil_scoped_release release;
          const predict::Kinematics k = from_tuple(kinematics);
          // predict::PhysicsOracle's order and rule (physics.cpp): smallest Frobenius norm
          // of path - ground truth, summed row-major; the first wins a tie.
          std::vector<predict::Trajectory> paths = {
              predict::constant_acceleration_heading(k, o), predict::constant_magnitude_acceleration_yaw_rate(k, o),
              predict::constant_speed_yaw_rate(k, o), predict::constant_velocity_heading(k, o)};
          double best_norm = 0.0;
          for (std::size_t p = 0; p < paths.size(); ++p) {
            double sq = 0.0;
            for (std::size_t t = 0; t < n; ++t) {
              const double dx = paths[p][t].x - gt[t * 2];
              const double dy = paths[p][t].y - gt[t * 2 + 1];
              sq += dx * dx;
              sq += dy * dy;
            }
            const double norm = std::sqrt(sq);
            if (p == 0 || norm < best_norm) {
              chosen = p;
              best_norm = norm;
            }
          }
          best[0] = std::move(paths[chosen]);
        }
        return py::make_tuple(chosen, path_array(best));
      },
      py::arg("kinematics"), py::arg("ground_truth"), py::arg("seconds_ahead"), py::arg("frequency_hz"),
      "(index of the model chosen in the devkit's order, [1, T, 2] float64 path): the physics oracle.");

  m.def(
      "predict_physics",
      [](const Dataset& d, const std::vector<std::string>& tokens, const std::string& model, double seconds_ahead) {
        const predict::PhysicsOptions o = physics_options(seconds_ahead, 2);
        std::vector<predict::Trajectory> paths;
        {
          py::gil_scoped_release release;
          const auto predictor = predict::make_physics_predictor(model, o);
          paths.reserve(tokens.size());
          for (const std::string& token : tokens) {
            predict::Prediction p = predictor->predict(d.helper.agent_sample(token));
            paths.push_back(std::move(p.modes.front()));
          }
        }
        if (paths.empty()) {
          return py::array_t<double>(std::vector<py::ssize_t>{0, static_cast<py::ssize_t>(o.timesteps()), 2});
        }
        return path_array(paths);
      },
      py::arg("dataset"), py::arg("tokens"), py::arg("model"), py::arg("seconds_ahead"),
      "[N, T, 2] float64 global: `covernet predict --model MODEL` for these tokens (one mode each).");

  m.def(
      "off_road_test_points",
      [](const DoubleArray& mode, std::size_t number_of_points, double smoothing_m2) {
        if (mode.ndim() != 2 || mode.shape(1) != 2 || mode.shape(0) == 0) {
          throw InputError("mode: expected (T, 2) points with T >= 1");
        }
        const auto t = static_cast<std::size_t>(mode.shape(0));
        predict::Prediction p;
        p.modes.assign(1, predict::Trajectory(t));
        for (std::size_t j = 0; j < t; ++j) p.modes[0][j] = {mode.data()[j * 2], mode.data()[j * 2 + 1]};
        const eval::OffRoadOptions o = off_road_options(number_of_points, smoothing_m2);
        std::vector<predict::Trajectory> points(1);
        {
          py::gil_scoped_release release;
          points[0] = eval::off_road_test_points(p.modes[0], o);
        }
        return path_array(points);
      },
      py::arg("mode"), py::arg("number_of_points"), py::arg("smoothing_m2"),
      "[1, n, 2]: the points the devkit's OffRoadRate tests for one mode [T, 2] (eval/off_road.hpp).");

  py::class_<eval::TiledDrivableArea, std::shared_ptr<eval::TiledDrivableArea>>(
      m, "DrivableArea", "A map's drivable area, the devkit's mask exactly (eval/tiled_drivable_area.hpp).")
      .def_static(
          "load",
          [](const std::string& dataroot, const std::string& map) {
            py::gil_scoped_release release;
            return std::shared_ptr<eval::TiledDrivableArea>(reading_files(
                [&] { return eval::load_tiled_drivable_area(dataroot, map, "the map expansion is needed"); }));
          },
          py::arg("dataroot"), py::arg("map"))
      .def("contains", &eval::TiledDrivableArea::contains, py::arg("x_m"), py::arg("y_m"))
      .def(
          "off_road_rate",
          [](const eval::TiledDrivableArea& self, const DoubleArray& modes, std::size_t number_of_points,
             double smoothing_m2) {
            const predict::Prediction p = to_prediction(modes, "prediction");
            const eval::OffRoadOptions o = off_road_options(number_of_points, smoothing_m2);
            py::gil_scoped_release release;
            return eval::off_road_rate(p, self, o);
          },
          py::arg("modes"), py::arg("number_of_points"), py::arg("smoothing_m2"),
          "Off-road modes / modes of [M, T, 2] global modes (eval::off_road_rate).")
      .def_property_readonly("rows", &eval::TiledDrivableArea::rows)
      .def_property_readonly("cols", &eval::TiledDrivableArea::cols);
}

}  // namespace covernet_python
