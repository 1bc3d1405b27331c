// Closed-form hand-eye calibration AX = XB (chapter section 4, eq. 17-18): Tsai-Lenz, Park-Martin
// and Daniilidis, over all station pairs. Eye-in-hand gives X_FC; eye-to-hand gives X_RC.
#pragma once

#include <string>
#include <vector>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

enum class HandEyeMethod { Tsai, Park, Daniilidis };

/// Why a calibration step gave no result: the one shape of an expected failure (status, ok(), message).
enum class CalibStatus {
  NotRun,            ///< nothing computed yet
  Ok,
  InsufficientData,  ///< too few stations or views, no corners
  InvalidInput,      ///< a pose that is not finite or not rigid
  Degenerate,        ///< motions about fewer than two non-parallel axes
  InvalidOptions,    ///< options the method cannot run with
  SolverFailed,      ///< the solver gave no (finite) solution
};
const char* to_string(CalibStatus s);
const char* to_string(HandEyeMethod m);
/// "tsai", "park", "daniilidis"; throws std::invalid_argument otherwise.
HandEyeMethod hand_eye_method_from_string(const std::string& s);

/// One station: the robot's flange pose and the target seen by the camera.
struct HandEyeStation {
  Transform X_RF;  ///< flange in robot base (from the controller)
  Transform X_CT;  ///< target in camera (from PnP on the target's corners)
};

struct HandEyeResult {
  CalibStatus status = CalibStatus::NotRun;
  std::string message;  ///< why not, when !ok()
  bool ok() const { return status == CalibStatus::Ok; }
  Transform X;          ///< X_FC (eye-in-hand) or X_RC (eye-to-hand)
  double rot_residual_deg = 0;   ///< RMS over pairs of the rotation error of A X vs X B
  double trans_residual_mm = 0;  ///< RMS over pairs of the translation error of A X vs X B
};

struct HandEyeOptions {
  bool eye_to_hand = false;           ///< camera fixed in the cell, target on the flange
  double min_pair_rotation_deg = 2.0; ///< pairs rotating less carry no rotation information and are skipped
};

/// Solves with every pair (i, j), i < j, whose relative rotation exceeds the minimum. Refuses fewer
/// than 3 stations, non-finite poses, and motions whose rotation axes are all parallel.
HandEyeResult solve_hand_eye(const std::vector<HandEyeStation>& stations, HandEyeMethod method,
                             const HandEyeOptions& opt = {});

/// Which rotation axes the station pairs excite: the eigen-decomposition of the scatter of the
/// pairs' rotation vectors. A small eigenvalue means rotations about that axis are missing.
struct StationDiversity {
  int stations = 0, pairs_used = 0;
  Vec3 axis_strength_deg = Vec3::Zero();  ///< RMS rotation (deg) along each principal axis, ascending
  Mat3 axes = Mat3::Identity();           ///< columns: the principal axes, in the flange frame
  bool adequate = false;                  ///< the two strongest axes exceed the threshold
  std::string advice;                     ///< what to add, in words
};
StationDiversity station_diversity(const std::vector<Transform>& X_RF, double min_axis_deg = 10.0);

}  // namespace vgrip
