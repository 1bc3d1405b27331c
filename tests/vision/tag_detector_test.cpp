#include <catch2/catch.hpp>
#include <random>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/vision/part_model.hpp"
#include "vgrip/vision/tag_detector.hpp"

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
