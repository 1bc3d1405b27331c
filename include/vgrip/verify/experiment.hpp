// The chapter's verification experiment (section 5, Fig. 11 and 12) on a synthetic cell with known
// truth: for each stereo baseline, calibrate the rig (a closed form, the chapter's GA on the first
// object position's data, vgrip's least squares), then measure an object's pose in the robot base from
// 3 stereo-triangulated features at vantage points around several object positions, and judge the
// pose's repeatability (the chapter's measure and ISO 9283 RP) and accuracy (ISO 9283 AP, against the
// truth the chapter could not see).
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "vgrip/calib/hand_eye.hpp"
#include "vgrip/geometry/transform.hpp"
#include "vgrip/pose/absolute_orientation.hpp"

namespace vgrip {

struct ExperimentOptions {
  std::vector<double> baselines{0.45, 0.33, 0.22};  ///< m, the chapter's Baselines 1, 2, 3
  int object_positions = 3;
  double feature_size = 0.12;        ///< m, the features' triangle (experiment_features_O); it must fit the
                                     ///< view of both cameras at the vantage points. With images a tag
                                     ///< (25 mm at 0.12) is centred on each feature
  int vantage_points = 10;
  double noise_px = 0.5;             ///< features from the camera model: pixel noise (sigma)
  bool images = false;               ///< features from rendered images through the tag detector instead, and
                                     ///< the calibration's corners from rendered chessboards through cv::findChessboardCornersSB
  double noise_gray = 2.0;           ///< images: grey-level noise (sigma)
  double focus = 0.40;               ///< m, where the cameras converge (the chapter focused at 400 mm)
  double min_distance = 0.25, max_distance = 0.60;  ///< camera 1 to the object, m
  double min_yaw_deg = -50, max_yaw_deg = 100;      ///< camera yaw (KUKA A) at the vantage points
  double min_pitch_deg = -60, max_pitch_deg = 40;   ///< camera pitch (B) from looking straight down
  int calibration_stations = 15;     ///< chessboard stations for the closed form and the least squares
  HandEyeMethod method = HandEyeMethod::Tsai;
  double robot_noise_mm = 0, robot_noise_deg = 0;   ///< on the calibration stations' recorded X_RF
  int ga_generations = 300;          ///< the chapter's GA parameters otherwise (GaOptions)
  /// The chapter ran its GA up to three times per baseline "until it obtained satisfactory results": runs
  /// with seeds seed, seed + 1, ..., stopping at the first whose own data repeat within +-1 mm (eq. 19's
  /// points against the first vantage point), else keeping the lowest eq. (19).
  int ga_runs = 3;
  unsigned seed = 1;
  std::function<void(const std::string&)> progress;
};

/// The object: 3 features, a triangle `size` long (first to second, along x) and 2/3 of it wide, and
/// its frame O built from them: origin at their centroid, the third feature in the xy plane; eq. (16)
/// applies to the rotation the 3 points span.
std::array<Vec3, 3> experiment_features_O(double size);

/// A pose as the pendant shows it: kx, ky, kz (mm), A, B, C (deg).
struct PoseKuka {
  double v[6] = {};
};

/// ISO 9283 over n measured poses of one commanded pose: RP = mean + 3 s of the distances to the
/// barycentre (position) and 3 s of each angle about its mean; AP = distance of the barycentre to the
/// truth and each mean angle's offset from the true one. Angles in degrees, unwrapped about the first.
struct Iso9283 {
  double rp_mm = 0, ap_mm = 0;
  double rp_deg[3] = {}, ap_deg[3] = {};  ///< A, B, C
  double rp_deg_max() const;
  double ap_deg_max() const;
};
Iso9283 iso9283(const std::vector<PoseKuka>& measured, const PoseKuka& truth);

/// Object pose in the base from the 3 measured points: eq. (16) on the frame they span, and the
/// chapter's NLSF (nonlinear least squares of kx..C over all three points, from the former).
struct ObjectPose {
  PoseKuka eq16, nlsf;
  FitStatus status = FitStatus::InvalidInput;  ///< Degenerate: collinear points; NoConvergence: no finite fit
  std::string message;
  bool ok() const { return status == FitStatus::Ok; }
};
ObjectPose object_pose_from_points(const std::array<Vec3, 3>& P_R, const std::array<Vec3, 3>& features_O);

/// A calibration and a way of measuring: the chapter's variants (1)-(3) (hand-eye by the closed form,
/// with or without the GA's corrections, points by eq. (14), the pose by NLSF); vgrip (least-squares
/// calibration, the pose fitted to all pixels of both cameras at once); and the true calibration with
/// either measurement (the floor the pixel noise leaves to each).
enum class Variant {
  DistortionCorrected,
  NoDistortionCorrected,
  DistortionUncorrected,
  Vgrip,
  TrueChapter,
  TrueVgrip
};
const char* to_string(Variant v);
constexpr int kVariants = 6;

struct VantageMeasurement {
  double distance_mm = 0;  ///< camera 1 to the object's origin (Fig. 12)
  double yaw_deg = 0, pitch_deg = 0;
  ObjectPose pose[kVariants];
};

struct ObjectPositionResult {
  PoseKuka truth;
  std::vector<VantageMeasurement> vps;
  /// Per variant: the largest |pose_k - pose_1| per coordinate over k >= 2 (the chapter's measure), ISO 9283.
  PoseKuka max_repeatability[kVariants];
  Iso9283 iso[kVariants];
};

struct BaselineResult {
  double baseline = 0;
  /// Hand-eye error of each variant's X_FC1, X_FC2 against the truth (mm, deg).
  double hand_eye_err_mm[kVariants][2] = {}, hand_eye_err_deg[kVariants][2] = {};
  double ga_f_initial_mm = 0, ga_f_final_mm = 0;  ///< eq. (19) on the GA's data before and after
  double ga_s = 0, lsq_rms_px = 0;
  int ga_runs = 0;  ///< GA runs until satisfactory (at most ExperimentOptions::ga_runs)
  std::vector<ObjectPositionResult> ops;
  /// Worst over the object positions: the chapter's measure and ISO 9283.
  double worst_repeat_mm[kVariants] = {}, worst_repeat_deg[kVariants] = {};
  double worst_rp_mm[kVariants] = {}, worst_rp_deg[kVariants] = {};
  double worst_ap_mm[kVariants] = {}, worst_ap_deg[kVariants] = {};
};

struct ExperimentResult {
  ExperimentOptions options;
  std::array<Vec3, 3> features_O;  ///< the object's features as measured (the triangle, or the tag's corners)
  std::vector<BaselineResult> baselines;
  double seconds = 0;
};

/// Throws std::invalid_argument on bad options; std::runtime_error when a calibration fails.
ExperimentResult run_experiment(const ExperimentOptions& opt);

}  // namespace vgrip
