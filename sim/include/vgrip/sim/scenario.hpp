// Pieces of a simulated scenario that change over a run or are written next to it: the belt's speed
// profile and the ground-truth log (CSV).
#pragma once

#include <fstream>
#include <string>
#include <vector>

#include "vgrip/sim/world.hpp"

namespace vgrip::sim {

/// The belt speed through a run: (t, speed) points, linear in between, the last speed after the last
/// point; before the first point the belt keeps its configured speed.
struct BeltProfile {
  struct Point {
    double t_s = 0, speed_mps = 0;
  };
  std::vector<Point> points;  ///< times increasing
  bool empty() const { return points.empty(); }
  double speed_at(double t, double before) const;
  /// From "T:V T:V ..." (seconds, m/s): throws std::invalid_argument naming the bad point (not T:V, not
  /// finite, times not increasing, |V| > 2 m/s).
  static BeltProfile parse(const std::vector<std::string>& points);
};

/// Ground truth at a row per body and sample: t_s, body (flange, part<i>), x_m, y_m, z_m, qw, qx, qy, qz,
/// held, touches, depth_m (the flange's rows: what the gripper body touches, ';' between, and the deepest
/// penetration). Throws std::runtime_error if the file cannot be written.
class TruthLog {
 public:
  explicit TruthLog(const std::string& path);
  /// One sample: the world now and the gripper body's contacts now (World::gripper_contacts, which the
  /// caller may need too).
  void write(const World& w, const std::vector<GripperContact>& contacts);

 private:
  std::ofstream out_;
  std::string path_;
};

}  // namespace vgrip::sim
