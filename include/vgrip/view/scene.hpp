// The cell's state as the viewer shows it. Every message is opened (BusAuth), checked and decoded as a
// node would (the cell's description too, cell_t); the newest of each kind is kept, with the time it was taken (the log's event time, or the
// viewer's clock live), and one frame of the scene is a JSON text for the page.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/channels.hpp"
#include "vgrip/view/cell_view.hpp"

namespace vgrip::view {

/// One closing of the jaws, scored where the simulator's truth is on the bus: the TCP then against the
/// taught after-grip on the true part nearest it (the nearest of its symmetric twins, cell_t's symmetry).
/// The truth comes at the cameras' rate: the part's pose at the closing is carried on from the last two
/// truths before it (the belt's motion over at most 0.1 s). The taught grip is in the frame of the part
/// as vision saw it at Look, so the error includes the tracker's bias at teaching.
struct GraspScore {
  std::int64_t stamp = 0, utime = 0;  ///< when the jaws were seen shut: received, and the arm's sample time
  int part = -1;                      ///< the true part scored against; -1: no truth (error unknown)
  bool held = false;                  ///< the arm reported holding a part while the jaws stayed shut
  double error_mm = -1, error_deg = -1;  ///< -1: not known (no truth or no taught grip)
};

/// The numbers the page plots, as the scene says them now (absent: not known now).
struct PlotSample {
  std::optional<double> tracked_mm;    ///< the tracked part against the truth at its exposure
  std::optional<double> predicted_mm;  ///< the predictor's part now against the truth now, while it follows one
  std::optional<double> target_mm;     ///< the TCP to the planner's target
  std::optional<double> latency_ms;    ///< exposure to the first command computed from the newest measurement
  std::int64_t latency_features_seq = -1;
};

class Scene {
 public:
  Scene(CellView cell, msgs::BusAuth auth, msgs::Channels channels = {});
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;

  /// One message as it came off the bus or out of a log. Channels the viewer does not draw are ignored,
  /// and stereo pairs after the first of each 0.1 s are not even decoded; a message that does not open, check or decode is refused and counted
  /// by reason. `stamp_us`: when it was received (forget_before's clock). Returns true when it changed the scene.
  bool take(const std::string& channel, const void* data, int size, std::int64_t stamp_us);
  /// Forgets every message (a seek starts from here), and the grasps it scored itself.
  void clear();
  /// Forgets what was taken before stamp_us (so a scene played to t equals one rebuilt from a window before t);
  /// the grasps scored stay.
  void forget_before(std::int64_t stamp_us);
  /// Every closing of the jaws this scene saw, oldest first (at most the last 1000).
  const std::vector<GraspScore>& grasps() const;
  /// A log's grasps, scored once over the whole log: the frame then shows those stamped up to the newest
  /// message taken, whatever the play head's path (a seek back and forth shows the same).
  void set_grasp_history(std::vector<GraspScore> history);
  bool holding() const;  ///< the arm status says the gripper holds a part
  /// The cell it draws with: the newest cell_t while the scene holds one (it is forgotten like any message),
  /// else the one it was made with (a cell's files).
  const CellView& cell() const;
  bool cell_from_bus() const;
  /// Counts the changes of cell(): a page needs the cell again when it moves.
  std::int64_t cell_revision() const;
  /// The cameras' latest pictures: the first stereo pair of every 0.1 s (at most 10 a second), shrunk to
  /// at most 160 pixels wide, gray; each {"type":"image","camera":i,...,"gray_b64":...}. The revision counts
  /// their changes.
  std::vector<std::string> pictures_json() const;
  std::int64_t picture_revision() const;

  PlotSample plot_sample() const;
  /// The frame: {"type":"scene","t":t_s, "arm":..., "tracked":..., ...}; t_s is the play head.
  std::string frame_json(double t_s) const;

  bool has_arm() const;
  /// The robot-base positions of the base, the six joint frames and the flange (8 points) and the TCP,
  /// as the page draws the arm; empty without an arm status.
  std::vector<Vec3> arm_points() const;
  /// The tracked part in the robot base, when the tracker has one.
  std::optional<Transform> tracked_X_RW() const;
  /// The simulator's parts (id, pose), when its truth is on the bus.
  std::map<int, Transform> truth_parts() const;
  std::int64_t taken() const;
  /// Refusals by reason ("Unauthenticated", "malformed arm_status_t: ...", ...).
  const std::map<std::string, std::int64_t>& refused() const;
  std::int64_t newest_utime() const;  ///< the newest utime of what the scene holds, 0 when empty

 private:
  bool take_one(const std::string& channel, const void* data, int size, std::int64_t stamp_us);
  struct Impl;
  std::unique_ptr<Impl> d_;
};

}  // namespace vgrip::view
