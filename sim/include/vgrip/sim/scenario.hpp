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
  /// n events at random times in [1 s, duration_s - 1 s] (seeded), each held until the next: two in three a
  /// step to `nominal` times a factor in [0.7, 1.3], one in three a stop of 0.5 to 3 s and a restart to
  /// `nominal`; each change a ramp of 0.2 s (a belt drive's acceleration). Events closer than 0.5 s are
  /// moved apart. Throws std::invalid_argument for n < 0 or a run too short for them.
  static BeltProfile random_events(int n, double nominal_mps, double duration_s, unsigned seed);
  /// Every point's time as "T:V" items, as parse() takes them.
  std::string to_string() const;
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
