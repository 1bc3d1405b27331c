// Hand-eye calibration of a whole rig from a dataset: target poses by PnP, a closed-form hand-eye
// per camera, the target pose in the cell, and the measures a user judges a calibration by.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "vgrip/calib/dataset.hpp"
#include "vgrip/calib/hand_eye.hpp"

namespace vgrip {

/// A calibration of every camera of a rig. Eye-in-hand: X_hand[c] = X_FC, X_target = X_RT.
/// Eye-to-hand: X_hand[c] = X_RC, X_target = X_FT.
struct RigCalibration {
  std::map<std::string, Transform> X_hand;
  Transform X_target = Transform::Identity();
  bool eye_to_hand = false;
  std::string method;
};

/// X_CT for each station where the camera saw the target (planar PnP, LM-refined), nullopt elsewhere.
std::vector<std::optional<Transform>> target_poses(const CalibDataset& d, const std::string& camera);

/// A board with cols + rows even looks the same turned 180 deg about its centre, so a detector may number
/// its corners from either end. This puts the views listed in `turnable` (per station, camera names) in
/// the order the robot agrees with: in a camera's views the rotation between two stations must equal the
/// flange's (AX = XB, eye-in-hand and eye-to-hand alike), and where a camera shares a station with one
/// already aligned the pair's relative rotation is the smaller of the two orders'. A camera's first view
/// that meets neither sets its order. Returns how many views it turned (their corners reversed).
int align_board_turns(CalibDataset& d, const std::vector<std::set<std::string>>& turnable);

/// How the closed forms get each station's target pose: each camera's own PnP, or, for a stereo pair
/// (cameras C1 and C2), one bundle over all stations of the board's pose in C1 and the pair's X_C1C2.
/// The pair's baseline fixes the board's tilt better than one 2160 px camera's perspective does (at 450 mm
/// and 220 mm of baseline the per-station rotation error halves: median 0.17 -> 0.08 deg, p95 0.47 -> 0.19).
enum class TargetPoses { Mono, Stereo };

struct StationPoses {
  std::map<std::string, std::vector<std::optional<Transform>>> X_CT;  ///< per camera, per station (nullopt: not seen)
  std::optional<Transform> X_C1C2;  ///< the pair, when the stereo bundle ran (C1 and C2 both at 3 stations or more)
};
/// Stereo falls back to Mono where the pair saw the target together at fewer than 3 stations.
StationPoses station_target_poses(const CalibDataset& d, TargetPoses mode);

/// Checks a dataset before solving; returns "" when usable, else what is wrong and where
/// (fewer than 3 stations, a camera with fewer than 3 views, no two non-parallel rotation axes).
std::string check_dataset(const CalibDataset& d);

struct ClosedFormRig {
  RigCalibration calib;
  std::map<std::string, HandEyeResult> per_camera;
  CalibStatus status = CalibStatus::NotRun;
  std::string message;  ///< why not, when !ok()
  bool ok() const { return status == CalibStatus::Ok; }
};

/// A closed-form hand-eye for every camera, and the target pose as the chordal mean over all views.
ClosedFormRig calibrate_closed_form(const CalibDataset& d, HandEyeMethod method, bool eye_to_hand = false,
                                    TargetPoses poses = TargetPoses::Stereo);

/// The robot chain G_k of a station: X_RF (eye-in-hand) or X_FR (eye-to-hand), so G_k X_hand X_CT = X_target.
Transform robot_chain(const Transform& X_RF, bool eye_to_hand);

/// The target pose in the cell implied by a calibration: chordal mean over all views of G_k X_hand X_CT_k.
Transform estimate_target(const CalibDataset& d, const RigCalibration& c);

/// RMS reprojection error (px) of the target corners through a calibration, for one camera.
double reprojection_rms(const CalibDataset& d, const RigCalibration& c, const std::string& camera);

/// How still the target stays: corners triangulated by the stereo pair C1-C2 at each station, mapped
/// to the frame the target is fixed in (robot base eye-in-hand, flange eye-to-hand), against their mean.
struct Repeatability {
  int stations = 0, points = 0;
  double rms_mm = 0;             ///< RMS distance of each station's point to the point's mean
  double max_mm = 0;             ///< largest such distance
  double max_vs_first_mm = 0;    ///< largest per-coordinate deviation from the first station (the chapter's measure)
};
std::optional<Repeatability> stereo_repeatability(const CalibDataset& d, const RigCalibration& c);

/// Mono measure for one-camera datasets: the target pose in the cell from each station
/// (G_k X_hand X_CT_k) against their mean, RMS of translation (mm) and rotation (deg).
struct TargetScatter {
  double rms_mm = 0, rms_deg = 0;
};
TargetScatter target_scatter(const CalibDataset& d, const RigCalibration& c, const std::string& camera);

}  // namespace vgrip
