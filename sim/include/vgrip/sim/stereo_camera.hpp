// The stereo pair on the simulated flange: renders what both cameras see of the cell (belt, parts)
// at a flange pose, through vgrip's camera model with noise.
#pragma once

#include <random>
#include <utility>
#include <vector>

#include "vgrip/sim/world.hpp"
#include "vgrip/vision/part_model.hpp"

namespace vgrip::sim {

struct StereoRigConfig {
  PinholeCamera c1, c2;
  Transform X_FC1 = Transform::Identity(), X_FC2 = Transform::Identity();
  double noise_gray = 2.0;  ///< pixel noise, grey levels (sigma)
  /// The chapter's pair: 640x480, 16 mm lens on 7.4 um pixels (fx about 2160 px), Plumb Bob distortion;
  /// both cameras look along the flange's z (the tool axis), camera 2 `baseline` metres to the side and
  /// turned to converge with camera 1 at `focus` metres.
  static StereoRigConfig chapter(double baseline = 0.22, double focus = 0.45);
};

struct SceneObject {
  const BoxPartModel* model;
  Transform X_RW;
};

class StereoCamera {
 public:
  explicit StereoCamera(const StereoRigConfig& cfg);
  const StereoRigConfig& config() const { return cfg_; }
  /// Images of camera 1 and 2 with the flange at X_RF.
  std::pair<GrayImage, GrayImage> render(const Transform& X_RF, const std::vector<SceneObject>& objects,
                                         const BeltConfig* belt, std::mt19937& rng) const;

 private:
  StereoRigConfig cfg_;
  CameraRenderer r1_, r2_;
  std::shared_ptr<const GrayImage> belt_texture_;
};

}  // namespace vgrip::sim
