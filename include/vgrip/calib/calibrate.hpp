// The whole hand-eye calibration of a rig as `vgrip calibrate hand-eye` runs it: the closed forms, the
// best of them refined, and the refinement kept only where evidence it did not fit says it is better.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vgrip/calib/refine.hpp"
#include "vgrip/calib/rig_calibration.hpp"

namespace vgrip {

enum class Refinement { None, Lsq, Ga };

/// What a calibration is judged by, from data it did not fit to: leave-one-station-out reprojection
/// (each station's corners predicted through its recorded robot pose by the calibration made without
/// it) and how still the target stays in the cell (target scatter, RMS over the cameras).
struct HeldOutEvidence {
  double loso_rms_px = 0;
  int stations = 0;  ///< stations predicted (a station whose calibration without it fails is skipped)
  double scatter_mm = 0, scatter_deg = 0;
};

/// `calibrate` makes a calibration from a dataset (nullopt where it cannot); `full` is its result on all of d.
HeldOutEvidence held_out_evidence(const CalibDataset& d, const RigCalibration& full,
                                  const std::function<std::optional<RigCalibration>(const CalibDataset&)>& calibrate);

struct RigOptions {
  std::vector<HandEyeMethod> methods = {HandEyeMethod::Tsai, HandEyeMethod::Park, HandEyeMethod::Daniilidis};
  bool eye_to_hand = false;
  TargetPoses poses = TargetPoses::Stereo;
  Refinement refine = Refinement::Lsq;
  LsqOptions lsq;
  GaOptions ga;
  /// Judge the refinement on held-out evidence and keep the closed form where it is worse: held-out
  /// reprojection more than `worse_loso` times the closed form's, or target scatter (mm or deg) more
  /// than `worse_scatter` times. The scatter's margin is wide: each view's own board pose noise
  /// dominates it (on 8 synthetic stations a refinement 40 % better held out scattered 5 % more in deg),
  /// so it catches a gross failure (3.9x on the Franka set with the robot trusted), not a fine one.
  bool check = true;
  double worse_loso = 1.02, worse_scatter = 1.25;
  std::function<void(const std::string&)> progress;  ///< one line per step of the check
};

struct RigResult {
  CalibStatus status = CalibStatus::NotRun;
  std::string message;
  bool ok() const { return status == CalibStatus::Ok; }
  std::map<HandEyeMethod, ClosedFormRig> closed_forms;
  std::map<HandEyeMethod, double> reprojection_px;  ///< each closed form's RMS reprojection, mean over the cameras
  HandEyeMethod best_method = HandEyeMethod::Tsai;  ///< the closed form with the lowest reprojection error
  std::optional<LsqResult> lsq;
  std::optional<GaResult> ga;
  std::optional<HeldOutEvidence> closed_evidence, refined_evidence;  ///< with check and a refinement
  bool refinement_kept = false;
  std::string verdict;   ///< one line: what was kept and why
  RigCalibration calib;  ///< the answer
};

RigResult calibrate_rig(const CalibDataset& d, const RigOptions& o = {});

/// The dataset without station k.
CalibDataset without_station(const CalibDataset& d, std::size_t k);

}  // namespace vgrip
