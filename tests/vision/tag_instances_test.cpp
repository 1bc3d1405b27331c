#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <set>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/sim/stereo_camera.hpp"
#include "vgrip/vision/tag_instances.hpp"
#include "vgrip/vision/tag_pose.hpp"

using namespace vgrip;
using namespace vgrip::sim;

namespace {
constexpr double kDeg = M_PI / 180.0;

// Camera 1 looking straight down from `height` above the parts' top faces, at (x, y).
Transform camera_above(double x, double y, double height, double turn) {
  Transform X_RC1 = Transform::Identity();
  X_RC1.linear() = rotation_from_euler_zyx({turn, 0.0, M_PI});
  X_RC1.translation() = Vec3(x, y, 0.5 + 0.03 + height);
  return X_RC1;
}
}  // namespace

TEST_CASE("tag instances: identical parts side by side are told apart, each group's pose is its own part's", "[vision]") {
  const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0);
  // From 1 m the view is 30 x 22 cm: two parts in it, their tags about 80 px wide.
  const StereoRigConfig rc = StereoRigConfig::chapter(0.22, 1.0);
  const StereoCamera cams(rc);
  const StereoRig rig{rc.c1, rc.c2, rc.X_FC1.inverse() * rc.X_FC2};
  const TagPoseEstimator est(rig, part);
  TagDetector det;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI), jitter(-0.01, 0.01), tilt(-0.04, 0.04);
  int both_seen = 0, mixed_right = 0, tags_grouped = 0, tags_seen = 0;
  for (int trial = 0; trial < 10; ++trial) {
    // Parts 0.13 or 0.15 m apart (centre to centre) along y, any turn: 0.2 to 2.2 cm between them at the worst turn.
    const double spacing = trial % 2 ? 0.15 : 0.13;
    std::vector<Transform> truth;
    for (int k = 0; k < 2; ++k)
      truth.push_back(make_transform(rotation_from_euler_zyx({yaw(rng), 0.0, 0.0}), Vec3(1.5 + jitter(rng), (k - 0.5) * spacing, 0.5)));
    Transform X_RC1 = camera_above(1.5, 0.5 * jitter(rng), 1.0, 0.3 * trial);
    X_RC1.linear() = X_RC1.linear() * rotation_from_euler_zyx({0.0, tilt(rng), tilt(rng)});  // the parts' sides seen too
    const Transform X_RF = X_RC1 * rc.X_FC1.inverse();
    std::vector<SceneObject> objects;
    for (const Transform& X : truth) objects.push_back({&part, X});
    const auto [a, b] = cams.render(X_RF, objects, nullptr, rng);
    const auto d1 = det.detect(a), d2 = det.detect(b);
    tags_seen += static_cast<int>(d1.size() + d2.size());
    const std::vector<TagInstance> groups = group_tag_instances(rig, part, d1, d2);
    INFO("trial " << trial << ": " << d1.size() << " + " << d2.size() << " tags, " << groups.size() << " groups");
    // Which part a detection is of: the one whose tag of that id projects onto its corners.
    const auto owner = [&](const TagDetection& d, bool camera1) {
      const Transform X_CR = camera1 ? X_RC1.inverse() : (X_RC1 * rig.X_C1C2).inverse();
      const PinholeCamera& cam = camera1 ? rig.c1 : rig.c2;
      int best = -1;
      double best_px = 3.0;
      for (std::size_t k = 0; k < truth.size(); ++k) {
        const auto cw = part.tags[static_cast<std::size_t>(d.id)].corners_W();
        double worst = 0;
        for (int c = 0; c < 4; ++c) {
          const auto u = cam.project(X_CR * truth[k] * cw[static_cast<std::size_t>(c)]);
          worst = std::max(worst, u ? (*u - d.corners[static_cast<std::size_t>(c)]).norm() : INFINITY);
        }
        if (worst < best_px) best = static_cast<int>(k), best_px = worst;
      }
      return best;
    };
    std::vector<int> claimed(truth.size(), 0);
    for (const TagInstance& g : groups) {
      // Every group holds the tags of one part only.
      std::set<int> owners;
      for (const TagDetection& d : g.c1) owners.insert(owner(d, true));
      for (const TagDetection& d : g.c2) owners.insert(owner(d, false));
      REQUIRE(owners.size() == 1);
      const int of = *owners.begin();
      REQUIRE(of >= 0);
      ++claimed[static_cast<std::size_t>(of)];
      tags_grouped += static_cast<int>(g.c1.size() + g.c2.size());
      // Its pose, where both cameras see it, is that part's (one camera on one tag may take the tag's mirror pose).
      const TagPoseResult r = est.estimate(g.c1, g.c2);
      if (!r.has_pose || r.mono) continue;
      const Transform X_RW = X_RC1 * r.X_C1W;
      CHECK((truth[static_cast<std::size_t>(of)].translation() - X_RW.translation()).norm() < 0.002);
      CHECK(rotation_distance(truth[static_cast<std::size_t>(of)].linear(), X_RW.linear()) < 1.0 * kDeg);
    }
    // Each part whose tags were seen is one instance, none split in two.
    std::set<int> seen;
    for (const TagDetection& d : d1) seen.insert(owner(d, true));
    for (const TagDetection& d : d2) seen.insert(owner(d, false));
    REQUIRE(seen.count(-1) == 0);
    for (int k : seen) CHECK(claimed[static_cast<std::size_t>(k)] == 1);
    if (seen.size() < 2) continue;
    ++both_seen;
    // The same detections of both parts taken as one (what the tracker did before): no pose, or a wrong one.
    const TagPoseResult mixed = est.estimate(d1, d2);
    bool right = false;
    if (mixed.has_pose)
      for (const Transform& X : truth) right = right || ((X_RC1 * mixed.X_C1W).translation() - X.translation()).norm() < 0.002;
    mixed_right += right;
  }
  INFO(both_seen << " of 10 views with tags of both parts");
  CHECK(both_seen >= 7);
  CHECK(tags_grouped == tags_seen);  // every tag went to its part
  CHECK(mixed_right <= 2);           // as one part: at best one of the two, and mostly neither
}

TEST_CASE("tag instances: one part alone is one instance holding all its tags, seen from anywhere in the cell's range", "[vision]") {
  const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0, 0.5);
  const StereoRigConfig rc = StereoRigConfig::chapter(0.22, 0.45);
  const StereoCamera cams(rc);
  const StereoRig rig{rc.c1, rc.c2, rc.X_FC1.inverse() * rc.X_FC2};
  TagDetector det;
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI), off(-0.04, 0.04), tilt(-0.08, 0.08), height(0.3, 0.5);
  int seen = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const Transform X_RW = make_transform(rotation_from_euler_zyx({yaw(rng), 0.0, 0.0}), Vec3(1.5 + off(rng), off(rng), 0.5));
    // Camera 1 above the part, turned and tilted by up to 0.08 rad: the part's sides in view too.
    Transform X_RC1 = camera_above(X_RW.translation().x(), X_RW.translation().y(), height(rng), yaw(rng));
    X_RC1.linear() = X_RC1.linear() * rotation_from_euler_zyx({0.0, tilt(rng), tilt(rng)});
    const auto [a, b] = cams.render(X_RC1 * rc.X_FC1.inverse(), {{&part, X_RW}}, nullptr, rng);
    const auto d1 = det.detect(a), d2 = det.detect(b);
    if (d1.empty() && d2.empty()) continue;
    ++seen;
    const std::vector<TagInstance> groups = group_tag_instances(rig, part, d1, d2);
    INFO("trial " << trial << ": " << d1.size() << " + " << d2.size() << " tags");
    REQUIRE(groups.size() == 1);
    CHECK(groups[0].c1.size() == d1.size());
    CHECK(groups[0].c2.size() == d2.size());
  }
  CHECK(seen >= 25);

}

TEST_CASE("tag instances: tags of no part are left out, and a doubled detection is no second part", "[vision]") {
  const BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0);
  const StereoRigConfig rc = StereoRigConfig::chapter(0.22, 0.45);
  const StereoRig rig{rc.c1, rc.c2, rc.X_FC1.inverse() * rc.X_FC2};
  // The top tag (id 4) head on, 0.45 m away, projected exactly.
  const Transform X_C1W = make_transform(rotation_from_euler_zyx({0.0, 0.0, M_PI}), Vec3(0, 0, 0.48));
  TagDetection d;
  d.id = 4;
  const auto cw = part.tags[4].corners_W();
  for (int k = 0; k < 4; ++k) d.corners[static_cast<std::size_t>(k)] = *rig.c1.project(X_C1W * cw[static_cast<std::size_t>(k)]);
  TagDetection twin = d, stranger = d;
  for (Vec2& c : twin.corners) c += Vec2(0.3, -0.2);
  stranger.id = 17;
  const std::vector<TagInstance> g = group_tag_instances(rig, part, {d, twin, stranger}, {});
  REQUIRE(g.size() == 1);
  REQUIRE(g[0].c1.size() == 1);
  CHECK(g[0].c1[0].id == 4);
  CHECK((g[0].centre_C1 - X_C1W.translation()).norm() < 1e-4);
  // The same tag 0.15 m aside: a second part.
  TagDetection other = d;
  const Transform X_C1W2 = Eigen::Translation3d(0.15, 0, 0) * X_C1W;
  for (int k = 0; k < 4; ++k) other.corners[static_cast<std::size_t>(k)] = *rig.c1.project(X_C1W2 * cw[static_cast<std::size_t>(k)]);
  CHECK(group_tag_instances(rig, part, {d, other}, {}).size() == 2);
}
