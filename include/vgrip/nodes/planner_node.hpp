// The planner as an LCM node (section 3.2): features from the tracker feed a predictor in the robot
// base; on every arm status (the robot's sample) it extrapolates the part to the moment the command
// acts, recomputes eq. (15a) or (15b), and steers the gripper. One state machine (PlannerNode::State):
// to Look (PTP) -> SEARCH -> TRACK the moving before-grip pose Gb -> GRIP (Gb to Ga as a smooth line
// relative to the moving part, blind) -> close the jaws -> LIFT -> PLACE (PTP, open) -> back to Look
// (jaws shut on nothing: RETREAT back out along the approach, opening them); HOLD on a watchdog. Every transition goes through enter(); every threshold is a named field of
// PlannerNodeConfig. Time is message time: steps are integer differences of message utimes.
#pragma once

#include <chrono>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/cell.hpp"
#include "vgrip/msgs/channels.hpp"
#include "vgrip/runtime/health.hpp"
#include "vgrip/runtime/inbox_fwd.hpp"
#include "vgrip/runtime/inbox_config.hpp"
#include "vgrip/nodes/taught_cell.hpp"
#include "vgrip/robot/arm_command.hpp"
#include "vgrip/robot/envelope.hpp"
#include "vgrip/track/belt_track.hpp"
#include "vgrip/track/pose_filter.hpp"

namespace vgrip::nodes {

enum class GripMethod { Exterior15a, Relative15b };
const char* to_string(GripMethod m);
/// "15a" or "15b"; throws std::invalid_argument on anything else.
GripMethod grip_method_from_string(const std::string& s);

struct PlannerNodeConfig {
  TaughtCell taught;
  GripMethod method = GripMethod::Exterior15a;
  ArmGeometry geometry;
  JointLimits limits = JointLimits::kr60_3();
  Joints q_place = Joints::Zero();      ///< where gripped parts are put down (joint target)
  msgs::Channels channels;
  msgs::BusAuth auth;                   ///< the cell's key: seals what it sends, checks what it takes (default insecure)
  runtime::InboxConfig inbox;           ///< how its inputs are ordered (runtime/order.hpp)

  bool predict = true;                  ///< false: use the newest measurement as it is (horizon 0, no feed-forward)
  /// Predict this far past the arm status a command answers: the command's transport delay to the arm
  /// (0 in lockstep). The arm moves the target on with the command's twist from then, so no extra sample
  /// is added; the horizon sent is this plus the age of the features (exposure to status).
  double lookahead_s = 0.0;
  PoseFilterConfig pose_filter = belt_pose_filter();    ///< (15a) and the feed-forward of both methods
  /// The conveyor's encoder (conveyor_t), where the cell has one: the part's motion is then the belt's
  /// measured motion plus a slowly varying residual from vision (its pose on the belt, in a second
  /// PoseFilter), so a belt that speeds up, slows or stops during the blind approach is followed. Without
  /// encoder messages, or while they are refused or silent, the vision-only predictor serves (said in the
  /// log and in health). false: the encoder is ignored.
  bool use_encoder = true;
  BeltTrackConfig belt;
  /// With the encoder, the part's motion on the belt that vision measured (slip, a push, a turn) is carried
  /// on at most this far past the newest measurement, then the part rides with the belt as last seen. Its
  /// velocity on the belt is estimated to some 0.2 mm/s; carried through a blind approach of over a second
  /// that put the jaws 0.3 mm off along the belt (measured at 0.25 m/s), for parts that do not move on it.
  double max_residual_extrapolation_s = 0.1;
  /// Parts that lie flat on a plane (a belt): its unit normal in R. Each measured pose of the part then keeps
  /// only the plane's motions from the taught part's (planar_motion, grip/grip.hpp): the slide along it and
  /// the turn about the normal; height, roll and pitch stay as taught, and the grip point (the taught Ga)
  /// goes where vision puts it on the plane. A measurement further off the plane than off_plane_m or
  /// off_plane_rad (a part tipped over, lying on another) is refused and said. nullopt: the full 6-DOF pose
  /// from vision (a rack, a bin).
  std::optional<Vec3> rest_normal_R;
  double off_plane_m = 0.005, off_plane_rad = 0.05;
  /// What a viewer needs of the cell and the bus carries nowhere else (cameras, part size, belt):
  /// published as cell_t on VGRIP_CELL with every health message (once a second), the arm's dimensions
  /// (geometry), the tool frame and the taught grip on the part filled in by the planner. nullopt: none sent.
  std::optional<msgs::CellDescription> cell;
  PointFilterConfig point_filter = belt_point_filter();  ///< (15b): one per taught feature
  /// Predictors tuned for parts carried by a belt: steady motion, long memory (a speed change is still
  /// followed: after max_gated rejections in a row the filter takes the new motion).
  static PoseFilterConfig belt_pose_filter();
  static PointFilterConfig belt_point_filter();

  // Watchdog and acquisition.
  double max_feature_age_s = 0.15;      ///< TRACK: features older than this (message time) hold the arm
  /// While the arm follows the part (TRACK, GRIP): features this much newer than the last arm
  /// status mean the arm's status stopped coming (link or driver down): the arm is told to stop and held.
  double max_status_age_s = 0.1;
  Envelope envelope;                    ///< nothing outside it is sent (the arm side checks the same)
  double max_blind_s = 2.5;             ///< GRIP: the final approach may run on prediction alone this long
  double min_quality = 0.2;             ///< features_t.quality below this count as no measurement
  int acquire_samples = 2;              ///< good poses in a row before SEARCH becomes TRACK
  int resume_samples = 2;               ///< good poses in a row before HOLD resumes TRACK
  double min_track_s = 0.8;             ///< track at least this long (the predictor's velocity settles) before GRIP
  double give_up_s = 2.0;               ///< held this long while the tracker runs but sees no part: back to Look
  double tracker_alive_s = 0.2;         ///< HOLD: the tracker counts as running if it published within this
  double max_track_fraction = 0.9;      ///< a part faster than this fraction of the TRACK limits is given up
  /// Identical parts side by side (features_t.track_id): the planner keeps to the instance it took. When
  /// that track has been silent this long and another begins within rebind_m of where the part is
  /// predicted, it is the same part under a new name (the tracker lost it for longer than it bridges, or
  /// restarted). Parts side by side are more than twice rebind_m apart.
  double rebind_after_s = 0.05;
  /// SEARCH among several instances: the one nearest the taught part this long ahead (each moved on by its
  /// own last motion) is taken, so that a part coming into the view is preferred to one leaving it.
  double acquire_lead_s = 0.5;
  /// SEARCH among the tracker's instances: a moving part first seen this far past the taught part along its
  /// motion is let pass (the next one is taken): the arm, setting off after it, would lose it from the view.
  /// The demo's cameras see some 5 cm either side of the taught part; parts taken 4.9 cm past it were lost
  /// (0.25 m/s, parts 0.15 m apart).
  double acquire_past_m = 0.03;
  double rebind_m = 0.03;

  // Motion.
  LinLimits track{1.5, 6.0, 2.5, 10.0}; ///< TRACK speed limits sent to the arm
  double align_rad_s = 1.5;             ///< rate at which the grip's turn about the part's axis is taken up
  /// GRIP may start with some of that turn left, as much as align_rad_s takes up in this fraction of the
  /// approach (the jaws still well above the part; the cameras, blind from GRIP on, need not keep it in
  /// view): a fast belt leaves no time to turn first. 0: the turn is done in TRACK.
  double turn_in_grip_fraction = 0.5;
  double grip_speed_mps = 0.5;          ///< peak speed of the Gb -> Ga motion relative to the part
  double min_grip_s = 0.3;              ///< the Gb -> Ga motion takes at least this long
  double at_gb_m = 0.003, at_gb_rad = 0.01;  ///< within this of Gb for settle_samples samples: GRIP may start
  int settle_samples = 10;
  double close_tolerance_m = 0.0015;    ///< at Ga within this: close the jaws (or after close_timeout_s)
  double close_timeout_s = 0.3;
  double jaws_settle_s = 0.05;          ///< after the CLOSE, the jaws' report is read no sooner than this
  double jaws_timeout_s = 1.0;          ///< the arm reports the jaws shut within this after the CLOSE, or the grasp failed
  double lift_m = 0.15;
  /// LIFT goes on with the part's motion at closing as it rises, until the TCP is lift_clear_m higher (the
  /// jaws above the parts on the belt) or the arm would leave the envelope or its reach: the parts behind it
  /// keep their distance from the jaws (stopped over the belt, the jaws are in their way).
  bool lift_with_belt = true;
  double lift_clear_m = 0.07;
  double lift_follow_max_m = 0.1;       ///< LIFT follows the belt this far at most
  double lift_timeout_s = 2.0;          ///< LIFT not at its target after this long: stop, then to place
  double lift_reached_m = 0.005;        ///< LIFT ends with the TCP within this of the lift target
  /// (Re)started, or a part given up, with the TCP this far past the taught Gb along the approach (where
  /// parts pass): RETREAT back to Gb's plane along the approach before anything else.
  double work_zone_margin_m = 0.01;
  /// RETREAT not at its target after this long (refused: out of reach, outside the envelope): stop, then
  /// the PTP to Look as from anywhere else.
  double retreat_timeout_s = 3.0;
  double ptp_speed_fraction = 0.6;
  double ptp_done_rad = 2e-3;           ///< a PTP is done when the arm holds with every joint within this of its target
  double release_s = 0.2;               ///< jaws open this long before leaving the place position
  double feed_forward_dt_s = 0.01;      ///< finite-difference step of the target twist fed forward to the arm
  std::int64_t resend_us = 20000;       ///< a one-shot command (PTP, STOP, HOLD) not reported after this goes again
  std::int64_t grip_status_period_us = 20000;  ///< grip_status_t every this (50 Hz)
  std::int64_t health_period_us = 1000000;     ///< health_t every this
};

/// One grasp as the planner saw it, for reports.
struct GraspEvent {
  std::int64_t utime = 0;          ///< when the close command was sent
  Transform X_RG_target;           ///< where the planner believed Ga was
  Transform X_RG_measured;         ///< the TCP from arm status at that moment
  Transform X_WGa;                 ///< the grip used, in the part frame (symmetry included)
  double turn_rad = 0;             ///< the symmetric turn about the part's z it includes
  double horizon_s = 0;            ///< of the command that closed
  double blind_s = 0;              ///< age of the newest features at closing
  bool held = false;               ///< the arm reported holding a part afterwards
};

class PlannerNode {
 public:
  /// The phase published in grip_status_t (PHASE_*): what a person watching the cell sees.
  enum class Phase { Search, Track, Grip, Lift, Place, Hold };
  /// The state machine. Each state has one handler of the arm status (the robot's sample).
  enum class State {
    LookStart,     ///< (re)started or done with a part: decide how to get to Look (out of the work zone first)
    LookStopping,  ///< STOP sent (the arm moved): wait for it to rest, then PTP to Look
    LookMoving,    ///< PTP to Look sent: wait for it to end
    Search,        ///< at Look: wait for acquire_samples good poses in a row
    Track,         ///< follow the moving Gb until settled at it for min_track_s
    Grip,          ///< Gb -> Ga relative to the moving part, blind; CLOSE at Ga
    Closing,       ///< CLOSE repeated until the arm reports the jaws shut; held a part or not
    Retreat,       ///< back out along the approach opening the jaws (they shut on nothing, or a start in the work zone)
    Lift,          ///< the TCP straight up by lift_m
    LiftStopping,  ///< STOP sent at the lift's end (or a part was in the jaws at start): wait, then PTP to place
    ToPlace,       ///< PTP to the place position
    Release,       ///< OPEN repeated until the jaws report open, then release_s
    Hold,          ///< stopped by a watchdog or a refusal: resume on fresh poses, or give up
  };
  static Phase phase_of(State s);

  PlannerNode(lcm::LCM& lcm, const PlannerNodeConfig& cfg);
  ~PlannerNode();
  Phase phase() const { return phase_of(state_); }
  State state() const { return state_; }
  const runtime::Health& health() const { return health_; }
  const std::vector<GraspEvent>& grasps() const { return grasps_; }
  /// Exposure-to-command compute per used features_t: tracker processing + planner, ms (wall clock).
  const std::vector<double>& latency_ms() const { return latency_ms_; }
  /// The predictor's pose of the part in R at t (seconds of message time), if it tracks one.
  std::optional<Transform> predicted_X_RW(double t) const;
  /// The part's origin predicted at t + k * dt, k = 1..n (grip_status_t's path): with the encoder, the belt
  /// carried on at its speed over the last half second plus the residual from vision; else the predictor alone. Empty
  /// without a measurement or with the predictor off; shorter where the predictor stops answering.
  std::vector<Vec3> predicted_path(double t, double dt, int n) const;
  /// Commands refused before sending (out of reach, joint limits) and watchdog holds.
  int refused() const { return refused_; }
  int watchdog_holds() const { return watchdog_holds_; }
  /// Measurements refused as off the rest plane (rest_normal_R).
  int off_plane() const { return off_plane_; }
  /// One-shot commands (PTP, STOP, HOLD) sent again because the arm had not reported them.
  int resent() const { return resent_; }
  const std::string& last_message() const { return message_; }
  /// The tracker's instance followed (features_t.track_id; 0: none, or a tracker that names none).
  int track_id() const { return track_; }
  /// The newest TRACK target sent (TCP in R).
  const Transform& last_target() const { return last_target_; }

 private:
  /// One sample of following the part (TRACK, GRIP, Closing): the command to send and how far off it the TCP is.
  struct Follow {
    ArmCommand command;
    Transform X_RGp;          ///< the TCP now
    double pos_err_m = 0, rot_err_rad = 0;
    double grip_t_s = 0;      ///< time into the Gb -> Ga motion (0 in TRACK)
    std::int64_t utime = 0;   ///< the instant the command is for and stamped with
    std::int64_t age_us = 0;  ///< of the newest features at that instant
    bool from_pose = false;   ///< (15b) Gb from the part's pose: too few features yet (TRACK does not settle on it)
    std::chrono::steady_clock::time_point t0;  ///< when the sample's computing began (latency, wall clock)
  };
  void on_features(const features_t& m);
  /// SEARCH among identical parts: the tracker's instances gathered pair by pair, one taken (track_) once
  /// seen acquire_samples times, its features then measured.
  void choose_instance(const features_t& m, bool good, std::chrono::steady_clock::time_point t0);
  /// The measured part in the robot base: the flange at the exposure, camera 1 on it, the part in camera 1.
  Transform part_in_base(const features_t& m) const;
  /// The part's pose X_RW kept to the rest plane's motions from the taught part (unchanged without
  /// rest_normal_R); *off says how far off the plane X_RW was.
  Transform on_rest_plane(const Transform& X_RW, PlanarMotion* off = nullptr) const;
  /// A good measurement of the part followed: into the predictors.
  void measure(const features_t& m, std::chrono::steady_clock::time_point t0);
  void on_status(const arm_status_t& m);
  void on_conveyor(const conveyor_t& m);
  /// The part's filtered pose in R at t (no earlier than the last measurement): carried by the belt's
  /// encoder while it is in use, else the vision-only predictor's.
  std::optional<Transform> filtered_X_RW(double t) const;
  /// The part's pose on the belt at t (no earlier than its last measurement), its own motion on the belt
  /// carried on for max_residual_extrapolation_s at most.
  std::optional<Transform> on_belt_X_BW(double t) const;
  /// Whether the encoder serves the prediction now (checked on each arm status; its changes are said).
  void update_belt_use(double t);
  // The state handlers, one per State.
  void look_start(const arm_status_t& m);
  void look_stopping(const arm_status_t& m);
  void look_moving(const arm_status_t& m);
  void search(const arm_status_t& m);
  void track(const arm_status_t& m);
  void grip(const arm_status_t& m);
  void closing(const arm_status_t& m);
  void retreat(const arm_status_t& m);
  void lift(const arm_status_t& m);
  void lift_stopping(const arm_status_t& m);
  void to_place(const arm_status_t& m);
  void release(const arm_status_t& m);
  void hold(const arm_status_t& m);

  void enter(State s, const std::string& why = "");
  void send(ArmCommand c, std::int8_t gripper = 0);
  void send_stop(std::int8_t gripper = 0);
  void send_ptp(const Joints& q);
  bool ptp_done(const arm_status_t& m, const Joints& target) const;
  bool at_rest(const arm_status_t& m) const;
  /// The method's Gb in R for the part predicted at t (the grip turned by the current alignment), and
  /// whether it could be computed. (15b) In SEARCH and TRACK, with fewer than three taught features
  /// seen by both cameras, the part's pose gives it (as eq. 15a does) and *from_pose says so.
  std::optional<Transform> before_grip(double t, const Transform& X_RF_now, bool* from_pose = nullptr) const;
  bool measurement_fresh(std::int64_t utime) const;
  /// The TRACK command of this sample; on a watchdog or a refusal it makes the transition itself and
  /// returns nothing.
  std::optional<Follow> follow(const arm_status_t& m);
  void send_follow(const Follow& f, std::int8_t gripper);
  /// LIFT's and RETREAT's move: a TRACK command to lift_target_ with this gripper command; whether the
  /// TCP is within lift_reached_m of it.
  bool track_to_lift_target(const arm_status_t& m, std::int8_t gripper);
  void resend_unacked(const arm_status_t& m);
  void watchdog_hold(const std::string& why);  ///< STOP sent, counted, HOLD entered
  void publish_status(const arm_status_t& m, double t);
  void start_part();
  void forget_part();

  lcm::LCM& lcm_;
  PlannerNodeConfig cfg_;
  TaughtGrip grip_;
  Transform X_WGb_;  ///< the taught before-grip in the part frame
  /// The part's axis of symmetry, in the part frame, that a symmetric grip turns about: its z, or on a rest
  /// plane the plane's normal as the taught part was seen (vision's tilt at teaching is not turned into the grip).
  Vec3 turn_axis_W_;
  ArmModel arm_;
  runtime::Health health_{"planner"};
  runtime::MessageClock clock_;
  std::unique_ptr<runtime::Inbox<features_t>> features_in_;
  std::unique_ptr<runtime::Inbox<arm_status_t>> status_in_;
  std::unique_ptr<runtime::Inbox<conveyor_t>> conveyor_in_;

  State state_ = State::LookStart;
  State from_ = State::LookStart;  ///< the state before state_
  PoseFilter pose_;
  BeltTrack belt_;
  PoseFilter pose_on_belt_;   ///< the part's pose in the belt's frame at its epoch's zero (R moved back by the travel)
  int pose_on_belt_epoch_ = 0;  ///< the belt epoch pose_on_belt_ was started in (0: none)
  bool using_belt_ = false;
  std::map<int, PointFilter> points_;
  /// (15b) The part's filtered pose when each point was last updated: a point the newest measurement
  /// missed is carried on from there (the pose filter predicts forward only, not back to the point's time).
  std::map<int, Transform> point_X_RW_;
  // The newest measurement in R (used as it is when predict = false).
  bool have_meas_ = false;
  double meas_t_ = 0;                 ///< its exposure, s (the predictors' time)
  std::int64_t meas_utime_ = 0;       ///< the same, us
  Transform meas_X_RW_ = Transform::Identity();
  std::map<int, Vec3> meas_p_R_;
  std::int64_t meas_seq_ = -1;
  double meas_compute_ms_ = 0;  // tracker + planner time for it, until the first command that uses it
  bool meas_latency_open_ = false;
  int good_in_row_ = 0;
  int track_ = 0;                  ///< the tracker's instance (features_t.track_id) of the part followed; 0: none yet
  std::map<int, std::vector<features_t>> candidates_;  ///< SEARCH: each instance's last good features, by track
  std::int64_t track_utime_ = 0;   ///< its newest pose's exposure
  std::int64_t state_utime_ = 0, track_start_utime_ = 0, grip_start_utime_ = 0;
  std::int64_t last_features_utime_ = INT64_MIN / 2, last_status_utime_ = INT64_MIN / 2;
  /// The grip's turn about the part's axis (phi_, towards phi_goal_ at align_rad_s), last advanced at
  /// turn_utime_ (none: the next sample starts from phi_).
  double phi_ = 0, phi_goal_ = 0, grip_T_ = 0;
  std::optional<std::int64_t> turn_utime_;
  int settled_ = 0;
  Transform lift_target_ = Transform::Identity();  ///< LIFT's and RETREAT's TCP target (LIFT's at lift_utime_)
  Vec3 lift_velocity_ = Vec3::Zero();              ///< LIFT: the target moves on at the part's velocity at closing
  std::int64_t lift_utime_ = 0;                    ///< LIFT: when the target was last moved on
  double lift_z0_ = 0;                             ///< LIFT: the TCP's height at closing
  Vec3 lift_start_ = Vec3::Zero();                 ///< LIFT: its first target (above the TCP at closing)
  std::optional<msgs::CellDescription> cell_;  ///< cfg.cell with the planner's own arm and grip
  std::int64_t cmd_seq_ = 0, grip_seq_ = 0, health_seq_ = 0, cell_seq_ = 0, last_health_utime_ = INT64_MIN,
               last_grip_status_utime_ = INT64_MIN;
  std::int64_t sent_seq_ = -1;  // seq of the last one-shot command (PTP, STOP, HOLD)
  double last_horizon_ = 0;
  Transform last_target_ = Transform::Identity();
  std::vector<GraspEvent> grasps_;
  std::vector<double> latency_ms_;
  int refused_ = 0, watchdog_holds_ = 0, resent_ = 0, off_plane_ = 0;
  std::unique_ptr<arm_command_t> unacked_;
  std::int64_t unacked_sent_utime_ = 0;
  std::string message_;
};

const char* to_string(PlannerNode::Phase p);
const char* to_string(PlannerNode::State s);


}  // namespace vgrip::nodes
