// covernet._covernet, the evaluation part (covernet.metrics.evaluate): a whole submission
// scored as `covernet evaluate` scores it (cli/predict_commands.cpp run_evaluate): the
// submission parsed by predict::read_submission / parse_submission, the ground truth of
// every predicted token from the dataroot's PredictHelper (eval::ground_truth_of), the
// drivable areas from eval::DrivableAreaCache, the metrics by eval::evaluate, and the
// METRICS.json object (MetricsReport::to_json) handed back as its JSON text.
//
// OffRoadRate (spline fits and mask look-ups: nearly all the time of an evaluation) runs
// on `threads` C++ threads, the rest as the CLI runs it:
// 1. the maps of the predicted tokens are loaded in record order, noting the first record
//    whose map fails to load;
// 2. eval::evaluate without drivable areas checks every record up to that one (all of
//    them when every map loaded) in the CLI's order, so the first error raised is the
//    CLI's: a record's own faults before its map's, an earlier record's before a later's;
//    otherwise the failed map's error is raised. Its report has every number but
//    OffRoadRate;
// 3. eval::off_road_rate of each prediction, on threads, then their mean summed in
//    record order as eval::evaluate's RowMean sums it: the same bits as the CLI.
// All of it runs with the GIL released.

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bindings.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/agent_sample.hpp"
#include "covernet/eval/evaluate.hpp"
#include "covernet/eval/run_predictor.hpp"
#include "covernet/predict/submission.hpp"

namespace covernet_python {

namespace {

using covernet::InputError;
using covernet::located;
namespace eval = covernet::eval;
namespace predict = covernet::predict;
namespace ns = covernet::data::nuscenes;

struct EvaluateRequest {
  std::optional<std::string> path;  // the submission file, or
  std::optional<std::string> text;  // its JSON text (a list of records from Python)
  std::string where;                // names the submission in messages
  bool off_road = true;
  eval::EvaluationOptions options;
  int threads = 0;  // 0: every core
};

// The off-road rate of each prediction on up to `threads` threads; the first exception
// (by record) is rethrown.
std::vector<double> off_road_rates(const std::vector<predict::Prediction>& predictions,
                                   const std::vector<const eval::DrivableArea*>& areas,
                                   const eval::OffRoadOptions& options, int threads) {
  const std::size_t n = predictions.size();
  std::vector<double> rates(n, 0.0);
  std::vector<std::exception_ptr> errors(n);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t workers = std::min<std::size_t>(n, threads > 0 ? static_cast<std::size_t>(threads) : cores);
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      try {
        rates[i] = eval::off_road_rate(predictions[i], *areas[i], options);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  if (workers <= 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(workers - 1);
    for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
  }
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return rates;
}

// The METRICS.json text `covernet evaluate` writes for this request. Call without the GIL.
std::string evaluate_submission(const Dataset& dataset, const EvaluateRequest& r) {
  if (const std::string problem = r.options.validate(); !problem.empty()) {
    throw InputError("EvaluationOptions." + problem);
  }
  const predict::PredictionChecks checks{r.options.max_modes, r.options.timesteps};
  const std::vector<predict::Prediction> predictions =
      r.path ? reading(*r.path, [&] { return predict::read_submission(*r.path, checks); })
             : predict::parse_submission(*r.text, r.where, checks);

  // The agent of every predicted token, as the CLI asks the helper for it.
  ns::AgentSampleOptions sample_options;
  sample_options.future_s = static_cast<double>(r.options.timesteps) / 2.0;  // 2 Hz
  std::vector<covernet::data::AgentSample> samples;
  samples.reserve(predictions.size());
  for (std::size_t i = 0; i < predictions.size(); ++i) {
    try {
      samples.push_back(dataset.helper.agent_sample(predictions[i].token(), sample_options));
    } catch (const InputError& e) {
      throw InputError(located(r.where, "record " + std::to_string(i) + ": unknown token: " + e.what()));
    }
  }
  const eval::GroundTruthByToken truth = eval::ground_truth_of(samples, 0);

  // 1. The maps, in record order; the first record whose map does not load.
  eval::DrivableAreaCache cache(dataset.tables->dataroot(), "use off_road=False");
  std::vector<const eval::DrivableArea*> areas;
  std::size_t checked = predictions.size();
  std::exception_ptr map_error;
  if (r.off_road) {
    areas.reserve(predictions.size());
    for (std::size_t i = 0; i < predictions.size(); ++i) {
      const auto it = truth.find(predictions[i].token());
      if (it == truth.end()) break;  // cannot happen: every token has a sample
      try {
        areas.push_back(reading_files([&] { return cache.get(it->second.map_name); }));
      } catch (...) {
        map_error = std::current_exception();
        checked = i + 1;
        break;
      }
    }
  }

  // 2. Every other number and every check, in the CLI's order.
  eval::MetricsReport report;
  if (checked == predictions.size()) {
    report = eval::evaluate(predictions, truth, r.options, nullptr, r.where);
  } else {
    const std::vector<predict::Prediction> prefix(predictions.begin(),
                                                  predictions.begin() + static_cast<std::ptrdiff_t>(checked));
    eval::evaluate(prefix, truth, r.options, nullptr, r.where);
    std::rethrow_exception(map_error);
  }

  // 3. OffRoadRate: eval::evaluate's RowMean of the per-prediction rates.
  if (r.off_road) {
    const std::vector<double> rates = off_road_rates(predictions, areas, r.options.off_road, r.threads);
    double sum = 0.0;
    for (double rate : rates) sum += rate;
    report.off_road_rate = sum / static_cast<double>(rates.size());
  }
  return report.to_json().dump();
}

}  // namespace

void bind_eval(py::module_& m) {
  m.def(
      "evaluate_submission",
      [](const Dataset& dataset, std::optional<std::string> path, std::optional<std::string> text,
         const std::string& where, bool off_road, const std::vector<std::size_t>& k_to_report,
         double miss_tolerance_m, std::size_t timesteps, int threads) {
        if ((path.has_value()) == (text.has_value())) throw InputError("submission: give a path or the records");
        if (threads < 0) throw InputError("threads = " + std::to_string(threads) + ": must be >= 0 (0: every core)");
        EvaluateRequest r;
        r.path = std::move(path);
        r.text = std::move(text);
        r.where = r.path ? *r.path : where;
        r.off_road = off_road;
        r.options.k_to_report = k_to_report;
        r.options.miss_tolerance_m = miss_tolerance_m;
        r.options.timesteps = timesteps;
        r.threads = threads;
        py::gil_scoped_release release;
        return evaluate_submission(dataset, r);
      },
      py::arg("dataset"), py::arg("path"), py::arg("text"), py::arg("where"), py::arg("off_road"),
      py::arg("k_to_report"), py::arg("miss_tolerance_m"), py::arg("timesteps"), py::arg("threads"),
      "METRICS.json text of a submission (a file, or JSON text named `where`): `covernet evaluate`.");
}

}  // namespace covernet_python
