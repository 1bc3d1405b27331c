#include "vgrip/sim/stereo_camera.hpp"

#include <algorithm>
#include <cmath>

#include "vgrip/geometry/rotation.hpp"

namespace vgrip::sim {

namespace {
constexpr double kTile = 0.2;  // m, belt tile edge
}

StereoRigConfig StereoRigConfig::chapter(double baseline, double focus) {
  StereoRigConfig c;
  for (PinholeCamera* cam : {&c.c1, &c.c2}) {
    cam->width = 640;
    cam->height = 480;
  }
  c.c1.intr = {2160, 2158, 0.0, 321.3, 242.1};
  c.c1.dist = {-0.21, 0.15, 1e-3, -5e-4, 0.02};
  c.c2.intr = {2163, 2161, 0.0, 318.7, 239.4};
  c.c2.dist = {-0.19, 0.11, -8e-4, 3e-4, 0.0};
  // Camera 1 beside the gripper, 80 mm off the tool axis, looking along the flange z.
  c.X_FC1 = make_transform(rotation_from_euler_zyx({M_PI / 2, 0.0, 0.0}), Vec3(0.0, -0.5 * baseline, 0.12));
  const double yaw = -std::atan2(baseline, focus);
  c.X_FC2 = c.X_FC1 * make_transform(rotation_from_euler_zyx({0.0, yaw, 0.0}), Vec3(baseline, 0.0, 0.0));
  return c;
}

StereoCamera::StereoCamera(const StereoRigConfig& cfg) : cfg_(cfg), r1_(cfg.c1), r2_(cfg.c2) {
  // A belt with some texture (seeded), so that it is not a blank background.
  auto t = std::make_shared<GrayImage>(64, 64);  // one belt tile: about 3 mm a texel
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> u(25, 60);
  for (auto& p : t->pixels) p = static_cast<std::uint8_t>(u(rng));
  belt_texture_ = t;
}

std::pair<GrayImage, GrayImage> StereoCamera::render(const Transform& X_RF, const std::vector<SceneObject>& objects,
                                                     const BeltConfig* belt, std::mt19937& rng) const {
  auto view = [&](const Transform& X_FC, const CameraRenderer& r) {
    const Transform X_CR = (X_RF * X_FC).inverse();
    std::vector<TexturedQuad> quads;
    if (belt) {
      // One plane, its texture repeated in tiles of about kTile (the renderer clips it at the camera plane).
      const Vec3 d = belt->direction.normalized(), s = Vec3::UnitZ().cross(d);
      TexturedQuad q;
      q.texture = belt_texture_;
      q.background = true;
      q.repeat_x = std::max(1, static_cast<int>(std::ceil(belt->length / kTile)));
      q.repeat_y = std::max(1, static_cast<int>(std::ceil(belt->width / kTile)));
      // Seen from above: texture x along the belt, y across it, front face up.
      const Vec3 c0 = belt->centre - 0.5 * belt->length * d + 0.5 * belt->width * s;
      const Vec3 ex = belt->length * d, ey = -belt->width * s;
      q.corners_C = {X_CR * c0, X_CR * (c0 + ex), X_CR * (c0 + ex + ey), X_CR * (c0 + ey)};
      quads.push_back(q);
    }
    for (const SceneObject& o : objects)
      for (TexturedQuad& q : o.model->quads(X_CR * o.X_RW)) quads.push_back(std::move(q));
    return r.render(quads, 160, cfg_.noise_gray, rng);
  };
  return {view(cfg_.X_FC1, r1_), view(cfg_.X_FC2, r2_)};
}

}  // namespace vgrip::sim
