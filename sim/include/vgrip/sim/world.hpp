// The simulated cell: a Bullet (double precision) world with the 6-DOF arm as a btMultiBody driven
// by joint motors, a conveyor belt that carries parts by friction, box parts, and a parallel-jaw
// gripper that holds a part with a constraint once it closes on it. No Bullet type leaks out.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "vgrip/robot/arm_model.hpp"
#include "vgrip/vision/part_model.hpp"

namespace vgrip::sim {

struct BeltConfig {
  Vec3 centre = Vec3(1.6, 0.0, 0.45);    ///< centre of the belt's top surface, robot base frame
  Vec3 direction = Vec3(0.0, 1.0, 0.0);  ///< motion direction (horizontal)
  double length = 4.0, width = 0.6;
  double speed = 0.2;                    ///< m/s, may change during a run
};

struct WorldConfig {
  ArmGeometry geometry;
  JointLimits limits = JointLimits::kr60_3();
  Joints q_initial = ArmModel::home();
  double dt = 0.001;                 ///< physics step, s
  double max_joint_torque = 2.0e5;   ///< N m: a stiff position-controlled servo
  BeltConfig belt;
  bool with_belt = true;
  /// TCP of the gripper in the flange frame (between the jaws' fingertips).
  Transform X_FG = Transform(Eigen::Translation3d(0, 0, 0.20));
  double jaw_max_opening = 0.15;     ///< m
  double jaw_speed = 0.4;            ///< m/s: how fast the opening closes or opens (each jaw at half of it)
};

/// A touch of the gripper body (its palm and open fingers) on something it must not touch.
struct GripperContact {
  std::string with;    ///< "belt", "floor" or "part<id>"
  double depth_m = 0;  ///< penetration depth
};

struct PartSpec {
  Vec3 size = kCellPartSize;  ///< box edges along the part frame's x, y, z, metres
  double mass = 1.0;
  double friction = 0.8;
  /// Held where it is put by a fixture (a rack slot, a pallet nest: still, tilted as placed, whatever
  /// gravity says) until the jaws close on it; then it is a free body in the gripper.
  bool fixtured = false;
};

class World {
 public:
  explicit World(const WorldConfig& cfg);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// One physics step of cfg.dt (motors track the last joint targets).
  void step();
  double time() const;
  const WorldConfig& config() const;

  Joints joint_positions() const;
  Joints joint_velocities() const;
  /// Flange pose from the simulated links (not from the kinematic model).
  Transform X_RF() const;
  /// Joint targets the motors servo to (position and velocity feed-forward), clamped to the limits.
  void set_joint_targets(const Joints& q, const Joints& qd);
  /// Puts the arm at q at rest (teleport): scenario set-up and tests only.
  void reset_joints(const Joints& q);

  /// Adds a box part at X_RW (its centre); returns its id.
  int add_part(const PartSpec& spec, const Transform& X_RW);
  int part_count() const;  ///< every part ever added, retired ones included (ids stay valid)
  /// Takes a part out of the simulation for good (its body removed and freed): a part that has left the
  /// cell (put down beside the robot, fallen off the belt's end). Its last pose stays readable; it is not
  /// stepped, touched, held or drawn again. Throws std::invalid_argument for a held part or a bad id.
  void retire_part(int id);
  bool part_retired(int id) const;
  Transform part_pose(int id) const;
  Vec3 part_velocity(int id) const;
  /// The part whose centre is nearest p_R, -1 without parts.
  int nearest_part(const Vec3& p_R) const;
  void set_belt_speed(double mps);
  double belt_speed() const;
  /// How far the belt's surface has moved since the start, metres (what its encoder counts).
  double belt_travel() const;

  /// Starts closing the jaws (nothing while they close or are closed). They close at jaw_speed until a
  /// finger reaches a part whose centre lies between them (within 3 cm of the TCP across the jaws and
  /// along the tool axis) and whose width along the jaw axis fits the opening; that part is then held by a
  /// fixed constraint where it was touched (not pushed to the middle). Otherwise they shut on nothing.
  void close_gripper();
  /// Lets go of the held part at once and starts opening the jaws (nothing while they open or are open).
  void open_gripper();
  double jaw_opening() const;  ///< m, between the fingers now
  bool jaws_closed() const;    ///< done closing: on a part, or shut on nothing
  bool jaws_open() const;      ///< done opening
  int held_part() const;
  /// Where the gripper body touches the belt, the floor or a part other than the one it holds, now (a
  /// collision check only: the gripper body exerts no force). The palm spans the flange to 6 cm above the
  /// TCP, the 2 cm fingers stand at the jaw opening along the jaw axis (x) down to 2 cm past the TCP.
  /// The part just released, while the jaws open off it, counts only deeper than 0.5 mm (the release).
  std::vector<GripperContact> gripper_contacts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vgrip::sim
