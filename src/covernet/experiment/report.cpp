#include "covernet/experiment/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "covernet/core/machine.hpp"
#include "covernet/experiment/learned.hpp"
#include "covernet/geometry/frames.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/predict/submission.hpp"
#include "covernet/raster/rasterizer.hpp"
#include "covernet/trajset/set_file.hpp"
#include "covernet/trajset/set_io.hpp"
#include "covernet/viz/canvas.hpp"
#include "covernet/viz/plot.hpp"
#include "covernet/viz/trajset_picture.hpp"

namespace covernet::experiment {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using nlohmann::json;

nlohmann::json machine_record() {
  const core::MachineInfo m = core::this_machine();
  return {{"cpu", m.cpu}, {"logical_cores", m.logical_cores}, {"learned_models", learned_models_backend()}};
}

std::vector<Column> table_columns(double hit_distance_m) {
  const std::string d = format_number(hit_distance_m);
  return {{"Model", "label"},
          {"Modes", "modes"},
          {"minADE_1", "minADE_1"},
          {"minADE_5", "minADE_5"},
          {"minADE_10", "minADE_10"},
          {"minADE_15", "minADE_15"},
          {"FDE", "FDE"},
          {"HitRate_5," + d + "m", "HitRate_5_" + d + "m"},
          {"MissRate_5,2m (devkit)", "MissRate_5_2m"},
          {"OffRoadRate", "OffRoadRate"},
          {"n", "n"}};
}

namespace {

// A number as the table shows it: rates with 3 decimals, the rest with 2.
std::string format_metric(const std::string& key, double x) {
  char text[32];
  const bool rate = key.rfind("HitRate", 0) == 0 || key.rfind("MissRate", 0) == 0 || key == "OffRoadRate";
  std::snprintf(text, sizeof text, rate ? "%.3f" : "%.2f", x);
  return text;
}

std::string cell(const json& row, const std::string& key) {
  const json& v = row.contains(key) ? row.at(key) : json(nullptr);
  if (v.is_null()) return "–";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_integer() || v.is_number_unsigned()) return std::to_string(v.get<long long>());
  std::string text = format_metric(key, v.get<double>());
  // Over seeds: the mean ± the runs' standard deviation; over agents: the bootstrap interval.
  if (row.contains("std") && row.at("std").contains(key)) {
    text += " ± " + format_metric(key, row.at("std").at(key).get<double>());
  }
  if (row.contains("ci95") && row.at("ci95").contains(key)) {
    const json& ci = row.at("ci95").at(key);
    text += " [" + format_metric(key, ci.at(0).get<double>()) + ", " + format_metric(key, ci.at(1).get<double>()) + "]";
  }
  return text;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// --- Fig. 4: example predictions over the same input --------------------------------

// A raster resampled to rows x cols by nearest neighbour.
raster::Image resample_nearest(const raster::Image& r, int rows, int cols) {
  raster::Image img{rows, cols, std::vector<std::uint8_t>(static_cast<std::size_t>(rows) * cols * 3, 0)};
  for (int row = 0; row < img.rows; ++row) {
    for (int col = 0; col < img.cols; ++col) {
      const int sr = row * r.rows / img.rows, sc = col * r.cols / img.cols;
      for (int k = 0; k < 3; ++k) {
        img.rgb[(static_cast<std::size_t>(row) * img.cols + col) * 3 + k] =
            r.rgb[(static_cast<std::size_t>(sr) * r.cols + sc) * 3 + k];
      }
    }
  }
  return img;
}

// The background of a Fig. 4 panel: the models' input raster (raster::Rasterizer at its
// defaults, paper §3.1) resampled to the panel, and the panel's agent-frame window.
class ExampleBackground {
 public:
  ExampleBackground(const ns::PredictHelper& helper, int panel_px)
      : rasterizer_(helper.tables(), raster::RasterOptions{}), panel_px_(panel_px) {}
  // Agent frame (m) -> panel pixel.
  viz::Point to_px(geometry::Vec2 local) const {
    const raster::RasterOptions& v = rasterizer_.params();
    const double sx = panel_px_ / (v.left_m + v.right_m);
    const double sy = panel_px_ / (v.behind_m + v.ahead_m);
    return {(local.x + v.left_m) * sx, (v.ahead_m - local.y) * sy};
  }
  raster::Image render(const data::AgentSample& sample) const {
    return resample_nearest(rasterizer_.render(sample.token()), panel_px_, panel_px_);
  }

 private:
  raster::Rasterizer rasterizer_;
  int panel_px_;
};

// Copies an image onto the canvas as runs of equal colour (one rectangle per run).
void blit(viz::Canvas& canvas, const raster::Image& img, double left_px, double top_px) {
  for (int row = 0; row < img.rows; ++row) {
    int col = 0;
    while (col < img.cols) {
      const std::uint8_t* p = &img.rgb[(static_cast<std::size_t>(row) * img.cols + col) * 3];
      int end = col + 1;
      while (end < img.cols && std::equal(p, p + 3, &img.rgb[(static_cast<std::size_t>(row) * img.cols + end) * 3])) {
        ++end;
      }
      // Washed out (45% of the image over light grey) so that the drawn modes stand out
      // from the raster's own colours (lanes are coloured by heading).
      auto wash = [](std::uint8_t v) { return 0.45 * v / 255.0 + 0.55 * 0.92; };
      canvas.rectangle({left_px + col, top_px + row}, end - col, 1.0, {wash(p[0]), wash(p[1]), wash(p[2]), 1.0});
      col = end;
    }
  }
}

// Draws the parts of a polyline inside the rectangle [x0, x1] x [y0, y1] (Liang-Barsky
// per segment): modes that leave the panel must not draw over its neighbours.
void clipped_polyline(viz::Canvas& canvas, const std::vector<viz::Point>& pts, double x0, double y0, double x1,
                      double y1, const viz::Stroke& stroke) {
  std::vector<viz::Point> run;
  auto flush = [&] {
    if (run.size() >= 2) canvas.polyline(run, stroke);
    run.clear();
  };
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const viz::Point a = pts[i], b = pts[i + 1];
    const double dx = b.x - a.x, dy = b.y - a.y;
    double t0 = 0.0, t1 = 1.0;
    bool visible = true;
    for (const auto& [p, q] : {std::pair{-dx, a.x - x0}, std::pair{dx, x1 - a.x}, std::pair{-dy, a.y - y0},
                               std::pair{dy, y1 - a.y}}) {
      if (p == 0.0) {
        if (q < 0.0) visible = false;
      } else {
        const double t = q / p;
        if (p < 0.0) t0 = std::max(t0, t);
        else t1 = std::min(t1, t);
      }
    }
    if (!visible || t0 > t1) {
      flush();
      continue;
    }
    const viz::Point ca{a.x + t0 * dx, a.y + t0 * dy}, cb{a.x + t1 * dx, a.y + t1 * dy};
    if (run.empty() || t0 > 0.0) {
      flush();
      run.push_back(ca);
    }
    run.push_back(cb);
    if (t1 < 1.0) flush();
  }
  flush();
}

std::vector<predict::Prediction> read_predictions(const fs::path& path) {
  predict::PredictionChecks checks;
  checks.max_modes = 0;
  return predict::read_submission(path, checks);
}

// Writes figures/examples.png; returns false when there is nothing to draw.
bool write_examples(const ReportInput& in, const std::vector<const json*>& models, const fs::path& out) {
  const EvaluationConfig& ev = in.config->evaluation;
  if (!in.helper || models.empty() || ev.examples <= 0) return false;
  // Predictions by token, per model; the examples are tokens every model predicted.
  std::vector<std::map<std::string, predict::Prediction>> by_model;
  for (const json* row : models) {
    std::map<std::string, predict::Prediction> m;
    for (auto& p : read_predictions(in.run_dir / row->at("predictions").get<std::string>())) {
      m.emplace(p.token(), std::move(p));
    }
    by_model.push_back(std::move(m));
  }
  std::vector<std::pair<double, std::string>> candidates;
  for (const auto& [token, p] : by_model.front()) {
    bool everywhere = true;
    for (const auto& m : by_model) everywhere = everywhere && m.count(token);
    if (!everywhere) continue;
    const data::AgentSample s = in.helper->agent_sample(token);
    if (s.future_agent.empty()) continue;
    candidates.push_back({std::abs(s.future_agent.back().x), token});
  }
  const std::vector<std::string> tokens = example_tokens(std::move(candidates), ev.examples);
  if (tokens.empty()) return false;
  constexpr int kPanel = 250, kGap = 12, kTitle = 22, kTop = 34;
  const int cols = static_cast<int>(models.size()), rows = static_cast<int>(tokens.size());
  viz::Canvas canvas(std::max(600, kGap + cols * (kPanel + kGap)), kTop + rows * (kPanel + kTitle + kGap) + 22);
  ExampleBackground background(*in.helper, kPanel);
  canvas.text({kGap, 24}, "Top 5 modes (magenta; thickest = most probable), ground truth (black, dashed)",
              viz::colors::kBlack, 14);
  for (int r = 0; r < rows; ++r) {
    const data::AgentSample s = in.helper->agent_sample(tokens[r]);
    const geometry::AgentFrame frame(s.position(), s.rotation);
    const raster::Image img = background.render(s);
    for (int c = 0; c < cols; ++c) {
      const double left = kGap + c * (kPanel + kGap);
      const double top = kTop + r * (kPanel + kTitle + kGap) + kTitle;
      char speed[48];
      std::snprintf(speed, sizeof speed, "  (agent %d, %.1f m/s)", r + 1, s.speed_mps.value_or(0.0));
      canvas.text({left, top - 5}, models[c]->at("label").get<std::string>() + speed, viz::colors::kBlack, 12);
      blit(canvas, img, left, top);
      auto px = [&](geometry::Vec2 global) {
        const viz::Point p = background.to_px(frame.to_local(global));
        return viz::Point{p.x + left, p.y + top};
      };
      const predict::Prediction& p = by_model[c].at(tokens[r]);
      const auto order = predict::modes_by_probability(p.probabilities);
      const std::size_t shown = std::min<std::size_t>(5, order.size());
      for (std::size_t k = shown; k-- > 0;) {
        std::vector<viz::Point> line{px(s.position())};
        for (const auto& q : p.modes[order[k]]) line.push_back(px(q));
        const double alpha = 1.0 - 0.15 * static_cast<double>(k);
        clipped_polyline(canvas, line, left, top, left + kPanel, top + kPanel,
                         {{0.75, 0.0, 0.75, alpha}, k == 0 ? 3.2 : 1.8, /*dashed=*/false});
      }
      std::vector<viz::Point> gt{px(s.position())};
      for (const auto& q : s.future_global) gt.push_back(px(q));
      clipped_polyline(canvas, gt, left, top, left + kPanel, top + kPanel, {{0.0, 0.0, 0.0, 1.0}, 2.2, /*dashed=*/true});
      std::vector<viz::Point> inside;
      for (std::size_t i = 1; i < gt.size(); ++i) {
        if (gt[i].x >= left && gt[i].x <= left + kPanel && gt[i].y >= top && gt[i].y <= top + kPanel) inside.push_back(gt[i]);
      }
      canvas.points(inside, {0.0, 0.0, 0.0, 1.0}, 2.4);
      canvas.rectangle_outline({left, top}, kPanel, kPanel, {viz::colors::kGrey, 1.0, /*dashed=*/false});
    }
  }
  canvas.text({kGap, static_cast<double>(canvas.height() - 6)},
              "Background: input rasters (raster::Rasterizer); agent frame, heading up, 50 m x 50 m.",
              viz::colors::kGrey, 11);
  canvas.save_png(out);
  return true;
}

// --- Fig. 5, 6, 7 -----------------------------------------------------------------------

bool write_curve(const json& curve, const fs::path& out) {
  if (curve.is_null()) return false;
  const auto eps = curve.at("epsilon").get<std::vector<double>>();
  auto as_doubles = [&](const char* key) { return curve.at(key).get<std::vector<double>>(); };
  std::vector<viz::LineSeries> series = {
      {"fixed", eps, as_doubles("fixed"), std::nullopt, /*markers=*/true, /*dashed=*/false},
      {"hybrid, profiles first (paper)", eps, as_doubles("hybrid"), std::nullopt, /*markers=*/true,
       /*dashed=*/false},
      {"  of which dynamic", eps, as_doubles("hybrid_dynamic"), std::nullopt, /*markers=*/true, /*dashed=*/true}};
  // Curves of runs before the joint hybrid existed have no "joint".
  if (curve.contains("joint")) {
    series.push_back({"hybrid, joint greedy", eps, as_doubles("joint"), std::nullopt, /*markers=*/true,
                      /*dashed=*/false});
  }
  viz::LinePlotOptions o;
  o.title = "Trajectories needed for 100% coverage of " + std::to_string(curve.at("n_candidates").get<std::size_t>()) +
            " train futures (Fig. 5)";
  o.x_label = "epsilon, max point-wise L2 distance (m)";
  o.y_label = "number of trajectories";
  viz::draw_line_plot(series, o).save_png(out);
  return true;
}

bool write_hit_rate(const std::vector<json>& rows, double d, const fs::path& out) {
  std::vector<viz::LineSeries> series;
  for (const json& row : rows) {
    const auto hits = row.at("hit_rate_by_k").get<std::vector<double>>();
    std::vector<double> k(hits.size());
    for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<double>(i + 1);
    series.push_back({row.at("label").get<std::string>(), k, hits, std::nullopt, /*markers=*/true, /*dashed=*/false});
  }
  if (series.empty()) return false;
  viz::LinePlotOptions o;
  o.title = "HitRate_{k," + format_number(d) + "m} versus k (Fig. 6)";
  o.x_label = "k, number of most probable modes";
  o.y_label = "hit rate";
  o.legend_at = "lower right";
  viz::draw_line_plot(series, o).save_png(out);
  return true;
}

// Fig. 7: one picture per fixed set, one per speed for dynamic and hybrid sets.
std::vector<std::pair<std::string, std::string>> write_set_pictures(const ReportInput& in, const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> out;  // (file relative to RUN_DIR, caption)
  for (const json& s : in.sets) {
    const std::string name = s.at("name");
    const std::string kind = s.at("kind");
    const fs::path file = in.run_dir / s.at("file").get<std::string>();
    viz::TrajectoryPictureOptions o;
    o.width_px = 420;
    o.height_px = 480;
    if (kind == "fixed") {
      const trajset::TrajectorySet set = trajset::read_trajectory_set(file);
      o.title = name + ": " + std::to_string(set.size()) + " trajectories (eps " +
                format_number(s.at("epsilon_m").get<double>()) + " m)";
      const std::string rel = "figures/set_" + name + ".png";
      viz::draw_trajectory_sets({{&set, "", std::nullopt, 1.0, 0.7, /*end_points=*/false}}, o).save_png(in.run_dir / rel);
      out.push_back({rel, o.title});
    } else {
      // Dynamic and hybrid sets read as one bin; a speed-conditioned set is drawn with the
      // bin of each picture's speed.
      const trajset::SpeedConditionedSet file_set = trajset::read_speed_conditioned_set(file);
      for (double v : in.config->sets.picture_speeds_mps) {
        const trajset::DynamicSet& set = file_set.bins[file_set.bin_index(v)];
        const trajset::TrajectorySet all = set.materialise(v);
        std::vector<std::size_t> dyn(set.profiles.size()), fix(set.fixed.size());
        for (std::size_t i = 0; i < dyn.size(); ++i) dyn[i] = i;
        for (std::size_t i = 0; i < fix.size(); ++i) fix[i] = dyn.size() + i;
        const trajset::TrajectorySet dyn_part = all.subset(dyn), fix_part = all.subset(fix);
        std::vector<viz::TrajectoryGroup> groups;
        auto group = [](const trajset::TrajectorySet* part, const std::string& label, viz::Color color) {
          return viz::TrajectoryGroup{part, label, color, 1.0, 0.6, /*end_points=*/false};
        };
        if (!dyn.empty()) groups.push_back(group(&dyn_part, "dynamic (" + std::to_string(dyn.size()) + ")", viz::colors::kBlue));
        if (!fix.empty()) groups.push_back(group(&fix_part, "fixed (" + std::to_string(fix.size()) + ")", viz::colors::kOrange));
        if (groups.empty()) continue;
        o.title = name + " at " + format_number(v) + " m/s: " + std::to_string(set.size()) + " trajectories";
        const std::string rel = "figures/set_" + name + "_" + format_number(v) + "mps.png";
        viz::draw_trajectory_sets(groups, o).save_png(in.run_dir / rel);
        out.push_back({rel, o.title});
      }
    }
  }
  (void)dir;
  return out;
}

// Which split fitted, which selected and which evaluated, in words, so that a reader of
// the table knows the numbers were not picked on the data they report (or that they
// were, when the config allowed it).
std::string selection_sentence(const DataConfig& d) {
  std::string text = "models fitted on the " + d.train_split + " split, their best epoch selected on the " +
                     d.select_split + " split";
  if (d.select_split == d.val_split) text += " (the evaluation split itself: allow_selection_on_eval_split)";
  return text;
}

// How the modes were ranked when not as the paper ranks them: "" or a sentence.
std::string decoding_sentence(const EvaluationConfig& e) {
  if (!e.on_road_first) return "";
  return " Every model's modes were conditioned on the drivable area before the top " + std::to_string(e.top_modes) +
         " were kept (evaluation.on_road_first: a mode that leaves it gets probability 0; not in the paper).";
}

json split_roles_json(const DataConfig& d) {
  return {{"train", d.train_split},
          {"select", d.select_split},
          {"eval", d.val_split},
          {"allow_selection_on_eval_split", d.allow_selection_on_eval_split},
          {"derived", config::to_json(d.splits)}};
}

}  // namespace

// The share of the val futures (from
// scenes the sets were not built from) within `coverage_epsilons_m[which]` of the set,
// against the elements an agent gets: k, or a speed-conditioned set's mean over the val
// agents (its k is the largest bin). One line per kind, its sets in order of size.
bool write_sets_pareto(const std::vector<json>& sets, const std::vector<double>& coverage_epsilons_m,
                       std::size_t which, const fs::path& out) {
  std::map<std::string, std::vector<std::pair<double, double>>> by_kind;  // kind -> (elements, covered)
  for (const json& s : sets) {
    if (!s.contains("val_coverage") || s.at("val_coverage").size() <= which) continue;
    const double elements = s.contains("elements_per_agent_mean") ? s.at("elements_per_agent_mean").get<double>()
                                                                   : s.at("k").get<double>();
    by_kind[s.at("kind").get<std::string>()].push_back(
        {elements, s.at("val_coverage")[which].at("covered").get<double>()});
  }
  if (by_kind.empty()) return false;
  std::vector<viz::LineSeries> series;
  for (auto& [kind, points] : by_kind) {
    std::sort(points.begin(), points.end());
    viz::LineSeries line{kind, {}, {}, std::nullopt, /*markers=*/true, /*dashed=*/false};
    for (const auto& [x, y] : points) {
      line.x.push_back(x);
      line.y.push_back(y);
    }
    series.push_back(std::move(line));
  }
  viz::LinePlotOptions o;
  o.title = "Held-out coverage: val futures within " + format_number(coverage_epsilons_m[which]) +
            " m of the set, against its size";
  o.x_label = "elements per agent (speed-conditioned: mean over the val agents)";
  o.y_label = "fraction of val futures covered";
  o.legend_at = "lower right";
  viz::draw_line_plot(series, o).save_png(out);
  return true;
}

std::string sets_markdown(const std::vector<json>& sets, const std::vector<double>& coverage_epsilons_m) {
  std::ostringstream md;
  md << "| set | kind | epsilon (m) | size |";
  for (double e : coverage_epsilons_m) md << " val coverage @" << format_number(e) << " m |";
  md << "\n|---|---|---|---|";
  for (std::size_t i = 0; i < coverage_epsilons_m.size(); ++i) md << "---|";
  md << "\n";
  for (const json& s : sets) {
    char eps[32];
    // Sets read from files have no epsilon of their own (0): shown as "–".
    const double epsilon_m = s.at("epsilon_m").get<double>();
    std::snprintf(eps, sizeof eps, "%.3g", epsilon_m);
    if (epsilon_m == 0.0) std::snprintf(eps, sizeof eps, "%s", "–");
    md << "| " << s.at("name").get<std::string>() << " | " << s.at("kind").get<std::string>() << " | " << eps << " | "
       << s.at("k").get<std::size_t>();
    if (s.contains("k_dynamic") && s.at("kind") == "hybrid") {
      md << " (" << s.at("k_dynamic").get<std::size_t>() << " dynamic)";
    }
    if (s.contains("elements_per_agent_mean")) {  // speed-conditioned: K is the largest bin
      char mean[32];
      std::snprintf(mean, sizeof mean, "%.0f", s.at("elements_per_agent_mean").get<double>());
      md << " (largest bin; " << mean << " per agent)";
    }
    md << " |";
    for (const json& c : s.at("val_coverage")) {
      char pct[32];
      std::snprintf(pct, sizeof pct, "%.1f%%", 100.0 * c.at("covered").get<double>());
      md << " " << pct << " |";
    }
    md << "\n";
  }
  return md.str();
}

std::vector<const json*> example_rows(const EvaluationConfig& evaluation, const std::vector<json>& rows) {
  std::vector<const json*> out;
  if (!evaluation.example_models.empty()) {
    for (const std::string& n : evaluation.example_models) {
      for (const json& row : rows) {
        if (row.at("model") == n) out.push_back(&row);
      }
    }
    return out;
  }
  for (int pass = 0; pass < 2; ++pass) {
    for (const json& row : rows) {
      const std::string kind = row.at("kind");
      const bool learned = kind == "covernet" || kind == "mtp" || kind == "multipath";
      if ((pass == 0) == learned && out.size() < 4) out.push_back(&row);
    }
  }
  std::stable_sort(out.begin(), out.end(), [&](const json* a, const json* b) { return a < b; });  // config order
  return out;
}

std::vector<std::string> example_tokens(std::vector<std::pair<double, std::string>> candidates, int count) {
  std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  std::vector<std::string> tokens;
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(std::max(count, 0)), candidates.size());
  for (std::size_t i = 0; i < n; ++i) {
    const double q = 0.02 + 0.6 * static_cast<double>(i) / static_cast<double>(std::max<std::size_t>(n, 1));
    std::size_t at = static_cast<std::size_t>(q * static_cast<double>(candidates.size()));
    at = std::min(at, candidates.size() - 1);
    if (std::find(tokens.begin(), tokens.end(), candidates[at].second) == tokens.end()) tokens.push_back(candidates[at].second);
  }
  return tokens;
}

std::string markdown_table(const std::vector<json>& rows, double hit_distance_m) {
  const auto columns = table_columns(hit_distance_m);
  std::ostringstream md;
  md << "|";
  for (const Column& c : columns) md << " " << c.title << " |";
  md << "\n|";
  for (std::size_t i = 0; i < columns.size(); ++i) md << (i == 0 ? "---|" : "---:|");
  md << "\n";
  for (const json& row : rows) {
    md << "|";
    for (const Column& c : columns) md << " " << cell(row, c.key) << " |";
    md << "\n";
  }
  return md.str();
}

std::vector<std::string> write_report(const ReportInput& in) {
  const ExperimentConfig& config = *in.config;
  const double d = config.evaluation.hit_distance_m;
  const fs::path figures = in.run_dir / "figures";
  std::vector<std::string> written;
  std::vector<std::pair<std::string, std::string>> figure_list;  // (relative file, caption)
  std::vector<std::pair<std::string, std::string>> set_pictures;
  // A build without cairo writes the tables and says where the figures went.
  const bool pictures = viz::pictures_available();
  const std::string no_pictures = std::string("No figures: ") + viz::kNoPicturesReason +
                                  "; rebuild with libcairo2-dev and rerun the report stage to draw them.";
  if (pictures) fs::create_directories(figures);

  if (pictures && write_curve(in.curve, figures / "coverage_curve.png")) {
    figure_list.push_back({"figures/coverage_curve.png", "Fig. 5: set size for 100% coverage of the train futures"});
  }
  for (std::size_t i = 0; pictures && i < config.sets.coverage_epsilons_m.size(); ++i) {
    const std::string eps = format_number(config.sets.coverage_epsilons_m[i]);
    const std::string rel = "figures/sets_heldout_" + eps + "m.png";
    if (write_sets_pareto(in.sets, config.sets.coverage_epsilons_m, i, in.run_dir / rel)) {
      figure_list.push_back({rel, "Sets on futures they never saw: val coverage within " + eps +
                                      " m against elements per agent"});
    }
  }
  if (pictures && write_hit_rate(in.rows, d, figures / "hit_rate_vs_k.png")) {
    figure_list.push_back({"figures/hit_rate_vs_k.png", "Fig. 6: HitRate_{k," + format_number(d) + "m} versus k"});
  }
  if (pictures && write_examples(in, example_rows(config.evaluation, in.rows), figures / "examples.png")) {
    figure_list.push_back({"figures/examples.png", "Fig. 4: example predictions of several models on the same inputs"});
  }
  if (pictures) set_pictures = write_set_pictures(in, figures);
  for (const auto& f : figure_list) written.push_back(f.first);
  for (const auto& f : set_pictures) written.push_back(f.first);

  const std::string table = markdown_table(in.rows, d);
  const std::string sets_table = sets_markdown(in.sets, config.sets.coverage_epsilons_m);

  // Where this report was written, and where the models were trained when that differs.
  const json machine = machine_record();
  std::string machine_line = "Written on " + machine.at("cpu").get<std::string>() + " (" +
                             std::to_string(machine.at("logical_cores").get<unsigned>()) + " logical cores), " +
                             machine.at("learned_models").get<std::string>() + ".";
  for (const auto& [stage, trained] : in.trained_on.items()) {
    if (trained != machine) machine_line += " " + stage + " ran on " + trained.at("cpu").get<std::string>() + ", " +
                                            trained.at("learned_models").get<std::string>() + ".";
  }

  // results.md
  std::ostringstream md;
  md << "# " << config.name << ": results\n\n"
     << "Config `" << config.source << "`; " << in.rows.size() << " model(s) evaluated on the "
     << config.data.val_split << " split (" << covernet::config::name(config.data.source) << " data); "
     << selection_sentence(config.data) << ". Metrics as in the paper (§4.4): "
     << "minADE_k over the k most probable modes, FDE of the most probable mode, HitRate_{5," << format_number(d)
     << "m} (some top-5 mode within " << format_number(d) << " m at every point), plus the devkit's MissRateTopK_2 at "
     << "k = 5 and OffRoadRate. [a, b]: the 95 % bootstrap interval over agents of the mean; "
     << "a ± s: the mean and standard deviation over training seeds (training.seeds)."
     << decoding_sentence(config.evaluation) << " " << machine_line << "\n\n"
     << table << "\n";
  for (const auto& [model, why] : in.pending) md << "- " << model << ": " << why << "\n";
  md << "\n## Trajectory sets\n\n" << sets_table << "\n## Figures\n\n";
  if (!pictures) md << no_pictures << "\n";
  for (const auto& [file, caption] : figure_list) md << "### " << caption << "\n\n![" << caption << "](" << file << ")\n\n";
  if (!set_pictures.empty()) {
    md << "### Fig. 7: trajectory sets\n\n";
    for (const auto& [file, caption] : set_pictures) md << "![" << caption << "](" << file << ")\n";
  }
  io::write_text_atomic(in.run_dir / "results.md", md.str());
  written.push_back("results.md");

  // results.json
  json columns = json::array();
  for (const Column& c : table_columns(d)) columns.push_back({{"title", c.title}, {"key", c.key}});
  json pending = json::array();
  for (const auto& [model, why] : in.pending) pending.push_back({{"model", model}, {"why", why}});
  json figs = json::array();
  for (const auto& [file, caption] : figure_list) figs.push_back({{"file", file}, {"caption", caption}});
  for (const auto& [file, caption] : set_pictures) figs.push_back({{"file", file}, {"caption", caption}});
  const json results = {{"name", config.name}, {"config", config.source}, {"splits", split_roles_json(config.data)},
                        {"columns", columns},  {"rows", in.rows},         {"pending", pending},
                        {"sets", in.sets},     {"curve", in.curve},       {"data", in.data},
                        {"figures", figs},     {"evaluation", to_json(config.evaluation)},
                        {"machine", machine},  {"trained_on", in.trained_on}};
  io::write_text_atomic(in.run_dir / "results.json", results.dump(2) + "\n");
  written.push_back("results.json");

  // index.html
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << html_escape(config.name)
       << " results</title>\n<style>body{font-family:sans-serif;margin:24px;max-width:1180px;color:#222}"
          "table{border-collapse:collapse;margin:12px 0}td,th{border:1px solid #bbb;padding:4px 8px;text-align:right}"
          "td:first-child,th:first-child{text-align:left}th{background:#eee}img{max-width:100%;border:1px solid #ddd}"
          ".grid{display:flex;flex-wrap:wrap;gap:8px}.grid img{width:360px}figure{margin:16px 0}"
          ".plots{display:flex;flex-wrap:wrap;gap:16px}.plots figure{width:560px;margin:0}</style></head><body>\n";
  html << "<h1>" << html_escape(config.name) << ": CoverNet study</h1>\n<p>Config <code>" << html_escape(config.source)
       << "</code>, evaluation on the <b>" << html_escape(config.data.val_split) << "</b> split of the "
       << html_escape(std::string(covernet::config::name(config.data.source))) << " data; "
       << html_escape(selection_sentence(config.data)) << ". Table 1 columns of the paper plus the devkit's MissRate and "
       << "OffRoadRate." << html_escape(decoding_sentence(config.evaluation)) << " " << html_escape(machine_line)
       << " Also as <a href=\"results.md\">results.md</a> and <a href=\"results.json\">results.json</a>.</p>\n";
  html << "<h2>Table 1</h2>\n<table><tr>";
  for (const Column& c : table_columns(d)) html << "<th>" << html_escape(c.title) << "</th>";
  html << "</tr>\n";
  for (const json& row : in.rows) {
    html << "<tr>";
    for (const Column& c : table_columns(d)) html << "<td>" << html_escape(cell(row, c.key)) << "</td>";
    html << "</tr>\n";
  }
  html << "</table>\n";
  if (!in.pending.empty()) {
    html << "<ul>";
    for (const auto& [model, why] : in.pending) html << "<li>" << html_escape(model) << ": " << html_escape(why) << "</li>";
    html << "</ul>\n";
  }
  html << "<h2>Trajectory sets</h2>\n<table><tr><th>set</th><th>kind</th><th>epsilon (m)</th><th>size</th>";
  for (double e : config.sets.coverage_epsilons_m) html << "<th>val coverage @" << format_number(e) << " m</th>";
  html << "</tr>\n";
  for (const json& s : in.sets) {
    char eps[32];
    // Sets read from files have no epsilon of their own (0): shown as "–".
    const double epsilon_m = s.at("epsilon_m").get<double>();
    std::snprintf(eps, sizeof eps, "%.3g", epsilon_m);
    if (epsilon_m == 0.0) std::snprintf(eps, sizeof eps, "%s", "–");
    html << "<tr><td>" << html_escape(s.at("name").get<std::string>()) << "</td><td>"
         << html_escape(s.at("kind").get<std::string>()) << "</td><td>" << eps << "</td><td>"
         << s.at("k").get<std::size_t>() << "</td>";
    for (const json& c : s.at("val_coverage")) {
      char pct[32];
      std::snprintf(pct, sizeof pct, "%.1f%%", 100.0 * c.at("covered").get<double>());
      html << "<td>" << pct << "</td>";
    }
    html << "</tr>\n";
  }
  html << "</table>\n";
  if (!pictures) html << "<p>" << html_escape(no_pictures) << "</p>\n";
  // The two plots side by side, then the example pictures at full width.
  html << "<div class=\"plots\">";
  for (const auto& [file, caption] : figure_list) {
    if (file == "figures/examples.png") continue;
    html << "<figure><figcaption><h2>" << html_escape(caption) << "</h2></figcaption><img src=\"" << html_escape(file)
         << "\" alt=\"" << html_escape(caption) << "\"></figure>\n";
  }
  html << "</div>\n";
  for (const auto& [file, caption] : figure_list) {
    if (file != "figures/examples.png") continue;
    html << "<figure><figcaption><h2>" << html_escape(caption) << "</h2></figcaption><img src=\"" << html_escape(file)
         << "\" alt=\"" << html_escape(caption) << "\"></figure>\n";
  }
  if (!set_pictures.empty()) {
    html << "<h2>Fig. 7: trajectory sets</h2>\n<div class=\"grid\">";
    for (const auto& [file, caption] : set_pictures) {
      html << "<img src=\"" << html_escape(file) << "\" alt=\"" << html_escape(caption) << "\" title=\""
           << html_escape(caption) << "\">";
    }
    html << "</div>\n";
  }
  html << "</body></html>\n";
  io::write_text_atomic(in.run_dir / "index.html", html.str());
  written.push_back("index.html");
  if (in.show_progress) {
    std::fprintf(stderr, "[experiment] report: %zu rows, %zu figures -> %s\n", in.rows.size(),
                 figure_list.size() + set_pictures.size(), (in.run_dir / "index.html").c_str());
  }
  return written;
}

}  // namespace covernet::experiment
