#include "vgrip/bench/math_bench.hpp"

#include <Eigen/Geometry>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <random>

#include "timing.hpp"
#include "vgrip/bench/calib_bench.hpp"
#include "vgrip/bench/lcm_bench.hpp"
#include "vgrip/bench/conveyor_bench.hpp"
#include "vgrip/bench/rsi_bench.hpp"
#include "vgrip/bench/sim_bench.hpp"
#include "vgrip/bench/tracker_bench.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/grip/grip.hpp"
#include "vgrip/pose/absolute_orientation.hpp"
#include "vgrip/pose/pnp.hpp"
#include "vgrip/stereo/triangulator.hpp"

namespace vgrip::bench {

namespace {

// The chapter's rig: 640x480, 16 mm lens on 7.4 um pixels (fx about 2160 px), 220 mm baseline.
StereoRig make_rig() {
  StereoRig rig;
  rig.c1.width = rig.c2.width = 640;
  rig.c1.height = rig.c2.height = 480;
  rig.c1.intr = {2160, 2158, 0.5, 321.3, 242.1};
  rig.c2.intr = {2163, 2161, 0.0, 318.7, 239.4};
  rig.c1.dist = {-0.21, 0.15, 1e-3, -5e-4, 0.02};
  rig.c2.dist = {-0.19, 0.11, -8e-4, 3e-4, 0.0};
  // Camera 2 sits 220 mm to the side and is turned to look at the object 0.4 m ahead.
  rig.X_C1C2 = make_transform(rotation_from_euler_zyx({0.01, -0.50, 0.005}), Vec3(0.22, 0.0, 0.03));
  return rig;
}

cv::Mat cv_K(const PinholeCamera& c) {
  return (cv::Mat_<double>(3, 3) << c.intr.fx, c.intr.skew, c.intr.cx, 0, c.intr.fy, c.intr.cy, 0, 0, 1);
}
cv::Mat cv_D(const PinholeCamera& c) {
  return (cv::Mat_<double>(1, 5) << c.dist.k1, c.dist.k2, c.dist.p1, c.dist.p2, c.dist.k3);
}

struct Scene {
  StereoRig rig = make_rig();
  std::vector<Vec3> p_W;   // model points
  Transform X_C1W;         // true object pose
  std::vector<Vec3> p_C1;  // points in camera 1
  std::vector<Vec2> px1, px2, xn1, xn2;
};

Scene make_scene(int n, unsigned seed) {
  Scene s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.03, 0.03);
  std::normal_distribution<double> noise(0.0, 0.5);
  // Object 0.4 m in front of camera 1, where camera 2 looks too.
  s.X_C1W = make_transform(rotation_from_euler_zyx({0.3, -0.2, 0.1}), Vec3(0.005, 0.0, 0.40));
  const Transform X_C2C1 = s.rig.X_C1C2.inverse();
  while (static_cast<int>(s.p_W.size()) < n) {
    const Vec3 p(u(rng), u(rng), 0.3 * u(rng));
    const Vec3 p1 = s.X_C1W * p, p2 = X_C2C1 * p1;
    const auto a = s.rig.c1.project(p1), b = s.rig.c2.project(p2);
    if (!a || !b || !s.rig.c1.in_image(*a) || !s.rig.c2.in_image(*b)) continue;
    s.p_W.push_back(p);
    s.p_C1.push_back(p1);
    s.px1.push_back(*a + Vec2(noise(rng), noise(rng)));
    s.px2.push_back(*b + Vec2(noise(rng), noise(rng)));
    s.xn1.push_back(*s.rig.c1.undistort(s.px1.back()));
    s.xn2.push_back(*s.rig.c2.undistort(s.px2.back()));
  }
  return s;
}

std::vector<cv::Point2d> to_cv(const std::vector<Vec2>& v) {
  std::vector<cv::Point2d> o;
  for (const Vec2& p : v) o.emplace_back(p.x(), p.y());
  return o;
}
std::vector<cv::Point3d> to_cv(const std::vector<Vec3>& v) {
  std::vector<cv::Point3d> o;
  for (const Vec3& p : v) o.emplace_back(p.x(), p.y(), p.z());
  return o;
}

cv::Mat projection_C2C1(const StereoRig& rig) {
  const Transform X = rig.X_C1C2.inverse();
  cv::Mat P(3, 4, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) P.at<double>(r, c) = X.linear()(r, c);
    P.at<double>(r, 3) = X.translation()[r];
  }
  return P;
}

// One benchmark pair: the vgrip routine and its peer, each returning a value folded into a sink,
// with the number of items per call so rows are per point where the name says so.
struct Case {
  std::string name;
  std::function<double()> fn;
  std::string peer;
  std::function<double()> peer_fn;
  int items = 1;
};

}  // namespace

std::vector<BenchRow> run_math_bench(const MathBenchOptions& opt) {
  const Scene s100 = make_scene(100, 1);
  const Scene s10 = make_scene(10, 2);
  const StereoRig& rig = s100.rig;
  const StereoTriangulator tri(rig);
  const cv::Mat D1 = cv_D(rig.c1), K2noskew = cv_K(rig.c2), D2 = cv_D(rig.c2);
  const cv::Mat P1 = cv::Mat::eye(3, 4, CV_64F), P2 = projection_C2C1(rig);
  const auto cv_p_C1 = to_cv(s100.p_C1);
  const auto cv_px1 = to_cv(s100.px1);
  const auto cv_xn1 = to_cv(s100.xn1), cv_xn2 = to_cv(s100.xn2);
  const cv::Mat zero3 = cv::Mat::zeros(3, 1, CV_64F);
  const cv::Mat K1noskew = (cv::Mat_<double>(3, 3) << rig.c1.intr.fx, 0, rig.c1.intr.cx, 0, rig.c1.intr.fy,
                            rig.c1.intr.cy, 0, 0, 1);

  std::vector<Case> cases;
  cases.push_back({"project (per point)",
                   [&] {
                     double a = 0;
                     for (const Vec3& p : s100.p_C1) a += rig.c1.project(p)->x();
                     return a;
                   },
                   "cv::projectPoints",
                   [&] {
                     std::vector<cv::Point2d> out;
                     cv::projectPoints(cv_p_C1, zero3, zero3, K1noskew, D1, out);
                     return out[0].x;
                   },
                   100});
  cases.push_back({"undistort (per point, to 1e-12)",
                   [&] {
                     double a = 0;
                     for (const Vec2& p : s100.px1) a += rig.c1.undistort(p)->x();
                     return a;
                   },
                   "cv::undistortPoints (default 5 iter)",
                   [&] {
                     std::vector<cv::Point2d> out;
                     cv::undistortPoints(cv_px1, out, K1noskew, D1);
                     return out[0].x;
                   },
                   100});
  for (TriangulationMethod m : {TriangulationMethod::Linear, TriangulationMethod::Midpoint, TriangulationMethod::Optimal}) {
    TriangulationOptions to;
    to.method = m;
    cases.push_back({std::string("triangulate ") + to_string(m) + " (per point)",
                     [&, to] {
                       double a = 0;
                       for (std::size_t i = 0; i < s100.xn1.size(); ++i)
                         a += tri.from_normalized(s100.xn1[i], s100.xn2[i], to).p_C1.z();
                       return a;
                     },
                     "cv::triangulatePoints",
                     [&] {
                       cv::Mat X;
                       cv::triangulatePoints(P1, P2, cv_xn1, cv_xn2, X);
                       return X.at<double>(2, 0);
                     },
                     100});
  }
  for (AbsoluteOrientationMethod m :
       {AbsoluteOrientationMethod::Horn, AbsoluteOrientationMethod::Svd, AbsoluteOrientationMethod::ThreePoint}) {
    AbsoluteOrientationOptions ao;
    ao.method = m;
    const auto cv_W = to_cv(s10.p_W), cv_C = to_cv(s10.p_C1);
    cases.push_back({std::string("absolute orientation ") + to_string(m) + " n=10",
                     [&, ao] { return absolute_orientation(s10.p_C1, s10.p_W, ao).X.translation().x(); },
                     "cv::estimateAffine3D (Umeyama, rigid)",
                     [cv_W, cv_C] { return cv::estimateAffine3D(cv_W, cv_C).at<double>(0, 3); }, 1});
  }
  auto pnp_scenes = std::make_shared<std::vector<Scene>>();
  for (int n : {4, 10, 100}) pnp_scenes->push_back(make_scene(n, 10 + n));
  for (const Scene& sc : *pnp_scenes) {
    const auto obj = to_cv(sc.p_W);
    const auto img = to_cv(sc.px1);
    cases.push_back({"pnp sqpnp+LM+cov n=" + std::to_string(sc.p_W.size()),
                     [&sc, &rig] { return solve_pnp(rig.c1, sc.p_W, sc.px1).fit.X.translation().z(); },
                     "cv::solvePnP SQPNP + solvePnPRefineLM",
                     [obj, img, K1noskew, D1] {
                       cv::Mat r, t;
                       cv::solvePnP(obj, img, K1noskew, D1, r, t, false, cv::SOLVEPNP_SQPNP);
                       cv::solvePnPRefineLM(obj, img, K1noskew, D1, r, t);
                       return t.at<double>(2);
                     },
                     1});
  }
  // Full pose update of one sample: undistort 2x10 points, triangulate, Horn, X_GpGb by (15a), A,B,C.
  TaughtGrip taught;
  taught.X_C1G = make_transform(rotation_from_euler_zyx({0.1, 0.0, 0.0}), Vec3(0.05, -0.08, 0.12));
  taught.X_GGb = make_transform(rotation_from_euler_zyx({0.0, 0.2, 0.0}), Vec3(0.0, 0.0, 0.2));
  taught.X_C1W = s10.X_C1W;
  const Transform X_RGp = make_transform(rotation_from_euler_zyx({1.0, 0.2, 3.0}), Vec3(1.2, -0.03, 0.85));
  const auto cv10_px1 = to_cv(s10.px1), cv10_px2 = to_cv(s10.px2);
  const auto cv10_W = to_cv(s10.p_W);
  cases.push_back({"full pose update n=10 (undistort, triangulate, Horn, 15a, ABC)",
                   [&] {
                     std::vector<Vec3> p(10);
                     for (int i = 0; i < 10; ++i) p[i] = tri.from_pixels(s10.px1[i], s10.px2[i]).p_C1;
                     const PoseFit f = absolute_orientation(p, s10.p_W);
                     const GripTargets g = grip_exterior(taught, f.X, X_RGp);
                     return euler_zyx_from_rotation(g.X_GpGb.linear()).solutions[0].A;
                   },
                   "cv::undistortPoints x2 + triangulatePoints + estimateAffine3D + RQDecomp3x3",
                   [&, cv10_W, cv10_px1, cv10_px2] {
                     std::vector<cv::Point2d> n1, n2;
                     cv::undistortPoints(cv10_px1, n1, K1noskew, D1);
                     cv::undistortPoints(cv10_px2, n2, K2noskew, D2);
                     cv::Mat X;
                     cv::triangulatePoints(P1, P2, n1, n2, X);
                     std::vector<cv::Point3d> C;
                     for (int i = 0; i < 10; ++i)
                       C.emplace_back(X.at<double>(0, i) / X.at<double>(3, i), X.at<double>(1, i) / X.at<double>(3, i),
                                      X.at<double>(2, i) / X.at<double>(3, i));
                     const cv::Mat A = cv::estimateAffine3D(cv10_W, C);
                     Transform T = Transform::Identity();
                     for (int r = 0; r < 3; ++r)
                       for (int c = 0; c < 4; ++c) T.matrix()(r, c) = A.at<double>(r, c);
                     const Transform G = taught.X_C1G.inverse() * T * taught.X_C1W.inverse() * taught.X_C1G * taught.X_GGb;
                     cv::Matx33d R, Rm, Qm;
                     for (int r = 0; r < 3; ++r)
                       for (int c = 0; c < 3; ++c) R(r, c) = G.linear()(r, c);
                     const cv::Vec3d e = cv::RQDecomp3x3(R, Rm, Qm);
                     return e[0];
                   },
                   1});

  std::vector<BenchRow> rows;
  int k = 0;
  for (const Case& c : cases) {
    ++k;
    if (opt.progress)
      std::fprintf(stderr, "bench math [%2d/%zu] %s\n", k, cases.size(), c.name.c_str());
    const double a = time_per_call_ns(c.fn, opt.min_time_s) / c.items;
    const double b = time_per_call_ns(c.peer_fn, opt.min_time_s) / c.items;
    rows.push_back({c.name, a, c.peer, b});
  }
  return rows;
}

void add_bench_command(CLI::App& app, int& exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks");
  bench->require_subcommand(1);
  add_calib_bench(*bench, exit_code);
  add_lcm_bench(*bench, exit_code);
  add_sim_bench(*bench, exit_code);
  add_rsi_bench(*bench, exit_code);
  add_conveyor_bench(*bench, exit_code);
  add_tracker_bench(*bench, exit_code);
  CLI::App* math = bench->add_subcommand("math", "Time the math core next to OpenCV/Eigen peers, same run");
  auto opt = std::make_shared<MathBenchOptions>();
  auto json = std::make_shared<bool>(false);
  math->add_flag("--json", *json, "print rows as a JSON list");
  math->add_option("--min-time", opt->min_time_s, "seconds per measurement (5 repeats, median)")->check(CLI::PositiveNumber);
  math->callback([opt, json, &exit_code] {
    const std::vector<BenchRow> rows = run_math_bench(*opt);
    if (*json) {
      nlohmann::json j = nlohmann::json::array();
      for (const BenchRow& r : rows)
        j.push_back({{"name", r.name}, {"ns_per_call", r.ns_per_call}, {"peer", r.peer}, {"peer_ns_per_call", r.peer_ns_per_call}});
      std::cout << j.dump(1) << "\n";
    } else {
      std::cout << std::left << std::setw(66) << "routine" << std::right << std::setw(12) << "vgrip ns"
                << std::setw(12) << "peer ns" << std::setw(10) << "speedup" << "  peer\n";
      for (const BenchRow& r : rows)
        std::cout << std::left << std::setw(66) << r.name << std::right << std::fixed << std::setprecision(1)
                  << std::setw(12) << r.ns_per_call << std::setw(12) << r.peer_ns_per_call << std::setw(9)
                  << std::setprecision(2) << r.peer_ns_per_call / r.ns_per_call << "x  " << r.peer << "\n";
    }
    exit_code = 0;
  });
}

}  // namespace vgrip::bench
