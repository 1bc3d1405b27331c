#include "demo_pictures.hpp"

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <tuple>

#include "vgrip/msgs/convert.hpp"
#include "vgrip/vision/part_model.hpp"

namespace vgrip::demo {
using namespace vgrip::sim;  // the demo drives the simulated cell


void write_tracked_views(const std::string& path, const SimNodeConfig& sc, const Vec3& part_size, const stereo_image_t& images,
                         const features_t& features, const std::optional<Transform>& X_RW_next) {
  const Transform X_RF = msgs::from_lcm(images.X_RF, "X_RF");
  const Transform X_RC1 = X_RF * sc.rig.X_FC1, X_RC2 = X_RF * sc.rig.X_FC2;
  cv::Mat v1 = draw::to_bgr(msgs::from_lcm(images.c1)), v2 = draw::to_bgr(msgs::from_lcm(images.c2));
  const Transform X_C1W = msgs::from_lcm(features.X_C1W, "X_C1W");
  draw::box_edges(v1, sc.rig.c1, X_C1W, part_size, cv::Scalar(255, 255, 0));
  draw::box_edges(v2, sc.rig.c2, X_RC2.inverse() * X_RC1 * X_C1W, part_size, cv::Scalar(255, 255, 0));
  for (const feature_t& f : features.features) {
    if (f.seen_c1) draw::circle(v1, Vec2(f.px_c1[0], f.px_c1[1]), cv::Scalar(0, 255, 0));
    if (f.seen_c2) draw::circle(v2, Vec2(f.px_c2[0], f.px_c2[1]), cv::Scalar(0, 255, 0));
  }
  if (X_RW_next) {  // tags facing the camera only
    const BoxPartModel m = BoxPartModel::with_tags(part_size, 0, sc.tag_fill, sc.tag_family);
    for (const TagPlacement& tag : m.tags)
      for (auto [cam, X_RC, img] : {std::tuple{&sc.rig.c1, X_RC1, &v1}, std::tuple{&sc.rig.c2, X_RC2, &v2}}) {
        const Transform X_CT = X_RC.inverse() * *X_RW_next * tag.X_WT;
        if (X_CT.linear().col(2).dot(X_CT.translation()) <= 0) continue;  // the tag faces away
        for (const Vec3& c : tag.corners_W()) {
          const Vec3 p = X_RC.inverse() * *X_RW_next * c;
          if (p.z() > 0.05)
            if (auto px = cam->project(p)) draw::cross(*img, *px, cv::Scalar(255, 0, 255));
        }
      }
  }
  draw::text(v1, "camera 1", 10, 20);
  draw::text(v2, "camera 2", 10, 20);
  draw::text(v1, "green: tag corners  cyan: model at tracked pose  magenta: predicted for the next frame", 10, 470, {255, 255, 255}, 0.4);
  cv::Mat both;
  cv::hconcat(v1, v2, both);
  cv::imwrite(path, both);
}

bool OverviewVideo::open(const std::string& path) {
  return writer_.open(path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 10.0, cv::Size(640, 480));
}

void OverviewVideo::frame(double t, const World& world, const SimNodeConfig& sc, const ArmModel& model, const Vec3& part_size,
                          const nodes::PlannerNode* following, const std::string& status) {
  ++next_frame_;
  cv::Mat img(480, 640, CV_8UC3, cv::Scalar(40, 30, 25));
  view_.belt(img, sc.world.belt);
  for (int i = 0; i < world.part_count(); ++i)
    if (!world.part_retired(i)) view_.box(img, world.part_pose(i), part_size, world.held_part() == i ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 220, 255), 2);
  view_.arm(img, model, world.joint_positions(), sc.world.X_FG);
  if (following) {
    for (int k = 0; k < 10; k += 2)
      if (auto a = following->predicted_X_RW(t + 0.1 * k), b = following->predicted_X_RW(t + 0.1 * (k + 1)); a && b)
        view_.line(img, a->translation(), b->translation(), cv::Scalar(255, 0, 255), 2);
    view_.frame(img, following->last_target(), 0.08);
  }
  draw::text(img, status, 10, 22);
  draw::text(img, "magenta: predicted path of the tracked part (1 s)   axes: gripper target", 10, 468, {200, 200, 200}, 0.4);
  writer_.write(img);
}

}  // namespace vgrip::demo
