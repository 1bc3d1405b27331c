#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "support/random.hpp"
#include "vgrip/calib/hand_eye.hpp"
#include "vgrip/geometry/rotation.hpp"

using namespace vgrip;
using vgrip::test::max_abs_diff;

namespace {

constexpr double kDeg = M_PI / 180.0;

// Eye-in-hand stations: X_RF_k X_FC X_CT_k = X_RT, flange orientations spread by `spread_deg`.
std::vector<HandEyeStation> stations(std::mt19937& rng, int n, const Transform& X_FC, const Transform& X_RT,
                                     double spread_deg, double noise_deg = 0, double noise_mm = 0) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<HandEyeStation> out;
  for (int k = 0; k < n; ++k) {
    Transform X_RF = Transform::Identity();
    X_RF.linear() = rotation_from_euler_zyx({spread_deg * kDeg * u(rng), spread_deg * kDeg * u(rng) + M_PI,
                                             spread_deg * kDeg * u(rng)});
    X_RF.translation() = X_RT.translation() + Vec3(0.1 * u(rng), 0.1 * u(rng), 0.5);
    Transform X_CT = (X_RF * X_FC).inverse() * X_RT;
    X_CT.linear() = X_CT.linear() * rotation_exp(noise_deg * kDeg * Vec3(g(rng), g(rng), g(rng)));
    X_CT.translation() += noise_mm * 1e-3 * Vec3(g(rng), g(rng), g(rng));
    out.push_back({X_RF, X_CT});
  }
  return out;
}

Transform opencv_hand_eye(const std::vector<HandEyeStation>& st, cv::HandEyeCalibrationMethod m) {
  std::vector<cv::Mat> Rg, tg, Rc, tc;
  for (const auto& s : st) {
    cv::Mat R1(3, 3, CV_64F), t1(3, 1, CV_64F), R2(3, 3, CV_64F), t2(3, 1, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        R1.at<double>(r, c) = s.X_RF.linear()(r, c);
        R2.at<double>(r, c) = s.X_CT.linear()(r, c);
      }
      t1.at<double>(r) = s.X_RF.translation()[r];
      t2.at<double>(r) = s.X_CT.translation()[r];
    }
    Rg.push_back(R1);
    tg.push_back(t1);
    Rc.push_back(R2);
    tc.push_back(t2);
  }
  cv::Mat R, t;
  cv::calibrateHandEye(Rg, tg, Rc, tc, R, t, m);
  Transform X = Transform::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = R.at<double>(r, c);
    X.translation()[r] = t.at<double>(r);
  }
  return X;
}

const HandEyeMethod kMethods[] = {HandEyeMethod::Tsai, HandEyeMethod::Park, HandEyeMethod::Daniilidis};

}  // namespace

TEST_CASE("closed-form hand-eye agrees with cv::calibrateHandEye and the truth on noise-free data", "[calib]") {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    Transform X_FC = vgrip::test::random_transform(rng, 0.15);
    const Transform X_RT = make_transform(Mat3::Identity(), Vec3(1.2, 0.0, 0.0));
    const auto st = stations(rng, 10, X_FC, X_RT, 30);
    for (HandEyeMethod m : kMethods) {
      const HandEyeResult r = solve_hand_eye(st, m);
      REQUIRE(r.ok());
      CHECK(max_abs_diff(r.X, X_FC) < 1e-9);
      CHECK(r.rot_residual_deg < 1e-7);
      CHECK(r.trans_residual_mm < 1e-6);
    }
    for (auto m : {cv::CALIB_HAND_EYE_TSAI, cv::CALIB_HAND_EYE_PARK})
      CHECK(max_abs_diff(opencv_hand_eye(st, m), solve_hand_eye(st, HandEyeMethod::Park).X) < 1e-6);
  }
}

TEST_CASE("closed-form hand-eye stays accurate on noisy data where OpenCV 4.6 is known to slip", "[calib]") {
  std::mt19937 rng(2);
  const Transform X_FC = make_transform(rotation_from_euler_zyx({1.6, 0.04, -0.03}), Vec3(0.058, -0.112, 0.064));
  const Transform X_RT = make_transform(Mat3::Identity(), Vec3(1.2, 0.0, 0.0));
  double worst_ours = 0, worst_cv_dan = 0;
  for (int trial = 0; trial < 20; ++trial) {
    // Mostly small motions (a few degrees) with 0.05 deg / 0.3 mm camera pose noise.
    auto st = stations(rng, 12, X_FC, X_RT, 6, 0.05, 0.3);
    for (HandEyeMethod m : kMethods) {
      const HandEyeResult r = solve_hand_eye(st, m);
      REQUIRE(r.ok());
      worst_ours = std::max(worst_ours, rotation_distance(r.X.linear(), X_FC.linear()) / kDeg);
    }
    worst_cv_dan = std::max(worst_cv_dan, rotation_distance(opencv_hand_eye(st, cv::CALIB_HAND_EYE_DANIILIDIS).linear(),
                                                            X_FC.linear()) / kDeg);
  }
  INFO("worst rotation error: vgrip " << worst_ours << " deg, OpenCV Daniilidis " << worst_cv_dan << " deg");
  CHECK(worst_ours < 2.0);
}

TEST_CASE("pairs rotating by nearly 180 deg do not break Tsai-Lenz (quaternion signs matched)", "[calib]") {
  std::mt19937 rng(7);
  const Transform X_FC = make_transform(rotation_from_euler_zyx({1.6, 0.04, -0.03}), Vec3(0.058, -0.112, 0.064));
  const Transform X_RT = make_transform(Mat3::Identity(), Vec3(1.2, 0.0, 0.0));
  std::normal_distribution<double> g(0, 1);
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    auto st = stations(rng, 6, X_FC, X_RT, 20, 0.03, 0.2);
    // Add stations turned by 179.9 deg about random axes from the first: their pairs sit on the
    // quaternion sign flip, where noise decides the sign of each rotation's axis.
    for (int k = 0; k < 4; ++k) {
      const Vec3 axis = Vec3(g(rng), g(rng), g(rng)).normalized();
      HandEyeStation s = st[0];
      s.X_RF.linear() = st[0].X_RF.linear() * Eigen::AngleAxisd(179.9 * kDeg, axis).toRotationMatrix();
      s.X_CT = (s.X_RF * X_FC).inverse() * X_RT;
      s.X_CT.linear() = s.X_CT.linear() * rotation_exp(0.03 * kDeg * Vec3(g(rng), g(rng), g(rng)));
      st.push_back(s);
    }
    for (HandEyeMethod m : kMethods) {
      const HandEyeResult r = solve_hand_eye(st, m);
      REQUIRE(r.ok());
      worst = std::max(worst, rotation_distance(r.X.linear(), X_FC.linear()) / kDeg);
    }
  }
  CHECK(worst < 0.2);
}

TEST_CASE("eye-to-hand solves X_RC from a target on the flange", "[calib]") {
  std::mt19937 rng(3);
  const Transform X_RC = make_transform(rotation_from_euler_zyx({2.0, 0.3, M_PI}), Vec3(1.0, 0.4, 1.5));
  const Transform X_FT = make_transform(rotation_from_euler_zyx({0.1, 0.0, 0.0}), Vec3(0.0, 0.02, 0.1));
  std::vector<HandEyeStation> st;
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int k = 0; k < 8; ++k) {
    const Transform X_RF = make_transform(rotation_from_euler_zyx({u(rng), u(rng), u(rng)}), Vec3(1.0 + 0.2 * u(rng), 0.4, 0.8));
    st.push_back({X_RF, X_RC.inverse() * X_RF * X_FT});  // X_CT: the camera sees the target on the flange
  }
  HandEyeOptions o;
  o.eye_to_hand = true;
  for (HandEyeMethod m : kMethods) {
    const HandEyeResult r = solve_hand_eye(st, m, o);
    REQUIRE(r.ok());
    CHECK(max_abs_diff(r.X, X_RC) < 1e-9);
  }
}

TEST_CASE("degenerate station sets are refused with a reason", "[calib]") {
  std::mt19937 rng(4);
  const Transform X_FC = make_transform(Mat3::Identity(), Vec3(0.05, 0, 0.1));
  const Transform X_RT = make_transform(Mat3::Identity(), Vec3(1.2, 0.0, 0.0));
  auto st = stations(rng, 2, X_FC, X_RT, 30);
  CHECK_THAT(solve_hand_eye(st, HandEyeMethod::Tsai).message, Catch::Contains("at least 3"));
  // All rotations about one axis (z): the hand-eye rotation about that axis is not observable.
  std::vector<HandEyeStation> one_axis;
  for (int k = 0; k < 6; ++k) {
    const Transform X_RF = make_transform(Eigen::AngleAxisd(0.3 * k, Vec3::UnitZ()).toRotationMatrix(), Vec3(0.1 * k, 0, 0.5));
    one_axis.push_back({X_RF, (X_RF * X_FC).inverse() * X_RT});
  }
  const HandEyeResult r = solve_hand_eye(one_axis, HandEyeMethod::Park);
  CHECK_FALSE(r.ok());
  CHECK_THAT(r.message, Catch::Contains("non-parallel"));
  st = stations(rng, 5, X_FC, X_RT, 30);
  st[3].X_CT.matrix()(0, 3) = NAN;
  CHECK_THAT(solve_hand_eye(st, HandEyeMethod::Daniilidis).message, Catch::Contains("station 3"));
  CHECK_THROWS_AS(hand_eye_method_from_string("horaud"), std::invalid_argument);
}

TEST_CASE("station diversity names the axis that was not excited", "[calib]") {
  std::vector<Transform> X_RF;
  for (int k = 0; k < 6; ++k)
    X_RF.push_back(make_transform(rotation_from_euler_zyx({0.4 * (k % 3), 0.0, 0.3 * (k / 3)}), Vec3::Zero()));
  const StationDiversity d = station_diversity(X_RF);
  CHECK(d.adequate);  // rotations about z and x: two axes excited, y weakly
  CHECK(std::abs(d.axes.col(0).dot(Vec3::UnitY())) > 0.9);
  CHECK_THAT(d.advice, Catch::Contains("rotations about flange axis"));
  std::vector<Transform> flat;
  for (int k = 0; k < 6; ++k) flat.push_back(make_transform(rotation_from_euler_zyx({0.4 * k, 0, 0}), Vec3::Zero()));
  CHECK_FALSE(station_diversity(flat).adequate);
}
