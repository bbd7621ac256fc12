#pragma once
// The agent frame of the nuScenes devkit and of the CoverNet sets: origin at the agent's
// position, +y along its heading, +x to its right. Conversions use the same arithmetic as
// the devkit's convert_global_coords_to_local / convert_local_coords_to_global
// (nuscenes/prediction/helper.py), so results agree to rounding.

#include <span>
#include <vector>

#include "covernet/geometry/pose2.hpp"
#include "covernet/geometry/quaternion.hpp"

namespace covernet::geometry {

// The frame of an agent at global position `translation` (x, y; z is ignored) with
// global heading `yaw_rad` (counter-clockwise from east).
class AgentFrame {
 public:
  AgentFrame(Vec2 translation, double yaw_rad);
  // From a nuScenes annotation's translation and rotation quaternion.
  AgentFrame(Vec2 translation, const Quaternion& rotation);

  Vec2 to_local(Vec2 global) const;
  Vec2 to_global(Vec2 local) const;
  // A global heading as seen in the agent frame: the angle from the agent frame's +x
  // axis, so the agent itself points at +pi/2.
  double yaw_to_local(double global_yaw_rad) const;

  std::vector<Vec2> to_local(std::span<const Vec2> global) const;
  std::vector<Vec2> to_global(std::span<const Vec2> local) const;

  Vec2 translation() const { return translation_; }
  double yaw_rad() const { return yaw_rad_; }

 private:
  Vec2 translation_;
  double yaw_rad_;
  // The devkit rotates by angle_of_rotation(yaw) = pi/2 - yaw (global -> local).
  double cos_, sin_;
};

}  // namespace covernet::geometry
