#include "vgrip/vision/tag_roi.hpp"

#include <algorithm>
#include <cmath>

namespace vgrip {

std::optional<PixelRect> predicted_tag_roi(const PinholeCamera& cam, const BoxPartModel& part, const Transform& X_CW_pred,
                                           const Transform& X_CW_last, const TagRoiConfig& cfg, int align) {
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY, motion = 0;
  int facing = 0;
  for (const TagPlacement& t : part.tags) {
    // The tag's z points into the part: it faces the camera when that axis points away from it.
    const Transform X_CT = X_CW_pred * t.X_WT;
    if (X_CT.linear().col(2).dot(X_CT.translation()) <= 0) continue;
    ++facing;
    for (const Vec3& p_W : t.corners_W()) {
      const std::optional<Vec2> u = cam.project(X_CW_pred * p_W), v = cam.project(X_CW_last * p_W);
      if (!u || !v) return std::nullopt;
      x0 = std::min(x0, u->x()), y0 = std::min(y0, u->y()), x1 = std::max(x1, u->x()), y1 = std::max(y1, u->y());
      motion = std::max(motion, (*u - *v).norm());
    }
  }
  // A corner far off the image (a point just in front of the lens, a lens model far outside its field):
  // no region worth the name.
  const double far = 10.0 * (cam.width + cam.height);
  if (facing == 0 || !(std::abs(x0) < far && std::abs(y0) < far && std::abs(x1) < far && std::abs(y1) < far)) return std::nullopt;
  const double m = cfg.min_margin_px + cfg.motion_factor * motion;
  const int a = std::max(1, align);
  PixelRect r;
  r.x0 = std::max(0, static_cast<int>(std::floor((x0 - m) / a)) * a);
  r.y0 = std::max(0, static_cast<int>(std::floor((y0 - m) / a)) * a);
  r.x1 = std::min(cam.width, static_cast<int>(std::ceil(x1 + m)) + 1);
  r.y1 = std::min(cam.height, static_cast<int>(std::ceil(y1 + m)) + 1);
  if (r.empty() || static_cast<double>(r.width()) * r.height() > cfg.max_area_fraction * cam.width * cam.height) return std::nullopt;
  return r;
}

}  // namespace vgrip
