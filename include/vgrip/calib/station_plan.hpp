// Where to put the cameras for a hand-eye calibration: a fixed set of views inside the allowed tilt,
// roll and distance, each showing every camera the board's corners with half a square to spare, as
// robot poses to send the arm to. In `vgrip bench calib` the plan calibrates as well as views drawn at
// random inside the same limits; what it adds is that every view is known to work before the robot moves.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "vgrip/calib/dataset.hpp"

namespace vgrip {

/// Board pose in a camera that looks at the board's centre from `distance` (m) in front of it (on its
/// -z side: the board's z points into it, as for OpenCV's detectors), its axis `tilt` (rad) off the
/// board's normal towards `azimuth` (rad, about the normal from the board's x axis), rolled by `roll`
/// (rad) about its own axis from where the board's rows run level across the image, corner 0 top left.
/// Throws std::invalid_argument for a tilt of 80 deg or more, or a distance <= 0.
Transform board_view(const ChessboardTarget& target, double tilt, double azimuth, double roll, double distance);

struct StationPlanOptions {
  int stations = 15;
  double distance = 0.45;      ///< camera 1 to the board's centre, m
  double depth_spread = 0.08;  ///< the distance varies by +- this fraction
  double max_tilt_deg = 30;    ///< camera axis off the board's normal
  double max_roll_deg = 35;    ///< about the camera axis
};

/// Board poses in camera 1 (X_C1T), one per station: camera 1 on the cone of max tilt about the board's
/// normal, azimuths a golden angle apart, roll cycling -max, 0, +max and distance cycling over
/// +-depth_spread (periods 3 and 5, so every roll meets every depth). A view where some camera does not
/// see the inner corners and half of each outer square beyond them, 2 px inside its image, is
/// pulled in: its tilt and roll (and a near view's offset from `distance`) shrink by 3 % until it does.
/// `X_C1C` holds each camera's pose in camera 1 (C1 itself: identity).
/// Throws std::invalid_argument on bad options, std::runtime_error naming the station and camera when
/// no view of it sees the whole board.
std::vector<Transform> plan_board_views(const ChessboardTarget& target, const std::map<std::string, PinholeCamera>& cameras,
                                        const std::map<std::string, Transform>& X_C1C, const StationPlanOptions& opt);

/// The plan as robot poses, X_RF per station. Eye-in-hand: `hand` holds each camera's X_FC and `board`
/// is X_RT; the flange carries camera 1 to each view of the fixed board. Eye-to-hand: `hand` holds X_RC
/// and `board` is X_FT; the flange carries the board to each view of the fixed camera 1.
std::vector<Transform> plan_stations(const ChessboardTarget& target, const std::map<std::string, PinholeCamera>& cameras,
                                     const std::map<std::string, Transform>& hand, const Transform& board, bool eye_to_hand,
                                     const StationPlanOptions& opt);

/// Views for calibrating one camera's intrinsics: what a lens's distortion and principal point need is
/// the board near the image's corners and edges, and tilted about both of its axes (a frontal board
/// confounds the focal length with the distance).
struct IntrinsicsPlanOptions {
  int views = 15;
  double max_tilt_deg = 45;  ///< about the board's x, then its y, then -x, -y, in turn
  double fill = 0.5;         ///< the board's width (with its border square) as a fraction of the image's, at its distance
};
/// Board poses X_CT: the first view frontal at the image centre, then the centre and the image's four
/// corners and four edge midpoints (inset a fifth of the image) in turn, tilted as above and rolled
/// -15, 0, +15 deg. A view where the board with half a square around it leaves the image (2 px inside)
/// is pulled in: its tilt and its offset from the centre shrink by 3 % until it fits. Throws
/// std::invalid_argument on bad options, std::runtime_error naming the view that never fits.
std::vector<Transform> plan_intrinsic_views(const ChessboardTarget& target, const PinholeCamera& camera,
                                            const IntrinsicsPlanOptions& opt);

/// The same as robot poses X_RF for the camera with hand-eye frame `hand` (X_FC; eye-to-hand X_RC) and
/// the board at `board` (X_RT; eye-to-hand X_FT).
std::vector<Transform> plan_intrinsic_stations(const ChessboardTarget& target, const PinholeCamera& camera, const Transform& hand,
                                               const Transform& board, bool eye_to_hand, const IntrinsicsPlanOptions& opt);

}  // namespace vgrip
