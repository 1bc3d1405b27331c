// Refinements of a closed-form rig calibration: the chapter's genetic algorithm (section 4.1) on
// stereo repeatability, and vgrip's recommended least-squares bundle on reprojection error.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "vgrip/calib/rig_calibration.hpp"

namespace vgrip {

/// Least squares (Ceres, Huber loss) over X_hand of every camera and the target pose, minimising the
/// reprojection error of every corner in every view, and each station's flange pose correction,
/// penalised by the robot's pose noise. The noises not given are estimated from the data (variance
/// components: each group's residuals over its redundancy, iterated until they settle), so a robot
/// that repeats worse than its corners say is neither trusted blindly nor ignored.
struct LsqOptions {
  double huber_px = 1.0;
  /// The robot's pose noise per axis. Both > 0: taken as given; else estimated (estimate_robot_noise)
  /// or, without it, the robot as recorded (no corrections).
  double robot_sigma_mm = 0;
  double robot_sigma_deg = 0;
  bool estimate_robot_noise = true;
  /// Floors of the estimated robot noise: an exact robot's estimate sinks towards zero, and the
  /// corrections with it, which is the answer without corrections.
  double robot_sigma_floor_mm = 0.005, robot_sigma_floor_deg = 0.0005;
  /// Corner noise (px per axis) the robot priors weigh against; 0: estimated.
  double pixel_sigma = 0;
  int max_iterations = 100;
  int max_noise_rounds = 30;  ///< solves while the estimated noises settle (each within 2 %)
};
struct LsqResult {
  RigCalibration calib;
  CalibStatus status = CalibStatus::NotRun;
  std::string message;
  bool ok() const { return status == CalibStatus::Ok; }
  double initial_rms_px = 0, final_rms_px = 0;
  /// The noises the corrections were weighed with (given or estimated; 0 with the robot as recorded).
  double pixel_sigma = 0, robot_sigma_mm = 0, robot_sigma_deg = 0;
  int noise_rounds = 0;  ///< variance-component estimates made
  int iterations = 0;    ///< Ceres iterations over all solves
};
LsqResult refine_lsq(const CalibDataset& d, const RigCalibration& init, const LsqOptions& opt = {});

/// The chapter's GA with its parameters as defaults: 12 corrections (x, y, z, A, B, C of X_FC1 and
/// X_FC2) coded as binary chains, fitness C - f(delta) with f of eq. (19): the sum over target points
/// n and stations k >= 2 of |P_n1 - P_nk| (per coordinate) of stereo-triangulated points in the base.
struct GaOptions {
  int generations = 300, population = 40, elite = 5;
  double p_crossover = 0.5, p_mutation = 0.05;  ///< mutation per bit
  double range_mm = 5.0, range_deg = 0.5, precision = 1e-4;
  unsigned seed = 1;
  std::function<void(int generation, double best_f_m)> progress;  ///< called every generation
};
struct GaResult {
  RigCalibration calib;
  CalibStatus status = CalibStatus::NotRun;
  std::string message;
  bool ok() const { return status == CalibStatus::Ok; }
  double f_initial_m = 0, f_final_m = 0;  ///< eq. (19) before and after, metres
  double corrections[12] = {};            ///< mm and deg: dx dy dz dA dB dC for C1, then C2
  int bits = 0;
};
GaResult refine_ga(const CalibDataset& d, const RigCalibration& init, const GaOptions& opt = {});

/// What eq. (19) measures: the same fixed points seen by both cameras from several stations (the
/// chapter's GA ran on N = 3 object features from K = 10 vantage points, not on the chessboard).
struct StereoViews {
  PinholeCamera c1, c2;
  std::vector<Transform> X_RF;
  std::vector<std::vector<std::pair<Vec2, Vec2>>> pixels;  ///< per station, per point: (C1, C2) as measured
};
/// The stations of a dataset that both cameras saw, as views of the target's corners.
StereoViews stereo_views(const CalibDataset& d);
/// The GA on such views; X_target of the result is left as init's.
GaResult refine_ga(const StereoViews& views, const RigCalibration& init, const GaOptions& opt = {});
/// The chapter's measure on the views: the largest deviation of any coordinate of any point from the first
/// station's (metres; points by eq. (14) through the calibration's X_FC1, X_FC2).
double views_worst_repeat_m(const StereoViews& views, const RigCalibration& c);

}  // namespace vgrip
