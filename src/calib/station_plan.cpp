#include "vgrip/calib/station_plan.hpp"
#include "vgrip/geometry/units.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

namespace vgrip {

namespace {
constexpr double kGoldenAngle = 2.39996322972865332;  // pi (3 - sqrt 5)
}  // namespace

Transform board_view(const ChessboardTarget& t, double tilt, double azimuth, double roll, double distance) {
  if (!(std::abs(tilt) < 80 * kDeg) || !std::isfinite(azimuth) || !std::isfinite(roll) || !(distance > 0))
    throw std::invalid_argument("board view: tilt under 80 deg, finite angles, distance > 0");
  const Vec3 centre(0.5 * (t.cols - 1) * t.square, 0.5 * (t.rows - 1) * t.square, 0.0);
  // From the centre to the camera, on the board's -z side (its front: z points into the board, as
  // OpenCV's chessboard detectors number the corners).
  const Vec3 dir(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), -std::cos(tilt));
  const Vec3 z = -dir;
  // Roll 0: the camera's x is the board's x as it sees it, so the board's rows run level across the image
  // and corner 0 is top left (below 80 deg of tilt x never runs near the axis).
  const Vec3 x = (Vec3::UnitX() - Vec3::UnitX().dot(z) * z).normalized();
  Mat3 R_TC;
  R_TC.col(0) = x;
  R_TC.col(1) = z.cross(x);
  R_TC.col(2) = z;
  const Transform X_TC = make_transform(R_TC * Eigen::AngleAxisd(roll, Vec3::UnitZ()).toRotationMatrix(), centre + distance * dir);
  return X_TC.inverse();
}

std::vector<Transform> plan_board_views(const ChessboardTarget& target, const std::map<std::string, PinholeCamera>& cameras,
                                        const std::map<std::string, Transform>& X_C1C, const StationPlanOptions& opt) {
  if (opt.stations < 1 || !(opt.distance > 0) || !(opt.depth_spread >= 0 && opt.depth_spread < 1) ||
      !(opt.max_tilt_deg >= 0 && opt.max_tilt_deg < 80) || !(opt.max_roll_deg >= 0 && opt.max_roll_deg <= 180))
    throw std::invalid_argument("station plan: stations >= 1, distance > 0, depth spread in [0, 1), tilt in [0, 80) deg, roll in [0, 180] deg");
  if (target.cols < 2 || target.rows < 2 || !(target.square > 0)) throw std::invalid_argument("station plan: a board of at least 2x2 corners");
  if (!cameras.count("C1")) throw std::invalid_argument("station plan: needs camera C1");
  for (const auto& [name, cam] : cameras)
    if (!X_C1C.count(name)) throw std::invalid_argument("station plan: no pose in C1 for camera " + name);
  // The inner corners and half of each outer square beyond them: what a detector needs to see.
  std::vector<Vec3> corners;
  for (int j = -1; j <= 2 * target.rows - 1; ++j)
    for (int i = -1; i <= 2 * target.cols - 1; ++i) corners.emplace_back(0.5 * i * target.square, 0.5 * j * target.square, 0.0);
  std::vector<Transform> views;
  for (int i = 0; i < opt.stations; ++i) {
    const double az = kGoldenAngle * i;
    const double roll = opt.max_roll_deg * kDeg * ((i % 3) - 1);
    const double depth = opt.depth_spread * std::cos(2.0 * M_PI * (i % 5) / 5.0);
    std::string blind;
    bool placed = false;
    double dist = opt.distance;
    for (double shrink = 1.0; shrink > 0.1 && !placed; shrink *= 0.97) {
      // Pulled in: less tilt and roll, and a near view no nearer than it must (the board looms there).
      dist = opt.distance * (1.0 + (depth < 0 ? shrink : 1.0) * depth);
      const Transform X_C1T = board_view(target, shrink * opt.max_tilt_deg * kDeg, az, shrink * roll, dist);
      placed = true;
      for (const auto& [name, cam] : cameras) {
        const Transform X_CT = X_C1C.at(name).inverse() * X_C1T;
        for (const Vec3& p : corners) {
          const auto u = cam.project(X_CT * p);
          if (!u || !cam.in_image(*u, 2.0)) {
            placed = false;
            blind = name;
            break;
          }
        }
        if (!placed) break;
      }
      if (placed) views.push_back(X_C1T);
    }
    if (!placed)
      throw std::runtime_error("station plan: station " + std::to_string(i + 1) + ": camera " + blind + " cannot see the board's corners and half a square around them at " +
                               std::to_string(dist) + " m, even with tilt and roll cut to a tenth");
  }
  return views;
}

std::vector<Transform> plan_stations(const ChessboardTarget& target, const std::map<std::string, PinholeCamera>& cameras,
                                     const std::map<std::string, Transform>& hand, const Transform& board, bool eye_to_hand,
                                     const StationPlanOptions& opt) {
  if (!hand.count("C1")) throw std::invalid_argument("station plan: needs camera C1's hand-eye frame");
  std::map<std::string, Transform> X_C1C;
  for (const auto& [cam, X] : hand) X_C1C[cam] = hand.at("C1").inverse() * X;
  std::vector<Transform> X_RF;
  for (const Transform& X_C1T : plan_board_views(target, cameras, X_C1C, opt))
    X_RF.push_back(eye_to_hand ? hand.at("C1") * X_C1T * board.inverse() : board * X_C1T.inverse() * hand.at("C1").inverse());
  return X_RF;
}

std::vector<Transform> plan_intrinsic_views(const ChessboardTarget& target, const PinholeCamera& cam,
                                            const IntrinsicsPlanOptions& opt) {
  if (opt.views < 1 || !(opt.max_tilt_deg >= 0 && opt.max_tilt_deg < 80) || !(opt.fill > 0 && opt.fill < 1))
    throw std::invalid_argument("intrinsics plan: views >= 1, tilt in [0, 80) deg, fill in (0, 1)");
  if (target.cols < 2 || target.rows < 2 || !(target.square > 0)) throw std::invalid_argument("intrinsics plan: a board of at least 2x2 corners");
  cam.validate();
  std::vector<Vec3> outline;  // the inner corners and half of each outer square beyond them
  for (int j = -1; j <= 2 * target.rows - 1; ++j)
    for (int i = -1; i <= 2 * target.cols - 1; ++i) outline.emplace_back(0.5 * i * target.square, 0.5 * j * target.square, 0.0);
  const double width_m = (target.cols + 1) * target.square;
  const double distance = cam.intr.fx * width_m / (opt.fill * cam.width);
  // Image positions as fractions: the centre, the four corners, the four edge midpoints.
  const double at[9][2] = {{0.5, 0.5}, {0.2, 0.2}, {0.8, 0.2}, {0.8, 0.8}, {0.2, 0.8}, {0.5, 0.2}, {0.8, 0.5}, {0.5, 0.8}, {0.2, 0.5}};
  std::vector<Transform> views;
  for (int i = 0; i < opt.views; ++i) {
    const double tilt = i == 0 ? 0.0 : opt.max_tilt_deg * kDeg;
    const double az = (i % 4) * M_PI / 2;
    const double roll = 15 * kDeg * ((i % 3) - 1);
    const int k = i == 0 ? 0 : (i - 1) % 9;
    bool placed = false;
    for (double shrink = 1.0; shrink > 0.05 && !placed; shrink *= 0.97) {
      const Vec2 px(cam.width * (0.5 + shrink * (at[k][0] - 0.5)), cam.height * (0.5 + shrink * (at[k][1] - 0.5)));
      const auto ray = cam.ray(px);
      if (!ray) continue;
      // Turn the camera's axis onto the ray: the board's centre then lies on it at `distance`.
      const Mat3 R = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), *ray).toRotationMatrix();
      const Transform X_CT = make_transform(R, Vec3::Zero()) * board_view(target, shrink * tilt, az, roll, distance);
      placed = true;
      for (const Vec3& p : outline) {
        const auto u = cam.project(X_CT * p);
        if (!u || !cam.in_image(*u, 2.0)) {
          placed = false;
          break;
        }
      }
      if (placed) views.push_back(X_CT);
    }
    if (!placed)
      throw std::runtime_error("intrinsics plan: view " + std::to_string(i + 1) + ": the board with half a square around it does not fit the image at " +
                               std::to_string(distance) + " m; lower --intrinsics-fill");
  }
  return views;
}

std::vector<Transform> plan_intrinsic_stations(const ChessboardTarget& target, const PinholeCamera& camera, const Transform& hand,
                                               const Transform& board, bool eye_to_hand, const IntrinsicsPlanOptions& opt) {
  std::vector<Transform> X_RF;
  for (const Transform& X_CT : plan_intrinsic_views(target, camera, opt))
    X_RF.push_back(eye_to_hand ? hand * X_CT * board.inverse() : board * X_CT.inverse() * hand.inverse());
  return X_RF;
}

}  // namespace vgrip
