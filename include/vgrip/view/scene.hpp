// The cell's state as the viewer shows it. Every message is opened (BusAuth), checked and decoded as a
// node would (the cell's description too, cell_t); the newest of each kind is kept, with the time it was taken (the log's event time, or the
// viewer's clock live), and one frame of the scene is a JSON text for the page.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/channels.hpp"
#include "vgrip/view/cell_view.hpp"

namespace vgrip::view {

class Scene {
 public:
  Scene(CellView cell, msgs::BusAuth auth, msgs::Channels channels = {});
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;

  /// One message as it came off the bus or out of a log. Channels the viewer does not draw (the arm
  /// commands) are ignored, and stereo pairs after the first of each 0.1 s are not even decoded; a message that does not open, check or decode is refused and counted
  /// by reason. `stamp_us`: when it was received (forget_before's clock). Returns true when it changed the scene.
  bool take(const std::string& channel, const void* data, int size, std::int64_t stamp_us);
  /// Forgets every message (a seek starts from here).
  void clear();
  /// Forgets what was taken before stamp_us (so a scene played to t equals one rebuilt from a window before t).
  void forget_before(std::int64_t stamp_us);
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
  struct Impl;
  std::unique_ptr<Impl> d_;
};

}  // namespace vgrip::view
