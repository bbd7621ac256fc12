#include "covernet/eval/evaluate.hpp"

#include <cmath>
#include <set>

#include "covernet/core/error.hpp"
#include "covernet/eval/metrics.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::eval {

namespace {

std::string check_ks(const std::vector<std::size_t>& ks, const char* field) {
  if (ks.empty()) return std::string(field) + " = []: must hold at least one k";
  for (std::size_t k : ks) {
    if (k == 0) return std::string(field) + " holds 0: every k must be >= 1";
  }
  return "";
}

// Mean over rows, summed in row order like numpy's mean(axis=0) of a C-ordered array.
std::vector<double> row_mean(const std::vector<std::vector<double>>& rows) {
  std::vector<double> out(rows.front().size(), 0.0);
  for (const auto& r : rows)
    for (std::size_t j = 0; j < r.size(); ++j) out[j] += r[j];
  for (double& v : out) v /= static_cast<double>(rows.size());
  return out;
}

// Shortest text that reads back as the same double, Python repr style for integers.
std::string python_number(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  return nlohmann::json(v).dump();
}

}  // namespace

std::string EvaluationOptions::validate() const {
  if (std::string problem = check_ks(k_to_report, "k_to_report"); !problem.empty()) return problem;
  if (std::string problem = check_ks(paper_ade_k, "paper_ade_k"); !problem.empty()) return problem;
  if (paper_hit_k == 0) return "paper_hit_k = 0: must be >= 1";
  if (!(miss_tolerance_m > 0.0) || !std::isfinite(miss_tolerance_m)) {
    return "miss_tolerance_m = " + std::to_string(miss_tolerance_m) + ": must be positive and finite";
  }
  if (!(paper_hit_distance_m > 0.0) || !std::isfinite(paper_hit_distance_m)) {
    return "paper_hit_distance_m = " + std::to_string(paper_hit_distance_m) + ": must be positive and finite";
  }
  if (timesteps == 0) return "timesteps = 0: must be >= 1";
  if (std::string problem = off_road.validate(); !problem.empty()) return "off_road." + problem;
  return "";
}

std::string miss_rate_name(double tolerance_m) { return "MissRateTopK_" + python_number(tolerance_m); }

PredictionMetrics evaluate_prediction(const predict::Prediction& p, const GroundTruth& truth,
                                      const EvaluationOptions& o, const DrivableArea* area) {
  const Trajectory& gt = truth.future_global;
  const auto ade = min_over_top_modes(mean_distances(p, gt), p.probabilities);
  const auto fde = min_over_top_modes(final_distances(p, gt), p.probabilities);
  const auto maxd = max_distances(p, gt);
  std::vector<double> miss;
  for (double d : maxd) miss.push_back(d >= o.miss_tolerance_m ? 1.0 : 0.0);
  const auto miss_top = min_over_top_modes(miss, p.probabilities);
  const auto best_max = min_over_top_modes(maxd, p.probabilities);

  PredictionMetrics r;
  for (std::size_t k : o.k_to_report) {
    r.min_ade_k.push_back(value_at_k(ade, k));
    r.min_fde_k.push_back(value_at_k(fde, k));
    r.miss_rate_k.push_back(value_at_k(miss_top, k));
  }
  for (std::size_t k : o.paper_ade_k) r.paper_min_ade_k.push_back(value_at_k(ade, k));
  r.paper_fde_1 = value_at_k(fde, 1);
  r.paper_hit = value_at_k(best_max, o.paper_hit_k) <= o.paper_hit_distance_m ? 1.0 : 0.0;
  if (area != nullptr) r.off_road_rate = off_road_rate(p, *area, o.off_road);
  return r;
}

MetricsReport evaluate(const std::vector<predict::Prediction>& predictions, const GroundTruthByToken& truth,
                       const EvaluationOptions& o, const DrivableAreaLookup& drivable_areas,
                       const std::string& where) {
  if (const std::string problem = o.validate(); !problem.empty()) throw InputError("EvaluationOptions." + problem);
  if (predictions.empty()) throw InputError(located(where, "no predictions to evaluate"));
  const predict::PredictionChecks checks{o.max_modes, o.timesteps};
  std::vector<std::vector<double>> ade, fde, miss, off, paper_ade;
  std::vector<std::vector<double>> paper_fde, paper_hit;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < predictions.size(); ++i) {
    const predict::Prediction& p = predictions[i];
    const std::string rec = located(where, "record " + std::to_string(i));
    validate(p, checks, rec);
    if (!seen.insert(p.token()).second) {
      throw InputError(located(rec, "token " + p.token() + " appears more than once"));
    }
    const auto it = truth.find(p.token());
    if (it == truth.end()) {
      throw InputError(located(rec, "token " + p.token() +
                                        " is not in the evaluation split (unknown instance_sample pair)"));
    }
    const GroundTruth& gt = it->second;
    if (gt.future_global.size() != o.timesteps) {
      throw InputError(located(rec, "token " + p.token() + ": the ground truth has " +
                                        std::to_string(gt.future_global.size()) + " future points, expected " +
                                        std::to_string(o.timesteps)));
    }
    const DrivableArea* area = nullptr;
    if (drivable_areas) {
      area = drivable_areas(gt.map_name);
      if (area == nullptr) {
        throw InputError(located(rec, "token " + p.token() + ": no drivable area for map '" + gt.map_name + "'"));
      }
    }
    const PredictionMetrics r = evaluate_prediction(p, gt, o, area);
    ade.push_back(r.min_ade_k);
    fde.push_back(r.min_fde_k);
    miss.push_back(r.miss_rate_k);
    if (r.off_road_rate) off.push_back({*r.off_road_rate});
    paper_ade.push_back(r.paper_min_ade_k);
    paper_fde.push_back({r.paper_fde_1});
    paper_hit.push_back({r.paper_hit});
  }
  MetricsReport rep;
  rep.n = predictions.size();
  rep.options = o;
  rep.min_ade_k = row_mean(ade);
  rep.min_fde_k = row_mean(fde);
  rep.miss_rate_k = row_mean(miss);
  if (!off.empty()) rep.off_road_rate = row_mean(off).front();
  rep.paper_min_ade_k = row_mean(paper_ade);
  rep.paper_fde_1 = row_mean(paper_fde).front();
  rep.paper_hit_rate = row_mean(paper_hit).front();
  return rep;
}

nlohmann::ordered_json MetricsReport::to_json() const {
  using nlohmann::ordered_json;
  auto row = [](const std::vector<double>& v) { return ordered_json{{"RowMean", v}}; };
  ordered_json devkit;
  // The order of predict_2020_icra.json's metric list.
  devkit["MinFDEK"] = row(min_fde_k);
  devkit["MinADEK"] = row(min_ade_k);
  devkit[miss_rate_name(options.miss_tolerance_m)] = row(miss_rate_k);
  if (off_road_rate) devkit["OffRoadRate"] = row({*off_road_rate});
  ordered_json paper;
  for (std::size_t i = 0; i < options.paper_ade_k.size(); ++i) {
    paper["minADE_" + std::to_string(options.paper_ade_k[i])] = paper_min_ade_k[i];
  }
  paper["FDE_1"] = paper_fde_1;
  paper["HitRate_" + std::to_string(options.paper_hit_k) + "_" + python_number(options.paper_hit_distance_m) + "m"] =
      paper_hit_rate;
  ordered_json out;
  out["n"] = n;
  out["devkit"] = std::move(devkit);
  out["paper"] = std::move(paper);
  return out;
}

void write_metrics(const std::filesystem::path& path, const MetricsReport& report) {
  io::write_text_atomic(path, report.to_json().dump(2) + "\n");
}

std::vector<double> hit_rate_by_k(const std::vector<predict::Prediction>& predictions, const GroundTruthByToken& truth,
                                  std::size_t k_max, double distance_m) {
  std::vector<double> hits(k_max, 0.0);
  if (predictions.empty()) return hits;
  for (const auto& p : predictions) {
    const auto it = truth.find(p.token());
    if (it == truth.end()) throw InputError("hit_rate_by_k: no ground truth for " + p.token());
    for (std::size_t k = 1; k <= k_max; ++k) hits[k - 1] += hit_top_k(p, it->second.future_global, k, distance_m);
  }
  for (double& h : hits) h /= static_cast<double>(predictions.size());
  return hits;
}

}  // namespace covernet::eval
