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
/// reprojection error of every corner in every view. With robot noise priors each station's flange
/// pose gets a correction, penalised by its standard deviation.
struct LsqOptions {
  double huber_px = 1.0;
  double robot_sigma_mm = 0;   ///< > 0 with robot_sigma_deg: estimate per-station robot corrections
  double robot_sigma_deg = 0;
  /// Corner noise (px per axis) the robot priors weigh against; 0: estimated from the residuals (a solve
  /// with the robot as recorded, then with the corrections until the estimate settles within 2 %).
  double pixel_sigma = 0;
  int max_iterations = 100;
};
struct LsqResult {
  RigCalibration calib;
  CalibStatus status = CalibStatus::NotRun;
  std::string message;
  bool ok() const { return status == CalibStatus::Ok; }
  double initial_rms_px = 0, final_rms_px = 0;
  double pixel_sigma = 0;  ///< the corner noise the priors were weighed against (given or estimated; 0 without priors)
  int iterations = 0;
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
