// What teaching a cell records (section 3.2): the Look position, the before- and after-grip poses Gb
// and Ga, the hand-eye and tool frames, and what camera 1 measured at Look (the object pose for
// (15a), the feature points for (15b)), read from and written to a YAML file a person can check.
#pragma once

#include <string>
#include <vector>

#include "vgrip/grip/grip.hpp"
#include "vgrip/robot/arm_model.hpp"

namespace vgrip::nodes {

struct TaughtCell {
  Joints q_look = Joints::Zero();
  Transform X_RF_look = Transform::Identity();
  Transform X_FC1 = Transform::Identity(), X_FG = Transform::Identity();
  Transform X_RGb = Transform::Identity(), X_RGa = Transform::Identity();  ///< as jogged, robot base
  Transform X_C1W = Transform::Identity();  ///< (15a) object in camera 1 at Look
  std::vector<int> point_ids;               ///< (15b) the tracker's feature ids ...
  std::vector<Vec3> p_C1;                   ///< ... and their points in camera 1 at Look
  int symmetry = 1;  ///< the part looks the same turned by 2 pi / symmetry about its z: the planner may grip so

  /// The loop equations' view of it.
  TaughtGrip grip() const;
  /// The part at Look as camera 1 saw it, in the robot base: X_RF_look * X_FC1 * X_C1W.
  Transform X_RW_look() const { return X_RF_look * X_FC1 * X_C1W; }
  /// The taught grips in the part's frame (the part as seen at Look): what the loop equations move with it.
  Transform X_WGb() const { return X_RW_look().inverse() * X_RGb; }
  Transform X_WGa() const { return X_RW_look().inverse() * X_RGa; }
};

/// Writes `path` (YAML, metres and radians; the poses also as KUKA X,Y,Z,A,B,C comments). Throws on I/O error.
void save_taught_cell(const TaughtCell& c, const std::string& path);
/// Reads it back; throws std::runtime_error naming the file and the key on anything malformed.
TaughtCell load_taught_cell(const std::string& path);

}  // namespace vgrip::nodes
