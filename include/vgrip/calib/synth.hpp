// Synthetic hand-eye datasets with known ground truth: the chapter's stereo rig on a flange looking
// at a chessboard from seeded stations (tilt up to 30 deg, roll +-35 deg, about 450 mm away).
#pragma once

#include <string>

#include "vgrip/calib/dataset.hpp"

namespace vgrip {

struct SynthOptions {
  int poses = 15;
  double noise_px = 0.5;
  double robot_noise_mm = 0;   ///< Gaussian noise on the recorded X_RF translation (per axis)
  double robot_noise_deg = 0;  ///< Gaussian noise on the recorded X_RF rotation (per axis)
  double baseline = 0.22;      ///< metres; 0 for one camera
  double distance = 0.45;      ///< camera to board centre
  double max_tilt_deg = 30, max_roll_deg = 35;
  bool planned = false;        ///< stations from plan_board_views (station_plan.hpp), not drawn at random
  bool eye_to_hand = false;    ///< cameras fixed in the cell, board on the flange
  unsigned seed = 1;
};

/// Ground truth: eye-in-hand sets X_FC1, X_FC2, X_RT; eye-to-hand sets X_RC1, X_RC2, X_FT.
struct SynthDataset {
  CalibDataset data;
  bool eye_to_hand = false;
  Transform X_FC1, X_FC2, X_RT;
  Transform X_RC1, X_RC2, X_FT;
  std::vector<Transform> X_RF_true;  ///< the exact flange poses (data holds the noisy ones)
  const Transform& hand(const std::string& camera) const;  ///< X_FC or X_RC of a camera
  const Transform& target() const { return eye_to_hand ? X_FT : X_RT; }
};

SynthDataset make_synth_dataset(const SynthOptions& opt);

/// Views of a board for camera calibration: the board's centre 0.8-1.2 x `distance` from the camera and
/// anywhere in the middle 60 % of the image, tilted up to `max_tilt_deg` about both of its axes and
/// turned up to +-20 deg about its normal; only views with every corner 5 px or more inside the image.
struct SynthViewsOptions {
  int views = 15;
  double noise_px = 0.5;  ///< Gaussian, per axis
  double distance = 0.45, max_tilt_deg = 40;
  unsigned seed = 1;
};
struct SynthViews {
  std::vector<std::vector<Vec2>> pixels;  ///< per view, the board's corners
  std::vector<Transform> X_CT;            ///< the true board pose per view
};
SynthViews make_synth_views(const PinholeCamera& cam, const ChessboardTarget& board, const SynthViewsOptions& opt);

/// Writes the ground truth (16 numbers row-major each, keys named by their frames) to a YAML file.
void save_ground_truth(const SynthDataset& s, const std::string& path);

}  // namespace vgrip
