#include <catch2/catch.hpp>
#include <algorithm>
#include <random>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/vision/part_model.hpp"
#include "vgrip/vision/tag_detector.hpp"
#include "vgrip/vision/tag_roi.hpp"

using namespace vgrip;

TEST_CASE("detected tag corners come in the part model's order at vgrip's pixel convention", "[vision]") {
  PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.intr = {2160, 2158, 0.0, 321.3, 242.1};
  cam.dist = {-0.21, 0.15, 1e-3, -5e-4, 0.02};
  const CameraRenderer r(cam);
  const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 12);
  TagDetector det;
  std::mt19937 rng(1);
  for (double yaw : {0.0, 1.0, 2.5, -2.0}) {
    // Looking down at the top face from 0.45 m, the part turned by yaw.
    const Transform X_CW = make_transform(rotation_from_euler_zyx({yaw, 0.1, M_PI + 0.15}), Vec3(0.005, 0.01, 0.48));
    const GrayImage img = r.render(part.quads(X_CW), 150, 0.5, rng);
    const std::vector<TagDetection> d = det.detect(img);
    int found = 0;
    for (const TagDetection& t : d) {
      const TagPlacement* tp = nullptr;
      for (const TagPlacement& p : part.tags)
        if (p.id == t.id) tp = &p;
      REQUIRE(tp);
      const auto cw = tp->corners_W();
      // The top tag faces the camera; side tags are seen at 70-80 deg and their corners are rougher
      // (1.52 px at worst here since the faces are painted to their edges).
      const double tol = tp->id == part.tags[4].id ? 0.5 : 2.0;
      for (int k = 0; k < 4; ++k) CHECK((*cam.project(X_CW * cw[k]) - t.corners[k]).norm() < tol);
      found += tp->id == part.tags[4].id;
    }
    CHECK(found == 1);
  }
  // Nothing in noise, and no crash on an inconsistent image.
  GrayImage noise(640, 480);
  std::uniform_int_distribution<int> u(0, 255);
  for (auto& p : noise.pixels) p = static_cast<std::uint8_t>(u(rng));
  CHECK(det.detect(noise).empty());
  GrayImage broken;
  broken.width = 640;
  broken.height = 480;
  CHECK(det.detect(broken).empty());
}

namespace {
/// 640x480, f 600 px, no distortion.
PinholeCamera plain_camera() {
  PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.intr = {600, 600, 0.0, 320, 240};
  return cam;
}
}  // namespace

// libapriltag 3.3 reads memory it never set for an image decimated to two rows: such regions never reach it.
TEST_CASE("regions too small to hold a tag give none and never crash the detector, at any decimation", "[vision]") {
  const PinholeCamera cam = plain_camera();
  const CameraRenderer r(cam);
  const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0);
  std::mt19937 rng(5);
  const Transform X_CW = make_transform(rotation_from_euler_zyx({0.3, 0.1, M_PI + 0.15}), Vec3(0.0, 0.0, 0.45));
  const GrayImage img = r.render(part.quads(X_CW), 150, 0.5, rng);
  for (const float decimate : {1.0f, 2.0f, 3.0f, 8.0f}) {
    TagDetectorConfig dc;
    dc.quad_decimate = decimate;
    TagDetector det(dc);
    INFO("quad_decimate " << decimate);
    if (decimate <= 3) REQUIRE(!det.detect(img).empty());
    // Thin strips across the tags, at the bottom and right edges (as a clipped region comes), and tiny boxes.
    for (int n = 1; n < 20; ++n) {
      CHECK(det.detect(img, PixelRect{0, 480 - n, 640, 480}).empty());
      CHECK(det.detect(img, PixelRect{640 - n, 0, 640, 480}).empty());
      CHECK(det.detect(img, PixelRect{0, 240 - n / 2, 640, 240 - n / 2 + n}).empty());
      CHECK(det.detect(img, PixelRect{320 - n / 2, 0, 320 - n / 2 + n, 480}).empty());
      CHECK(det.detect(img, PixelRect{300, 220, 300 + n, 220 + n}).empty());
    }
  }
  // The smallest strip handed to libapriltag at decimation 8: 4 decimated rows.
  TagDetectorConfig dc;
  dc.quad_decimate = 8;
  TagDetector det(dc);
  CHECK(det.detect(img, PixelRect{0, 0, 640, 32}).empty());
}

TEST_CASE("tags in a predicted region: the whole image's corners (to a thousandth of a pixel) at a fraction of its pixels, none cut by the region's edge, "
          "and the region grows with the part's motion",
          "[vision]") {
  const PinholeCamera cam = plain_camera();
  const CameraRenderer r(cam);
  const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0);
  TagDetectorConfig dc;
  dc.quad_decimate = 3;  // the tracker node's
  TagDetector det(dc);
  std::mt19937 rng(3);
  const Transform X_CW = make_transform(rotation_from_euler_zyx({0.3, 0.1, M_PI + 0.15}), Vec3(0.03, -0.02, 0.45));
  const GrayImage img = r.render(part.quads(X_CW), 150, 0.5, rng);
  const std::vector<TagDetection> whole = det.detect(img);
  const std::optional<PixelRect> roi = predicted_tag_roi(cam, part, X_CW, X_CW, TagRoiConfig{}, 12);
  REQUIRE(roi);
  CHECK(roi->x0 % 12 == 0);
  CHECK(roi->y0 % 12 == 0);
  const double fraction = static_cast<double>(roi->width()) * roi->height() / (640.0 * 480.0);
  INFO("the region: " << roi->width() << " x " << roi->height() << " px, " << 100 * fraction << " % of the image");
  CHECK(fraction < 0.3);
  // Every corner of the tags facing the camera is inside it, at least min_margin_px from its edge.
  for (const TagPlacement& t : part.tags) {
    const Transform X_CT = X_CW * t.X_WT;
    if (X_CT.linear().col(2).dot(X_CT.translation()) <= 0) continue;
    for (const Vec3& p : t.corners_W()) {
      const Vec2 u = *cam.project(X_CW * p);
      CHECK(u.x() >= roi->x0 + 24 - 12);  // the alignment may take up to 12 px of the margin on the low side
      CHECK(u.y() >= roi->y0 + 24 - 12);
      CHECK(u.x() <= roi->x1 - 1 - 24 + 1);
      CHECK(u.y() <= roi->y1 - 1 - 24 + 1);
    }
  }
  const std::vector<TagDetection> in = det.detect(img, *roi);
  REQUIRE(!in.empty());
  for (const TagDetection& a : in) {
    const auto b = std::find_if(whole.begin(), whole.end(), [&](const TagDetection& w) { return w.id == a.id; });
    REQUIRE(b != whole.end());
    for (int k = 0; k < 4; ++k) CHECK((a.corners[k] - b->corners[k]).norm() < 1e-3);  // libapriltag's floats
  }
  const auto top = std::find_if(whole.begin(), whole.end(), [&](const TagDetection& w) { return w.id == part.tags[4].id; });
  REQUIRE(top != whole.end());
  CHECK(std::count_if(in.begin(), in.end(), [&](const TagDetection& t) { return t.id == top->id; }) == 1);
  // A region that cuts the top tag: not reported (the detector would extrapolate its cut-off corners).
  double cx = 0;
  for (const Vec2& c : top->corners) cx += c.x() / 4;
  const std::vector<TagDetection> cut = det.detect(img, PixelRect{roi->x0, roi->y0, static_cast<int>(cx), roi->y1});
  CHECK(std::none_of(cut.begin(), cut.end(), [&](const TagDetection& t) { return t.id == top->id; }));
  // The part was 20 mm away at its last measurement (about 27 px at 0.45 m): the margin grows by
  // motion_factor (0.4) of that on every side, some 21 px wider in all, less up to 12 px of alignment.
  const Transform X_CW_last = Eigen::Translation3d(0.02, 0, 0) * X_CW;
  const std::optional<PixelRect> moving = predicted_tag_roi(cam, part, X_CW, X_CW_last, TagRoiConfig{}, 12);
  REQUIRE(moving);
  CHECK(moving->width() >= roi->width() + 12);
  CHECK(moving->width() <= roi->width() + 2 * 12 + 12);
  // Behind the camera, or a region larger than max_area_fraction of the image: none (the whole image is searched).
  CHECK_FALSE(predicted_tag_roi(cam, part, Eigen::Translation3d(0, 0, -1.0) * X_CW, X_CW, TagRoiConfig{}, 12));
  // A part whose nearest tag corner is a micrometre in front of the lens (all in front): that corner's pixel is
  // tens of millions out: no region (the far check keeps such pixels from ever being cast to int).
  double zmin = INFINITY;
  for (const TagPlacement& t : part.tags)
    for (const Vec3& p : t.corners_W()) zmin = std::min(zmin, (X_CW * p).z());
  const Transform X_CW_grazing = Eigen::Translation3d(0.0, 0.0, -zmin + 1e-6) * X_CW;
  CHECK_FALSE(predicted_tag_roi(cam, part, X_CW_grazing, X_CW_grazing, TagRoiConfig{}, 12));
  TagRoiConfig small;
  small.max_area_fraction = 0.5 * fraction;
  CHECK_FALSE(predicted_tag_roi(cam, part, X_CW, X_CW, small, 12));
  CHECK(det.detect(img, PixelRect{700, 0, 800, 100}).empty());  // outside the image
}
