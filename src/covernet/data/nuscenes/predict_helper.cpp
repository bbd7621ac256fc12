#include "covernet/data/nuscenes/predict_helper.hpp"

#include <cmath>
#include <numbers>

#include "covernet/core/error.hpp"
#include "covernet/geometry/frames.hpp"
#include "covernet/geometry/quaternion.hpp"

namespace covernet::data::nuscenes {

namespace {
constexpr double kBufferS = 0.15;           // the devkit's BUFFER
constexpr double kMicrosecondsPerSecond = 1e6;

geometry::Quaternion rotation_of(const AnnotationRecord& a) {
  return geometry::Quaternion::from_wxyz(a.rotation);
}

// Python's float modulo: the result takes the divisor's sign.
double python_mod(double a, double b) {
  double m = std::fmod(a, b);
  if (m != 0.0 && ((m < 0.0) != (b < 0.0))) m += b;
  return m;
}
}  // namespace

std::string AgentSampleOptions::validate() const {
  auto bad = [](const char* name, double v, const char* rule) {
    return std::string(name) + " = " + std::to_string(v) + ": " + rule;
  };
  if (!(past_s >= 0.0) || !std::isfinite(past_s)) return bad("past_s", past_s, "must be >= 0 seconds");
  if (!(future_s >= 0.0) || !std::isfinite(future_s)) return bad("future_s", future_s, "must be >= 0 seconds");
  if (!(max_time_diff_s > 0.0) || !std::isfinite(max_time_diff_s)) {
    return bad("max_time_diff_s", max_time_diff_s, "must be > 0 seconds");
  }
  return "";
}

double devkit_angle_diff(double x_rad, double y_rad, double period_rad) {
  double diff = python_mod(x_rad - y_rad + period_rad / 2, period_rad) - period_rad / 2;
  if (diff > std::numbers::pi) diff -= 2 * std::numbers::pi;
  return diff;
}

std::pair<Token, Token> parse_agent_token(const std::string& text) {
  const auto sep = text.find('_');
  if (sep == std::string::npos) {
    throw InputError("agent token '" + text + "': expected <instance>_<sample>");
  }
  const auto instance = Token::parse(std::string_view(text).substr(0, sep));
  const auto sample = Token::parse(std::string_view(text).substr(sep + 1));
  if (!instance || !sample) {
    throw InputError("agent token '" + text +
                     "': expected <instance>_<sample>, each 32 hex digits");
  }
  return {*instance, *sample};
}

RecordIndex PredictHelper::annotation(const std::string& agent_token) const {
  const auto [instance_token, sample_token] = parse_agent_token(agent_token);
  const auto instance = tables_.find_instance(instance_token);
  if (!instance) {
    throw InputError("agent token '" + agent_token + "': instance " + instance_token.str() +
                     " is not in instance.json");
  }
  const auto sample = tables_.find_sample(sample_token);
  if (!sample) {
    throw InputError("agent token '" + agent_token + "': sample " + sample_token.str() +
                     " is not in sample.json");
  }
  const auto a = tables_.annotation_of(*instance, *sample);
  if (!a) {
    throw InputError("agent token '" + agent_token +
                     "': the instance has no annotation in that sample");
  }
  return *a;
}

std::vector<RecordIndex> PredictHelper::iterate(RecordIndex start, double seconds,
                                                bool forward) const {
  std::vector<RecordIndex> out;
  if (seconds == 0.0) return out;  // the devkit returns early: nothing even within BUFFER
  const double seconds_with_buffer = seconds + kBufferS;
  const std::int64_t start_us = tables_.timestamp_of_annotation_us(start);
  const std::size_t max_annotations = static_cast<std::size_t>(2.0 * seconds);  // int(): floor
  RecordIndex at = start;
  double elapsed_s = 0.0;
  while (elapsed_s <= seconds_with_buffer && out.size() < max_annotations) {
    const AnnotationRecord& a = tables_.sample_annotation[at];
    const RecordIndex link = forward ? a.next : a.prev;
    if (link == kNoRecord) break;
    at = link;
    const std::int64_t now_us = tables_.timestamp_of_annotation_us(at);
    elapsed_s = static_cast<double>(std::llabs(now_us - start_us)) / kMicrosecondsPerSecond;
    if (elapsed_s < seconds_with_buffer) out.push_back(at);
  }
  return out;
}

std::vector<RecordIndex> PredictHelper::past(RecordIndex a, double seconds) const {
  return iterate(a, seconds, false);
}
std::vector<RecordIndex> PredictHelper::future(RecordIndex a, double seconds) const {
  return iterate(a, seconds, true);
}

std::optional<double> PredictHelper::time_to_prev_s(RecordIndex a, double max_time_diff_s) const {
  const AnnotationRecord& now = tables_.sample_annotation[a];
  if (now.prev == kNoRecord) return std::nullopt;
  // The devkit scales each timestamp to seconds before subtracting.
  const double now_s = 1e-6 * static_cast<double>(tables_.timestamp_of_annotation_us(a));
  const double prev_s = 1e-6 * static_cast<double>(tables_.timestamp_of_annotation_us(now.prev));
  const double dt_s = now_s - prev_s;
  if (!(dt_s <= max_time_diff_s)) return std::nullopt;
  return dt_s;
}

std::optional<double> PredictHelper::speed_mps(RecordIndex a, double max_time_diff_s) const {
  const auto dt_s = time_to_prev_s(a, max_time_diff_s);
  if (!dt_s) return std::nullopt;
  const AnnotationRecord& now = tables_.sample_annotation[a];
  const AnnotationRecord& prev = tables_.sample_annotation[now.prev];
  const double vx = (now.translation[0] - prev.translation[0]) / *dt_s;
  const double vy = (now.translation[1] - prev.translation[1]) / *dt_s;
  return std::sqrt(vx * vx + vy * vy);
}

std::optional<double> PredictHelper::heading_change_rate_radps(RecordIndex a,
                                                               double max_time_diff_s) const {
  const auto dt_s = time_to_prev_s(a, max_time_diff_s);
  if (!dt_s) return std::nullopt;
  const AnnotationRecord& now = tables_.sample_annotation[a];
  const AnnotationRecord& prev = tables_.sample_annotation[now.prev];
  const double yaw_now = geometry::quaternion_yaw(rotation_of(now));
  const double yaw_prev = geometry::quaternion_yaw(rotation_of(prev));
  return devkit_angle_diff(yaw_now, yaw_prev, 2 * std::numbers::pi) / *dt_s;
}

std::optional<double> PredictHelper::acceleration_mps2(RecordIndex a, double max_time_diff_s) const {
  const auto dt_s = time_to_prev_s(a, max_time_diff_s);
  if (!dt_s) return std::nullopt;
  // The devkit's inner velocities use their default max_time_diff (1.5 s); we use the
  // same max_time_diff_s throughout, which equals the devkit at the default.
  const auto v_now = speed_mps(a, max_time_diff_s);
  const auto v_prev = speed_mps(tables_.sample_annotation[a].prev, max_time_diff_s);
  if (!v_now || !v_prev) return std::nullopt;
  return (*v_now - *v_prev) / *dt_s;
}

AgentSample PredictHelper::agent_sample(RecordIndex a, const AgentSampleOptions& options) const {
  if (const std::string problem = options.validate(); !problem.empty()) {
    throw InputError("AgentSampleOptions: " + problem);
  }
  const AnnotationRecord& ann = tables_.sample_annotation[a];
  AgentSample s;
  s.instance_token = tables_.instance[ann.instance].token.str();
  s.sample_token = tables_.sample[ann.sample].token.str();
  s.category = tables_.category_of_annotation(a);
  s.map_name = tables_.map_name_of_sample(ann.sample);
  s.translation = ann.translation;
  s.rotation = rotation_of(ann);
  s.yaw_rad = geometry::quaternion_yaw(s.rotation);

  const geometry::AgentFrame frame({ann.translation[0], ann.translation[1]}, s.rotation);
  for (RecordIndex p : past(a, options.past_s)) {
    const auto& t = tables_.sample_annotation[p].translation;
    s.past_global.push_back({t[0], t[1]});
  }
  for (RecordIndex f : future(a, options.future_s)) {
    const auto& t = tables_.sample_annotation[f].translation;
    s.future_global.push_back({t[0], t[1]});
  }
  s.past_agent = frame.to_local(s.past_global);
  s.future_agent = frame.to_local(s.future_global);

  s.speed_mps = speed_mps(a, options.max_time_diff_s);
  s.acceleration_mps2 = acceleration_mps2(a, options.max_time_diff_s);
  s.heading_change_rate_radps = heading_change_rate_radps(a, options.max_time_diff_s);
  return s;
}

AgentSample PredictHelper::agent_sample(const std::string& agent_token,
                                        const AgentSampleOptions& options) const {
  return agent_sample(annotation(agent_token), options);
}

}  // namespace covernet::data::nuscenes
