#include <catch2/catch.hpp>
#include <cmath>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/sim/stereo_camera.hpp"
#include "vgrip/vision/tag_pose.hpp"

using namespace vgrip;
using namespace vgrip::sim;

namespace {
constexpr double kDeg = M_PI / 180.0;
}

TEST_CASE("tag pose from rendered stereo images: within 1 mm and 0.2 deg at 450 mm, every baseline", "[vision]") {
  const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0);
  TagDetector det;
  for (double baseline : {0.22, 0.33, 0.45})
    for (bool distortion : {true, false}) {
      StereoRigConfig rc = StereoRigConfig::chapter(baseline, 0.45);
      if (!distortion) rc.c1.dist = rc.c2.dist = Distortion{};
      const StereoCamera cams(rc);
      const StereoRig rig{rc.c1, rc.c2, rc.X_FC1.inverse() * rc.X_FC2};
      const TagPoseEstimator est(rig, part);
      EpipolarMonitor monitor;
      std::mt19937 rng(static_cast<unsigned>(baseline * 100) + distortion);
      double worst_mm = 0, worst_deg = 0;
      for (int trial = 0; trial < 5; ++trial) {
        // The part on a table, camera 1 0.45 m above its top face, tilted and turned a little.
        const Transform X_RW = make_transform(rotation_from_euler_zyx({0.7 * trial, 0.0, 0.0}), Vec3(1.5, 0.0, 0.5));
        Transform X_RC1 = Transform::Identity();
        X_RC1.linear() = rotation_from_euler_zyx({0.2 * trial, 0.015 * (trial - 2), M_PI + 0.02});
        X_RC1.translation() = X_RW.translation() + Vec3(0, 0, 0.03 + 0.45);
        const Transform X_RF = X_RC1 * rc.X_FC1.inverse();
        const auto [a, b] = cams.render(X_RF, {{&part, X_RW}}, nullptr, rng);
        const TagPoseResult r = est.estimate(det.detect(a), det.detect(b), &monitor);
        INFO("baseline " << baseline << " distortion " << distortion << " trial " << trial << ": " << r.message);
        REQUIRE(r.has_pose);
        CHECK_FALSE(r.mono);
        const Transform X_C1W_true = X_RC1.inverse() * X_RW;
        worst_mm = std::max(worst_mm, (r.X_C1W.translation() - X_C1W_true.translation()).norm() * 1e3);
        worst_deg = std::max(worst_deg, rotation_distance(r.X_C1W.linear(), X_C1W_true.linear()) / kDeg);
        CHECK(r.rms_px < 0.6);
      }
      INFO("baseline " << baseline << " distortion " << distortion << ": worst " << worst_mm << " mm, " << worst_deg << " deg");
      CHECK(worst_mm < 1.0);
      CHECK(worst_deg < 0.2);
      CHECK_FALSE(monitor.health().recalibration_needed);
    }
}

TEST_CASE("tag pose with the part in one camera only falls back to PnP, and no tag, no pose", "[vision]") {
  const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0);
  const StereoRigConfig rc = StereoRigConfig::chapter(0.22, 0.45);
  const StereoRig rig{rc.c1, rc.c2, rc.X_FC1.inverse() * rc.X_FC2};
  const StereoCamera cams(rc);
  TagDetector det;
  const TagPoseEstimator est(rig, part);
  std::mt19937 rng(5);
  const Transform X_RW(Eigen::Translation3d(1.5, 0.0, 0.5));
  Transform X_RC1 = Transform::Identity();
  X_RC1.linear() = rotation_from_euler_zyx({0.0, 0.0, M_PI});
  X_RC1.translation() = X_RW.translation() + Vec3(0, 0, 0.48);
  const auto [a, b] = cams.render(X_RC1 * rc.X_FC1.inverse(), {{&part, X_RW}}, nullptr, rng);
  const TagPoseResult mono = est.estimate(det.detect(a), {});
  REQUIRE(mono.has_pose);
  CHECK(mono.mono);
  const Transform X_C1W_true = X_RC1.inverse() * X_RW;
  CHECK((mono.X_C1W.translation() - X_C1W_true.translation()).norm() < 3e-3);  // depth from one camera
  // One small tag seen nearly head-on: its tilt is weakly determined (about a degree), but it must not
  // flip to the mirrored solution of the planar ambiguity, which would be tens of degrees off.
  CHECK(rotation_distance(mono.X_C1W.linear(), X_C1W_true.linear()) < 2.0 * kDeg);
  // A one-camera estimator: camera 1 alone, the same pose; camera 2's detections refused.
  const TagPoseEstimator one(rc.c1, part);
  const TagPoseResult alone = one.estimate(det.detect(a), {});
  REQUIRE(alone.has_pose);
  CHECK(alone.mono);
  CHECK((alone.X_C1W.translation() - mono.X_C1W.translation()).norm() < 1e-9);
  CHECK(rotation_distance(alone.X_C1W.linear(), mono.X_C1W.linear()) < 1e-9);
  CHECK_THROWS_AS(one.estimate(det.detect(a), det.detect(b)), std::invalid_argument);
  const TagPoseResult none = est.estimate({}, {});
  CHECK_FALSE(none.has_pose);
  CHECK_THAT(none.message, Catch::Contains("no tag"));
  // Tags of another part are not ours.
  const TagPoseEstimator other(rig, BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 100));
  CHECK_FALSE(other.estimate(det.detect(a), det.detect(b)).has_pose);
}

TEST_CASE("tag pose of a part printed with each AprilTag family: rendered, detected and posed within 1 mm and 0.3 deg", "[vision]") {
  const StereoRigConfig rc = StereoRigConfig::chapter(0.22, 0.45);
  const StereoCamera cams(rc);
  const StereoRig rig{rc.c1, rc.c2, rc.X_FC1.inverse() * rc.X_FC2};
  // 24 mm tags on the sides, 32 on top: the widest printed family (Circle49h12, 11 cells for the 5 its corners bound) fits.
  for (TagFamily family : {TagFamily::Tag16h5, TagFamily::Tag25h9, TagFamily::Tag36h10, TagFamily::Tag36h11, TagFamily::Circle21h7,
                           TagFamily::Circle49h12, TagFamily::Custom48h12, TagFamily::Standard41h12, TagFamily::Standard52h13}) {
    const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 3, 0.4, family);
    for (std::size_t i = 0; i < 6; ++i)  // the printed tag fits its face (the shorter side: 60 mm on x and y, 80 mm on z)
      REQUIRE(part.tags[i].size / tag_border_fraction(family) < (i < 4 ? 0.06 : 0.08));
    TagDetectorConfig dc;
    dc.family = family;
    TagDetector det(dc);
    const TagPoseEstimator est(rig, part);
    std::mt19937 rng(11);
    const Transform X_RW = make_transform(rotation_from_euler_zyx({0.7, 0.0, 0.0}), Vec3(1.5, 0.0, 0.5));
    // Camera 1 looking at the part's centre from above and to the side: the top and one side face's tags in view.
    Transform X_RC1 = Transform::Identity();
    X_RC1.translation() = X_RW.translation() + Vec3(0.02, -0.2, 0.40);
    const Vec3 z = (X_RW.translation() - X_RC1.translation()).normalized(), x = Vec3::UnitX().cross(z).normalized();
    X_RC1.linear() << x, z.cross(x), z;
    const auto [a, b] = cams.render(X_RC1 * rc.X_FC1.inverse(), {{&part, X_RW}}, nullptr, rng);
    const std::vector<TagDetection> d1 = det.detect(a), d2 = det.detect(b);
    const TagPoseResult r = est.estimate(d1, d2);
    INFO(to_string(family) << ": " << d1.size() << " and " << d2.size() << " tags found; " << r.message);
    REQUIRE(r.has_pose);
    CHECK(d1.size() >= 2);
    for (const TagDetection& d : d1) CHECK((d.id >= 3 && d.id <= 8));
    CHECK(r.rms_px < 0.6);
    const Transform X_C1W_true = X_RC1.inverse() * X_RW;
    CHECK((r.X_C1W.translation() - X_C1W_true.translation()).norm() < 1e-3);
    CHECK(rotation_distance(r.X_C1W.linear(), X_C1W_true.linear()) < 0.3 * kDeg);
  }
}
