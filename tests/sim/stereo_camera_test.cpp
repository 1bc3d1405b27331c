#include <catch2/catch.hpp>
#include <cmath>
#include <visp3/core/vpImage.h>
#include <visp3/detection/vpDetectorAprilTag.h>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/sim/stereo_camera.hpp"

using namespace vgrip;
using namespace vgrip::sim;

TEST_CASE("a tagged part on the moving belt is seen by both cameras where the model says", "[sim]") {
  WorldConfig wc;
  World w(wc);
  const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0);
  const int id = w.add_part(PartSpec{part.size, 1.0, 0.8},
                            Transform(Eigen::Translation3d(wc.belt.centre + Vec3(0.0, -0.2, 0.5 * part.size.z() + 0.001))));
  for (int k = 0; k < 500; ++k) w.step();  // lands on the belt and moves with it
  const StereoRigConfig rig = StereoRigConfig::chapter(0.22, 0.45);
  const StereoCamera cams(rig);
  // Cameras 0.45 m above the part's top face, looking down (flange z down).
  const Transform X_RW = w.part_pose(id);
  Transform X_RC1 = Transform::Identity();
  X_RC1.linear() = rotation_from_euler_zyx({0.0, M_PI, 0.0});
  X_RC1.translation() = X_RW.translation() + Vec3(0, 0, 0.5 * part.size.z() + 0.45);
  const Transform X_RF = X_RC1 * rig.X_FC1.inverse();
  std::mt19937 rng(3);
  const auto [img1, img2] = cams.render(X_RF, {{&part, X_RW}}, &wc.belt, rng);
  vpDetectorAprilTag det(vpDetectorAprilTag::TAG_36h11);
  det.setAprilTagQuadDecimate(1);
  const TagPlacement& top = part.tags[4];  // the +z face
  int seen = 0;
  for (int cam = 0; cam < 2; ++cam) {
    const GrayImage& img = cam == 0 ? img1 : img2;
    const PinholeCamera& pc = cam == 0 ? rig.c1 : rig.c2;
    const Transform X_CR = (X_RF * (cam == 0 ? rig.X_FC1 : rig.X_FC2)).inverse();
    vpImage<unsigned char> I(static_cast<unsigned>(img.height), static_cast<unsigned>(img.width));
    std::copy(img.pixels.begin(), img.pixels.end(), I.bitmap);
    det.detect(I);
    for (std::size_t i = 0; i < det.getNbObjects(); ++i) {
      if (det.getTagsId()[i] != top.id) continue;
      ++seen;
      for (const vpImagePoint& p : det.getPolygon(i)) {
        const Vec2 d(p.get_u() - 0.5, p.get_v() - 0.5);  // the detector's half-pixel offset
        double best = INFINITY;
        for (const Vec3& c : top.corners_W()) best = std::min(best, (*pc.project(X_CR * (X_RW * c)) - d).norm());
        INFO("camera " << cam + 1);
        CHECK(best < 0.6);  // 2 grey levels of noise on a 50-px tag
      }
    }
  }
  CHECK(seen == 2);
}
