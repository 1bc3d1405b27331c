// Fig. 11 and Fig. 12 of the chapter redrawn from an experiment's result (OpenCV, PNG).
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "vgrip/verify/report.hpp"

namespace vgrip {

namespace {
const char* kCoord[6] = {"kx [mm]", "ky [mm]", "kz [mm]", "A [deg]", "B [deg]", "C [deg]"};
const cv::Scalar kColour[kVariants] = {{200, 80, 0}, {0, 150, 0}, {0, 0, 210}, {160, 0, 160}, {150, 150, 150}, {60, 60, 60}};

void marker(cv::Mat& img, cv::Point p, int variant) {
  const cv::Scalar c = kColour[variant];
  switch (variant) {
    case 0: cv::rectangle(img, p - cv::Point(3, 3), p + cv::Point(3, 3), c, 1, cv::LINE_AA); break;
    case 1: cv::circle(img, p, 4, c, 1, cv::LINE_AA); break;
    case 2: {
      std::vector<cv::Point> t{p + cv::Point(0, -4), p + cv::Point(4, 3), p + cv::Point(-4, 3)};
      cv::polylines(img, t, true, c, 1, cv::LINE_AA);
      break;
    }
    case 3: cv::drawMarker(img, p, c, cv::MARKER_DIAMOND, 8, 1, cv::LINE_AA); break;
    case 4: cv::drawMarker(img, p, c, cv::MARKER_CROSS, 6, 1, cv::LINE_AA); break;
    default: cv::drawMarker(img, p, c, cv::MARKER_TILTED_CROSS, 6, 1, cv::LINE_AA);
  }
}

void text(cv::Mat& img, const std::string& s, int x, int y, double scale = 0.4) {
  cv::putText(img, s, {x, y}, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
}

}  // namespace

/// Fig. 11: the repeatability error (pose at each vantage point minus the first of its object
/// position) per coordinate (rows) and baseline (columns), the variants as markers.
void write_fig11(const ExperimentResult& r, const std::string& path) {
  const int pw = 360, ph = 150, left = 60, top = 96, gap = 22;
  const int cols = static_cast<int>(r.baselines.size());
  cv::Mat img(top + 6 * (ph + gap) + 40, left + cols * (pw + gap) + 10, CV_8UC3, cv::Scalar(255, 255, 255));
  text(img, "Repeatability error vs the first vantage point of each object position (cf. the chapter's Fig. 11); blue band: the GA's data", 10, 18, 0.45);
  for (int v = 0; v < kVariants; ++v) {
    const int lx = 10 + (v % 3) * 300, ly = 38 + (v / 3) * 18;
    marker(img, {lx + 5, ly}, v);
    text(img, to_string(static_cast<Variant>(v)), lx + 14, ly + 4);
  }
  for (int b = 0; b < cols; ++b) {
    const BaselineResult& br = r.baselines[b];
    int n = 0;
    for (const auto& op : br.ops) n += static_cast<int>(op.vps.size());
    for (int c = 0; c < 6; ++c) {
      const int x0 = left + b * (pw + gap), y0 = top + c * (ph + gap);
      std::vector<std::pair<int, double>> pts[kVariants];
      double lim = 1.5;
      int idx = 0;
      for (const auto& op : br.ops) {
        for (const auto& vp : op.vps) {
          for (int v = 0; v < kVariants; ++v) {
            if (!vp.pose[v].ok() || !op.vps[0].pose[v].ok()) continue;
            double e = vp.pose[v].nlsf.v[c] - op.vps[0].pose[v].nlsf.v[c];
            if (c >= 3) e = std::remainder(e, 360.0);
            pts[v].emplace_back(idx, e);
            lim = std::max(lim, std::min(10.0, 1.1 * std::abs(e)));
          }
          ++idx;
        }
      }
      const auto X = [&](int i) { return x0 + 5 + static_cast<int>((pw - 10) * (i + 0.5) / std::max(1, n)); };
      const auto Y = [&](double e) { return y0 + ph / 2 - static_cast<int>(std::lround(std::clamp(e, -lim, lim) / lim * (ph / 2 - 4))); };
      if (!br.ops.empty())
        cv::rectangle(img, {x0, y0}, {X(static_cast<int>(br.ops[0].vps.size()) - 1) + (pw - 10) / std::max(1, 2 * n), y0 + ph},
                      cv::Scalar(250, 235, 215), cv::FILLED);
      cv::rectangle(img, {x0, y0}, {x0 + pw, y0 + ph}, cv::Scalar(150, 150, 150));
      cv::line(img, {x0, Y(0)}, {x0 + pw, Y(0)}, cv::Scalar(200, 200, 200));
      for (double t : {-1.0, 1.0}) cv::line(img, {x0, Y(t)}, {x0 + pw, Y(t)}, cv::Scalar(120, 120, 230), 1, cv::LINE_AA);
      for (int v = kVariants - 1; v >= 0; --v)
        for (const auto& [i, e] : pts[v]) marker(img, {X(i), Y(e)}, v);
      char lab[64];
      std::snprintf(lab, sizeof lab, "%+.1f", lim);
      text(img, lab, x0 + 3, y0 + 11, 0.35);
      std::snprintf(lab, sizeof lab, "%+.1f", -lim);
      text(img, lab, x0 + 3, y0 + ph - 3, 0.35);
      if (b == 0) text(img, kCoord[c], 4, y0 + ph / 2, 0.38);
      if (c == 0) {
        std::snprintf(lab, sizeof lab, "baseline %.0f mm", br.baseline * 1e3);
        text(img, lab, x0 + pw / 2 - 50, y0 - 6, 0.45);
      }
    }
    text(img, "vantage point (object positions one after another)", left + b * (pw + gap) + 40, top + 6 * (ph + gap) + 10);
  }
  if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write " + path);
}

/// Fig. 12: camera 1 to the object's origin at every vantage point, per baseline.
void write_fig12(const ExperimentResult& r, const std::string& path) {
  const int w = 760, h = 360, left = 60, top = 40, pw = w - left - 20, ph = h - top - 50;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  text(img, "Distance between camera 1 and the object at each vantage point (cf. the chapter's Fig. 12)", 10, 18, 0.45);
  const double lo = 200, hi = 650;
  const auto Y = [&](double d) { return top + ph - static_cast<int>(std::lround((d - lo) / (hi - lo) * ph)); };
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, cv::Scalar(150, 150, 150));
  for (double d : {250.0, 400.0, 600.0}) {
    cv::line(img, {left, Y(d)}, {left + pw, Y(d)}, d == 400 ? cv::Scalar(120, 120, 230) : cv::Scalar(220, 220, 220));
    text(img, std::to_string(static_cast<int>(d)), 20, Y(d) + 4, 0.35);
  }
  text(img, "focus 400 mm", left + pw - 90, Y(400) - 4, 0.35);
  for (std::size_t b = 0; b < r.baselines.size(); ++b) {
    const BaselineResult& br = r.baselines[b];
    std::vector<double> d;
    for (const auto& op : br.ops)
      for (const auto& vp : op.vps) d.push_back(vp.distance_mm);
    for (std::size_t i = 0; i < d.size(); ++i) {
      const cv::Point p(left + 5 + static_cast<int>((pw - 10) * (i + 0.5) / d.size()), Y(d[i]));
      marker(img, p, static_cast<int>(b % 3));
      if (i > 0)
        cv::line(img, {left + 5 + static_cast<int>((pw - 10) * (i - 0.5) / d.size()), Y(d[i - 1])}, p, kColour[b % 3], 1, cv::LINE_AA);
    }
    char lab[64];
    std::snprintf(lab, sizeof lab, "baseline %.0f mm", br.baseline * 1e3);
    marker(img, {left + 10 + static_cast<int>(b) * 160, h - 18}, static_cast<int>(b % 3));
    text(img, lab, left + 20 + static_cast<int>(b) * 160, h - 14);
  }
  text(img, "[mm]", 20, top - 6, 0.35);
  if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write " + path);
}

}  // namespace vgrip
