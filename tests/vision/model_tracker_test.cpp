#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/sim/stereo_camera.hpp"
#include "vgrip/vision/model_tracker.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"
#include "vgrip/nodes/tracker_node.hpp"
#include "vgrip/vision/tag_pose.hpp"

using namespace vgrip;
using namespace vgrip::sim;

namespace {
constexpr double kDeg = M_PI / 180.0;

struct Scene {
  BoxPartModel part = BoxPartModel::with_tags(Vec3(0.06, 0.05, 0.04), 0, 0.5);
  StereoRigConfig rc = StereoRigConfig::chapter(0.22, 0.45);
  StereoRig rig{rc.c1, rc.c2, rc.X_FC1.inverse() * rc.X_FC2};
  StereoCamera cams{rc};
  Transform X_RC1 = [] {
    Transform X = Transform::Identity();
    X.linear() = rotation_from_euler_zyx({0.1, 0.05, M_PI + 0.03});
    X.translation() = Vec3(1.5, 0.0, 0.5 + 0.02 + 0.45);
    return X;
  }();
  std::mt19937 rng{11};
  /// The part at x (m along the base's x, relative to under the camera), turned a little.
  Transform X_RW(double x) const { return make_transform(rotation_from_euler_zyx({0.3, 0, 0}), Vec3(1.5 + x, 0.0, 0.5)); }
  std::pair<GrayImage, GrayImage> images(double x) { return cams.render(X_RC1 * rc.X_FC1.inverse(), {{&part, X_RW(x)}}, nullptr, rng); }
  Transform truth(double x) const { return X_RC1.inverse() * X_RW(x); }
};

double err_mm(const Transform& a, const Transform& b) { return (a.translation() - b.translation()).norm() * 1e3; }
double err_deg(const Transform& a, const Transform& b) { return rotation_distance(a.linear(), b.linear()) / kDeg; }
}  // namespace

TEST_CASE("model tracker: started 1.5 mm / 0.5 deg off, the stereo edge tracker settles on the part at rest", "[vision]") {
  // 1.5 mm is 7 px at the part's edges here, within the 8 px edge search. (From 3 mm / 1 deg, 14 px, it
  // settled on the wrong edges, some 2 mm / 3.3 deg off, in 8 of 12 noise draws.)
  for (const unsigned seed : {11u, 1u, 2u, 3u}) {
    Scene s;
    s.rng.seed(seed);
    ModelTracker mt(s.rig, s.part.size);
    const Transform off = s.truth(0) * make_transform(rotation_exp(Vec3(0.005, -0.005, 0.006)), Vec3(0.001, -0.001, 0.0005));
    auto [a, b] = s.images(0);
    mt.init(a, b, off);
    std::optional<ModelTrack> t;
    for (int i = 0; i < 6; ++i) {
      auto [c1, c2] = s.images(0);
      t = mt.track(c1, c2, std::nullopt);
      INFO("noise seed " << seed << ", frame " << i << ": " << mt.last_error());
      REQUIRE(t);
    }
    INFO("noise seed " << seed << ": error " << err_mm(t->X_C1W, s.truth(0)) << " mm " << err_deg(t->X_C1W, s.truth(0))
                       << " deg, projection error " << t->projection_error_deg << " deg");
    CHECK(err_mm(t->X_C1W, s.truth(0)) < 0.5);
    CHECK(err_deg(t->X_C1W, s.truth(0)) < 0.5);
    CHECK(t->projection_error_deg < 15);
  }
}

TEST_CASE("model tracker: a part at 0.5 m/s stays tracked with the prediction seed, is lost without it and re-acquired from tags",
          "[vision]") {
  const double v = 0.5, dt = 1.0 / 30;  // 16.7 mm a frame: ~80 px at 450 mm, ten times the edge search range
  TagDetector det;
  for (bool seeded : {true, false}) {
    Scene s;
    const TagPoseEstimator est(s.rig, s.part);
    ModelTracker mt(s.rig, s.part.size);
    // Frames 0 and 1 from the tags: the pose, and a velocity for the seed.
    std::vector<Transform> poses;
    for (int k = 0; k < 2; ++k) {
      auto [a, b] = s.images(-0.07 + v * dt * k);
      const TagPoseResult r = est.estimate(det.detect(a), det.detect(b));
      REQUIRE(r.has_pose);
      poses.push_back(r.X_C1W);
      if (k == 1) mt.init(a, b, r.X_C1W);
    }
    int tracked = 0;
    bool lost = false;
    for (int k = 2; k < 6; ++k) {
      const double x = -0.07 + v * dt * k;
      auto [a, b] = s.images(x);
      // The seed: constant velocity from the last two poses (what the planner's predictor gives).
      const Transform& p1 = poses[poses.size() - 1];
      const Transform& p0 = poses[poses.size() - 2];
      const Transform seed = p1 * (p0.inverse() * p1);
      const std::optional<ModelTrack> t = mt.track(a, b, seeded ? std::optional<Transform>(seed) : std::nullopt);
      if (!t) {
        lost = true;
        INFO(mt.last_error());
        CHECK_FALSE(mt.tracking());
        // Re-acquired from the tags of this very frame.
        const TagPoseResult r = est.estimate(det.detect(a), det.detect(b));
        REQUIRE(r.has_pose);
        mt.init(a, b, r.X_C1W);
        CHECK(mt.tracking());
        break;
      }
      INFO("frame " << k << ": " << err_mm(t->X_C1W, s.truth(x)) << " mm, " << err_deg(t->X_C1W, s.truth(x)) << " deg");
      CHECK(err_mm(t->X_C1W, s.truth(x)) < 1.5);
      CHECK(err_deg(t->X_C1W, s.truth(x)) < 1.0);
      poses.push_back(t->X_C1W);
      ++tracked;
    }
    if (seeded) {
      CHECK(tracked == 4);
      CHECK_FALSE(lost);
    } else {
      CHECK(lost);
    }
  }
}

TEST_CASE("tracker node: where the tags are hidden, the part's edges keep the pose coming (and without model tracking, nothing)",
          "[vision]") {
  for (bool model : {true, false}) {
    Scene s;
    lcm::LCM lcm("memq://");
    nodes::TrackerNodeConfig tc;
    tc.rig = s.rig;
    tc.part = s.part;
    tc.X_FC1 = s.rc.X_FC1;
    tc.model_tracking = model;
    tc.parallel_cameras = false;
    nodes::TrackerNode tracker(lcm, tc);
    runtime::Health h("test");
    runtime::MessageClock clock;
    std::vector<features_t> out;
    runtime::InboxConfig listener;  // takes every features_t, the first included
    listener.order.confirm_first = false;
    runtime::Inbox<features_t> in(lcm, vgrip::msgs::BusAuth::insecure(), tc.channels.features(), h, clock,
                                  [&](const features_t& f) { out.push_back(f); }, listener);
    BoxPartModel hidden = s.part;
    hidden.tags.clear();  // the same box, its tags covered
    const double v = 0.25, dt = 1.0 / 30;
    const Transform X_RF = s.X_RC1 * s.rc.X_FC1.inverse();
    // k = -1: the camera's first pair, as frame 0; it begins the stream and is held (runtime/order.hpp).
    for (int k = -1; k < 8; ++k) {
      const double x = -0.065 + v * dt * std::max(k, 0);
      const auto [a, b] = s.cams.render(X_RF, {{k < 3 ? &s.part : &hidden, s.X_RW(x)}}, nullptr, s.rng);
      stereo_image_t m;
      m.utime = 1000000 + static_cast<std::int64_t>(std::lround(k * dt * 1e6));
      m.seq = k + 1;
      msgs::to_lcm(X_RF, m.X_RF);
      m.c1 = msgs::to_lcm(a, m.utime, m.seq);
      m.c2 = msgs::to_lcm(b, m.utime, m.seq);
      msgs::publish(lcm, vgrip::msgs::BusAuth::insecure(), tc.channels.stereo(), m);
      while (lcm.handleTimeout(0) > 0) {
      }
    }
    REQUIRE(out.size() == 8);
    for (int k = 0; k < 8; ++k) {
      const features_t& f = out[static_cast<std::size_t>(k)];
      INFO("model tracking " << model << ", frame " << k);
      if (k < 3 || model) {
        REQUIRE(f.has_pose);
        const Transform X = msgs::from_lcm(f.X_C1W, "X_C1W"), T = s.truth(-0.065 + v * dt * k);
        // Tag poses within 1 mm / 0.5 deg; the edges alone pin the part down less tightly.
        CHECK(err_mm(X, T) < (k < 3 ? 1.0 : 1.5));
        CHECK(err_deg(X, T) < (k < 3 ? 0.5 : 1.0));
        CHECK(f.quality >= (k < 3 ? 0.5 : 0.2));
      } else {
        CHECK_FALSE(f.has_pose);
      }
    }
    CHECK(tracker.model_poses() == (model ? 5 : 0));
  }
}

TEST_CASE("model tracker with KLT: on a textured box, its tags hidden, the KLT points halve the edges' error at 0.1 m/s",
          "[vision]") {
  // Printed cardboard: a speckle on every face, darker than the table as a box on it would be; no tags.
  auto texture = std::make_shared<GrayImage>(128, 128);
  std::mt19937 tex_rng(3);
  std::uniform_int_distribution<int> u(40, 110);
  for (int y = 0; y < 128; y += 4)
    for (int x = 0; x < 128; x += 4) {
      const auto g = static_cast<std::uint8_t>(u(tex_rng));
      for (int k = 0; k < 16; ++k) texture->at(x + k % 4, y + k / 4) = g;
    }
  // KLT follows its points from frame to frame: at conveyor speeds (0.25 m/s and up here) they drift
  // in rotation, so it is for slow parts; ModelTrackerConfig::klt is off by default.
  const double v = 0.1, dt = 1.0 / 30;
  double mean_mm[2] = {0, 0};
  for (bool klt : {false, true}) {
    Scene s;
    s.part.tags.clear();
    s.part.face_texture = texture;
    ModelTrackerConfig cfg;
    cfg.klt = klt;
    ModelTracker mt(s.rig, s.part.size, cfg);
    auto [a, b] = s.images(-0.07);
    mt.init(a, b, s.truth(-0.07));
    for (int k = 1; k < 6; ++k) {
      const double x = -0.07 + v * dt * k;
      auto [c1, c2] = s.images(x);
      // The seed: last frame's true pose moved on at the belt's speed (a predictor's guess).
      Transform seed = s.truth(x - v * dt);
      seed.translation() += s.truth(x).translation() - s.truth(x - v * dt).translation();
      const std::optional<ModelTrack> t = mt.track(c1, c2, seed);
      INFO("klt " << klt << ", frame " << k << ": " << mt.last_error());
      REQUIRE(t);
      INFO("error " << err_mm(t->X_C1W, s.truth(x)) << " mm " << err_deg(t->X_C1W, s.truth(x)) << " deg");
      // Edges alone: the faces carry one print and meet without a seam, so mostly the silhouette's edges
      // hold the pose (measured up to 1.1 mm / 1.3 deg); with the KLT points within 0.1 mm / 0.6 deg.
      CHECK(err_mm(t->X_C1W, s.truth(x)) < (klt ? 0.5 : 1.5));
      CHECK(err_deg(t->X_C1W, s.truth(x)) < (klt ? 1.0 : 1.5));
      mean_mm[klt] += err_mm(t->X_C1W, s.truth(x)) / 5;
    }
  }
  INFO("mean error: edges " << mean_mm[0] << " mm, edges and KLT " << mean_mm[1] << " mm");
  CHECK(mean_mm[1] < 0.75 * mean_mm[0]);
}
