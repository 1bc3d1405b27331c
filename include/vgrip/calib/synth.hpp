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
  unsigned seed = 1;
};

struct SynthDataset {
  CalibDataset data;
  Transform X_FC1, X_FC2, X_RT;  ///< ground truth
  std::vector<Transform> X_RF_true;  ///< the exact flange poses (data holds the noisy ones)
};

SynthDataset make_synth_dataset(const SynthOptions& opt);

/// Writes X_FC1, X_FC2, X_RT (16 numbers row-major each) to a YAML file.
void save_ground_truth(const SynthDataset& s, const std::string& path);

}  // namespace vgrip
