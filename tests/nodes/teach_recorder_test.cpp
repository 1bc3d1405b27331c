#include <catch2/catch.hpp>
#include <lcm/lcm-cpp.hpp>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"
#include "vgrip/nodes/teach_recorder.hpp"

using namespace vgrip;
using namespace vgrip::nodes;

namespace {
arm_status_t status(std::int64_t seq, const Transform& X_RF) {
  arm_status_t m{};
  m.utime = 1000000 + seq * 4000;
  m.seq = seq;
  for (int i = 0; i < 6; ++i) m.q[i] = 0.1 * i;
  msgs::to_lcm(X_RF, m.X_RF);
  return m;
}

features_t features(std::int64_t seq, const Transform& X_C1W, const Vec3& p) {
  features_t f{};
  f.utime = 1000000 + seq * 33000;
  f.seq = seq;
  f.has_pose = true;
  f.status = features_t::STATUS_OK;
  f.quality = 1;
  msgs::to_lcm(X_C1W, f.X_C1W);
  msgs::to_lcm(Transform::Identity(), f.X_RF);
  feature_t x{};
  x.id = 16;
  x.seen_c1 = x.seen_c2 = true;
  for (int i = 0; i < 3; ++i) x.p_C1[i] = p[i];
  f.features.push_back(x);
  feature_t hidden = x;  // seen in one frame only: not a taught point
  hidden.id = 3;
  if (seq == 2) f.features.push_back(hidden);
  f.num_features = static_cast<int32_t>(f.features.size());
  return f;
}
}  // namespace

TEST_CASE("teach recorder: Look from arm status and the mean of the tracker's frames, Gb and Ga from the arm", "[nodes]") {
  lcm::LCM lcm("memq://");
  const msgs::Channels ch;
  const Transform X_FC1 = make_transform(rotation_from_euler_zyx({M_PI / 2, 0, 0}), Vec3(0, -0.11, 0.12));
  const Transform X_FG = make_transform(Mat3::Identity(), Vec3(0, 0, 0.2));
  const msgs::BusAuth auth({msgs::CellKey::random()});
  TeachRecorder rec(lcm, auth, ch, X_FC1, X_FG, 4);
  const auto pump = [&] {
    while (lcm.handleTimeout(0) > 0) {
    }
  };
  rec.mark_look();
  CHECK_THAT(rec.error(), Catch::Contains("arm status"));
  CHECK_FALSE(rec.cell());
  const Transform X_RF_look = make_transform(rotation_from_euler_zyx({0.2, 0, M_PI}), Vec3(1.1, -0.5, 1.1));
  msgs::publish(lcm, auth, ch.arm_status(), status(0, X_RF_look));  // begins the stream (held)
  msgs::publish(lcm, msgs::BusAuth::insecure(), ch.arm_status(), status(1, X_RF_look * X_FG));  // unsigned: dropped
  pump();
  CHECK_FALSE(rec.has_status());
  msgs::publish(lcm, auth, ch.arm_status(), status(1, X_RF_look));
  pump();
  REQUIRE(rec.has_status());
  rec.mark_look();
  // Four frames around a true pose, +-1 mm and +-0.01 rad: their mean is the truth.
  const Transform X_C1W = make_transform(rotation_from_euler_zyx({0.3, 0, M_PI}), Vec3(0.01, 0.02, 0.45));
  msgs::publish(lcm, auth, ch.features(), features(0, X_C1W, Vec3(0.02, 0.02, 0.45)));  // begins the stream (held)
  for (int k = 0; k < 4; ++k) {
    const double s = k % 2 ? 1 : -1;
    const Transform X = X_C1W * make_transform(rotation_exp(Vec3(0, 0, 0.01 * s)), Vec3(0.001 * s, 0, 0));
    msgs::publish(lcm, auth, ch.features(), features(k + 1, X, Vec3(0.02, 0.02, 0.45 + 0.001 * s)));
  }
  pump();
  CHECK(rec.look_done());
  CHECK_THAT(std::string(rec.cell() ? "" : rec.error()), Catch::Contains("Gb"));
  const Transform X_RF_gb = X_RF_look * make_transform(Mat3::Identity(), Vec3(0, 0, 0.05));
  msgs::publish(lcm, auth, ch.arm_status(), status(2, X_RF_gb));
  pump();
  rec.mark_gb();
  const Transform X_RGa = X_RF_gb * X_FG * make_transform(Mat3::Identity(), Vec3(0.11, 0, 0.3));
  rec.mark_ga(X_RGa);
  const std::optional<TaughtCell> c = rec.cell();
  REQUIRE(c);
  CHECK(c->X_RF_look.isApprox(X_RF_look, 1e-12));
  CHECK((c->q_look[5] - 0.5) == Approx(0).margin(1e-12));
  CHECK((c->X_C1W.translation() - X_C1W.translation()).norm() < 1e-12);
  CHECK(rotation_distance(c->X_C1W.linear(), X_C1W.linear()) < 1e-6);
  REQUIRE(c->p_C1.size() == 1);  // id 3 was seen once: left out
  CHECK(c->point_ids[0] == 16);
  CHECK((c->p_C1[0] - Vec3(0.02, 0.02, 0.45)).norm() < 1e-12);
  CHECK(c->X_RGb.isApprox(X_RF_gb * X_FG, 1e-12));
  CHECK(c->X_RGa.isApprox(X_RGa, 1e-12));
}
