// Pictures of a demo run, drawn with OpenCV: line plots, camera views with overlays, and the cell
// from a fixed virtual camera for the overview video. Private to the demo library.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "vgrip/camera/camera.hpp"
#include "vgrip/camera/image.hpp"
#include "vgrip/robot/arm_model.hpp"
#include "vgrip/sim/world.hpp"

namespace vgrip::demo::draw {

struct Series {
  std::string label;
  cv::Scalar colour;
  std::vector<double> x, y;
  bool points = false;  ///< markers instead of a line
};

/// A line plot with axes, ticks, a legend and a title, written as PNG.
void plot(const std::string& path, const std::string& title, const std::string& xlabel, const std::string& ylabel,
          const std::vector<Series>& series, double y_max = 0);

cv::Mat to_bgr(const GrayImage& img);
/// The 12 edges of a box of `size` centred at W, seen from camera C (X_CW), drawn when in front of it.
void box_edges(cv::Mat& img, const PinholeCamera& cam, const Transform& X_CW, const Vec3& size, const cv::Scalar& colour,
               int thickness = 1);
void cross(cv::Mat& img, const Vec2& px, const cv::Scalar& colour, int r = 4);
void circle(cv::Mat& img, const Vec2& px, const cv::Scalar& colour, int r = 4);
void text(cv::Mat& img, const std::string& s, int x, int y, const cv::Scalar& colour = {255, 255, 255}, double scale = 0.5);

/// The cell seen from a fixed virtual camera.
struct OverviewCamera {
  PinholeCamera cam;
  Transform X_VR;  ///< robot base in the virtual camera
  OverviewCamera(int width, int height);
  std::optional<Vec2> project(const Vec3& p_R) const;
  void line(cv::Mat& img, const Vec3& a_R, const Vec3& b_R, const cv::Scalar& colour, int thickness = 1) const;
  void belt(cv::Mat& img, const sim::BeltConfig& b) const;
  void box(cv::Mat& img, const Transform& X_RW, const Vec3& size, const cv::Scalar& colour, int thickness = 1) const;
  void arm(cv::Mat& img, const ArmModel& model, const Joints& q, const Transform& X_FG) const;
  void frame(cv::Mat& img, const Transform& X_RA, double length, int thickness = 2) const;
};

}  // namespace vgrip::demo::draw
