#include "demo_drawing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace vgrip::demo::draw {
using namespace vgrip::sim;  // draws the simulated cell


namespace {
cv::Point pt(const Vec2& p) { return cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))); }

std::string tick_label(double v) {
  char b[32];
  std::snprintf(b, sizeof b, std::abs(v) >= 100 || v == std::floor(v) ? "%.0f" : "%.2g", v);
  return b;
}

double nice_step(double range) {
  const double raw = range / 5, mag = std::pow(10.0, std::floor(std::log10(raw))), f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}
}  // namespace

void plot(const std::string& path, const std::string& title, const std::string& xlabel, const std::string& ylabel,
          const std::vector<Series>& series, double y_max) {
  const int W = 900, H = 480, L = 70, R = 20, T = 40, B = 50;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double x0 = 1e300, x1 = -1e300, y1 = 0;
  for (const Series& s : series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]);
      if (std::isfinite(s.y[i])) y1 = std::max(y1, s.y[i]);
    }
  if (!(x1 > x0)) x0 = 0, x1 = 1;
  if (y_max > 0) y1 = y_max;
  if (!(y1 > 0)) y1 = 1;
  const double y0 = 0;
  const auto X = [&](double x) { return L + (x - x0) / (x1 - x0) * (W - L - R); };
  const auto Y = [&](double y) { return H - B - (std::min(y, y1) - y0) / (y1 - y0) * (H - T - B); };
  const cv::Scalar grey(200, 200, 200), black(0, 0, 0);
  for (double v = 0, st = nice_step(y1 - y0); v <= y1 + 1e-12; v += st) {
    cv::line(img, cv::Point(L, static_cast<int>(Y(v))), cv::Point(W - R, static_cast<int>(Y(v))), grey);
    cv::putText(img, tick_label(v), cv::Point(8, static_cast<int>(Y(v)) + 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, black);
  }
  const double sx = nice_step(x1 - x0);
  for (double v = std::ceil(x0 / sx) * sx; v <= x1 + 1e-12; v += sx) {
    cv::line(img, cv::Point(static_cast<int>(X(v)), T), cv::Point(static_cast<int>(X(v)), H - B), grey);
    cv::putText(img, tick_label(v), cv::Point(static_cast<int>(X(v)) - 10, H - B + 16), cv::FONT_HERSHEY_SIMPLEX, 0.4, black);
  }
  cv::rectangle(img, cv::Point(L, T), cv::Point(W - R, H - B), black);
  for (const Series& s : series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      const cv::Point p(static_cast<int>(X(s.x[i])), static_cast<int>(Y(s.y[i])));
      if (s.points) {
        cv::circle(img, p, 3, s.colour, cv::FILLED);
      } else if (i > 0 && std::isfinite(s.y[i - 1]) && s.x[i] - s.x[i - 1] < 0.2 * (x1 - x0) / 10) {
        cv::line(img, cv::Point(static_cast<int>(X(s.x[i - 1])), static_cast<int>(Y(s.y[i - 1]))), p, s.colour, 1,
                 cv::LINE_AA);
      }
    }
  }
  for (std::size_t k = 0; k < series.size(); ++k) {
    const int y = T + 18 + 18 * static_cast<int>(k);
    cv::line(img, cv::Point(W - R - 230, y - 4), cv::Point(W - R - 205, y - 4), series[k].colour, 2);
    cv::putText(img, series[k].label, cv::Point(W - R - 200, y), cv::FONT_HERSHEY_SIMPLEX, 0.45, black);
  }
  cv::putText(img, title, cv::Point(L, 25), cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
  cv::putText(img, xlabel, cv::Point(W / 2 - 40, H - 12), cv::FONT_HERSHEY_SIMPLEX, 0.45, black);
  cv::putText(img, ylabel, cv::Point(8, T - 8), cv::FONT_HERSHEY_SIMPLEX, 0.45, black);
  cv::imwrite(path, img);
}

cv::Mat to_bgr(const GrayImage& g) {
  cv::Mat m(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(g.pixels.data()));
  cv::Mat out;
  cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  return out;
}

namespace {
/// The corners of a box of `size` centred at W, in the frame X maps W into; corner i has the signs of
/// its bits (x: bit 0, y: bit 1, z: bit 2), so an edge joins two corners one bit apart.
std::array<Vec3, 8> box_corners(const Transform& X, const Vec3& size) {
  std::array<Vec3, 8> c;
  for (int i = 0; i < 8; ++i)
    c[static_cast<std::size_t>(i)] =
        X * Vec3((i & 1 ? 0.5 : -0.5) * size.x(), (i & 2 ? 0.5 : -0.5) * size.y(), (i & 4 ? 0.5 : -0.5) * size.z());
  return c;
}

template <class F>
void for_box_edges(const std::array<Vec3, 8>& c, F f) {
  for (std::size_t a = 0; a < 8; ++a)
    for (std::size_t b = a + 1; b < 8; ++b)
      if (const std::size_t d = a ^ b; d == 1 || d == 2 || d == 4) f(c[a], c[b]);
}
}  // namespace

void box_edges(cv::Mat& img, const PinholeCamera& cam, const Transform& X_CW, const Vec3& size, const cv::Scalar& colour,
               int thickness) {
  for_box_edges(box_corners(X_CW, size), [&](const Vec3& a, const Vec3& b) {
    if (a.z() <= 0.01 || b.z() <= 0.01) return;
    const auto pa = cam.project(a), pb = cam.project(b);
    if (pa && pb) cv::line(img, pt(*pa), pt(*pb), colour, thickness, cv::LINE_AA);
  });
}

void cross(cv::Mat& img, const Vec2& p, const cv::Scalar& colour, int r) {
  cv::line(img, pt(p) + cv::Point(-r, -r), pt(p) + cv::Point(r, r), colour, 1, cv::LINE_AA);
  cv::line(img, pt(p) + cv::Point(-r, r), pt(p) + cv::Point(r, -r), colour, 1, cv::LINE_AA);
}

void circle(cv::Mat& img, const Vec2& p, const cv::Scalar& colour, int r) { cv::circle(img, pt(p), r, colour, 1, cv::LINE_AA); }

void text(cv::Mat& img, const std::string& s, int x, int y, const cv::Scalar& colour, double scale) {
  cv::putText(img, s, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, s, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

OverviewCamera::OverviewCamera(int width, int height) {
  cam.width = width;
  cam.height = height;
  cam.intr = {0.9 * width, 0.9 * width, 0, 0.5 * width, 0.5 * height};
  // From across the belt, in front of the robot and to its right: arm, belt and parts side by side.
  const Vec3 eye(3.6, -2.4, 2.4), at(0.8, 0.2, 0.6);
  const Vec3 z = (at - eye).normalized(), x = z.cross(Vec3::UnitZ()).normalized(), y = z.cross(x);
  Transform X_RV = Transform::Identity();
  X_RV.linear().col(0) = x;
  X_RV.linear().col(1) = y;
  X_RV.linear().col(2) = z;
  X_RV.translation() = eye;
  X_VR = X_RV.inverse();
}

std::optional<Vec2> OverviewCamera::project(const Vec3& p_R) const {
  const Vec3 p = X_VR * p_R;
  if (p.z() < 0.05) return std::nullopt;
  return cam.project(p);
}

void OverviewCamera::line(cv::Mat& img, const Vec3& a, const Vec3& b, const cv::Scalar& colour, int thickness) const {
  const auto pa = project(a), pb = project(b);
  if (pa && pb) cv::line(img, pt(*pa), pt(*pb), colour, thickness, cv::LINE_AA);
}

void OverviewCamera::belt(cv::Mat& img, const BeltConfig& b) const {
  const Vec3 d = b.direction.normalized(), s = Vec3::UnitZ().cross(d);
  const Vec3 c[4] = {b.centre - 0.5 * b.length * d - 0.5 * b.width * s, b.centre + 0.5 * b.length * d - 0.5 * b.width * s,
                     b.centre + 0.5 * b.length * d + 0.5 * b.width * s, b.centre - 0.5 * b.length * d + 0.5 * b.width * s};
  std::vector<cv::Point> poly;
  for (const Vec3& p : c)
    if (const auto q = project(p)) poly.push_back(pt(*q));
  if (poly.size() == 4) cv::fillConvexPoly(img, poly, cv::Scalar(70, 70, 70), cv::LINE_AA);
  for (int i = 0; i < 4; ++i) line(img, c[i], c[(i + 1) % 4], cv::Scalar(160, 160, 160));
}

void OverviewCamera::box(cv::Mat& img, const Transform& X_RW, const Vec3& size, const cv::Scalar& colour, int thickness) const {
  for_box_edges(box_corners(X_RW, size), [&](const Vec3& a, const Vec3& b) { line(img, a, b, colour, thickness); });
}

void OverviewCamera::arm(cv::Mat& img, const ArmModel& model, const Joints& q, const Transform& X_FG) const {
  const std::array<Transform, 7> f = model.link_frames(q);
  const cv::Scalar orange(0, 140, 255);
  line(img, Vec3::Zero(), f[0].translation(), orange, 8);
  for (int i = 0; i + 1 < 7; ++i) line(img, f[i].translation(), f[i + 1].translation(), orange, i < 3 ? 7 : 4);
  const Transform X_RG = f[6] * X_FG;
  line(img, f[6].translation(), X_RG.translation(), cv::Scalar(200, 200, 200), 3);
  const Vec3 jaw = X_RG.linear().col(0) * 0.05;
  line(img, X_RG.translation() - jaw, X_RG.translation() + jaw, cv::Scalar(230, 230, 230), 2);
}

void OverviewCamera::frame(cv::Mat& img, const Transform& X_RA, double length, int thickness) const {
  const Vec3 o = X_RA.translation();
  line(img, o, o + length * X_RA.linear().col(0), cv::Scalar(0, 0, 255), thickness);
  line(img, o, o + length * X_RA.linear().col(1), cv::Scalar(0, 255, 0), thickness);
  line(img, o, o + length * X_RA.linear().col(2), cv::Scalar(255, 0, 0), thickness);
}

}  // namespace vgrip::demo::draw
