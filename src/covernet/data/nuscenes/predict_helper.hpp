#pragma once
// The nuScenes devkit's PredictHelper (nuscenes/prediction/helper.py) over our Tables:
// past and future annotations of an agent, and its velocity, acceleration and heading
// change rate, with the devkit's arithmetic and NaN rules, assembled into AgentSamples.
//
// How seconds become annotations (the devkit's _iterate): walk prev (past) or next
// (future) links from the agent's annotation; keep an annotation while its sample is
// less than `seconds + 0.15 s` away from the present, and at most int(2 * seconds) of
// them (nuScenes keyframes are 2 Hz). Past comes out newest first, future oldest first;
// neither includes the present.
//
// Kinematics (the devkit's _compute_diff_between_sample_annotations): from this
// annotation and its prev link, dt = 1e-6 * t_now - 1e-6 * t_prev in seconds. Empty
// (the devkit's NaN) when there is no prev annotation or dt > max_time_diff_s.
//  - speed: |(p_now - p_prev) / dt| over x, y, m/s;
//  - heading change rate: angle_diff(yaw_now, yaw_prev) / dt, rad/s;
//  - acceleration: (speed_now - speed_prev) / dt, m/s^2, empty when either speed is.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "covernet/data/agent_sample.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/geometry/pose2.hpp"

namespace covernet::data::nuscenes {

struct AgentSampleOptions {
  double past_s = 2.0;            // history, seconds (the challenge uses 2 s)
  double future_s = 6.0;          // horizon, seconds (the challenge: 6 s = 12 points)
  double max_time_diff_s = 1.5;   // the devkit's max_time_diff
  // Returns "" when valid, otherwise a message naming the field, value and constraint.
  std::string validate() const;
};

// "<instance>_<sample>" -> the two tokens; InputError naming the text when malformed.
std::pair<Token, Token> parse_agent_token(const std::string& text);

class PredictHelper {
 public:
  explicit PredictHelper(const Tables& tables) : tables_(tables) {}

  // The annotation of token "<instance>_<sample>"; InputError naming the token when
  // either part is unknown or the instance has no annotation in that sample.
  RecordIndex annotation(const std::string& agent_token) const;

  // Annotations before (newest first) / after (oldest first) `annotation`.
  std::vector<RecordIndex> past(RecordIndex annotation, double seconds) const;
  std::vector<RecordIndex> future(RecordIndex annotation, double seconds) const;

  std::optional<double> speed_mps(RecordIndex annotation, double max_time_diff_s = 1.5) const;
  std::optional<double> acceleration_mps2(RecordIndex annotation, double max_time_diff_s = 1.5) const;
  std::optional<double> heading_change_rate_radps(RecordIndex annotation,
                                                  double max_time_diff_s = 1.5) const;

  AgentSample agent_sample(RecordIndex annotation, const AgentSampleOptions& options = {}) const;
  AgentSample agent_sample(const std::string& agent_token,
                           const AgentSampleOptions& options = {}) const;

  const Tables& tables() const { return tables_; }

 private:
  std::vector<RecordIndex> iterate(RecordIndex start, double seconds, bool forward) const;
  // dt to the prev annotation when the devkit would use it, else nullopt.
  std::optional<double> time_to_prev_s(RecordIndex annotation, double max_time_diff_s) const;

  const Tables& tables_;
};

// The devkit's angle_diff(x, y, period): the signed smallest angle from y to x.
double devkit_angle_diff(double x_rad, double y_rad, double period_rad);

}  // namespace covernet::data::nuscenes
