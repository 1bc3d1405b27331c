#include "tracker_command.hpp"
#include "tag_family_option.hpp"

#include <memory>

#include "cell_files.hpp"
#include "vgrip/calib/calib_file.hpp"
#include "node_runner.hpp"
#include "report_errors.hpp"
#include "vgrip/camera/camera_io.hpp"
#include "vgrip/nodes/tracker_node.hpp"
#include "vgrip/demo/conveyor_demo.hpp"

namespace vgrip::apps {

namespace {
struct TrackerArgs {
  NodeArgs node;
  std::string camera1, camera2, hand_eye;
  std::vector<double> part_size{kCellPartSize.x(), kCellPartSize.y(), kCellPartSize.z()};
  double tag_fill = 0.5;
  int first_tag_id = 0;
  TagFamily tag_family = TagFamily::Tag36h11;
  float quad_decimate = 3.0f;
  bool no_model = false, klt = false, no_roi = false;
  double images_timeout_s = 0.25, rescan_s = 1.0;
};

int run_tracker(const TrackerArgs& a) {
  // Without files, the demo cell's rig and part (what `vgrip demo conveyor --node sim` renders).
  nodes::TrackerNodeConfig cfg = demo::demo_tracker_config(demo::demo_cell(demo::ConveyorDemoConfig{}));
  if (!a.camera1.empty()) cfg.rig.c1 = load_camera(a.camera1);
  if (!a.camera2.empty()) cfg.rig.c2 = load_camera(a.camera2);
  if (!a.hand_eye.empty()) {
    cfg.X_FC1 = load_calib_frame(a.hand_eye, "X_FC1");
    cfg.rig.X_C1C2 = cfg.X_FC1.inverse() * load_calib_frame(a.hand_eye, "X_FC2");
  }
  cfg.model_tracking = !a.no_model;
  cfg.roi.enabled = !a.no_roi;
  cfg.model.klt = a.klt;
  if (a.first_tag_id + 5 >= tag_family_size(a.tag_family))
    throw std::invalid_argument("--first-tag-id " + std::to_string(a.first_tag_id) + ": " + to_string(a.tag_family) + " has ids 0 to " +
                                std::to_string(tag_family_size(a.tag_family) - 1) + ", the part needs six");
  cfg.part = BoxPartModel::with_tags(Vec3(a.part_size[0], a.part_size[1], a.part_size[2]), a.first_tag_id, a.tag_fill, a.tag_family);
  cfg.detector.family = a.tag_family;
  cfg.detector.quad_decimate = a.quad_decimate;
  cfg.channels.prefix = a.node.prefix;
  cfg.images_timeout_us = static_cast<std::int64_t>(a.images_timeout_s * 1e6);
  cfg.rescan_us = static_cast<std::int64_t>(a.rescan_s * 1e6);
  NodeRun r = a.node.run("tracker", cfg.channels, cfg.channels.stereo(), {cfg.channels.features(), cfg.channels.health()});
  cfg.auth = r.key.auth;
  // Live and free-running, the tracker watches the images' silence (in lockstep the simulator paces it).
  auto live_node = std::make_shared<std::weak_ptr<nodes::TrackerNode>>();
  if (!r.lockstep)
    r.tick = [live_node] {
      if (const auto n = live_node->lock()) n->idle(runtime::steady_now_us());
    };
  return run_node(r, [&](lcm::LCM& lcm) {
    auto node = std::make_shared<nodes::TrackerNode>(lcm, cfg);
    *live_node = node;
    return [node] {
      const nodes::TrackerNode& n = *node;
      return std::to_string(n.health().received_count()) + " stereo pairs, " + std::to_string(n.published()) +
             " features published (" + std::to_string(n.model_poses()) + " poses by edge tracking; " + std::to_string(n.roi_frames()) +
             " pairs searched in the predicted regions, " + std::to_string(n.roi_misses()) + " of them again whole), " +
             std::to_string(n.health().rejected_count()) + " rejected";
    };
  });
}
}  // namespace

void add_tracker_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<TrackerArgs>();
  CLI::App* c = app.add_subcommand("tracker", "The tracker node: AprilTags in both images, the part's pose by stereo, "
                                              "features_t for each stereo pair");
  a->node.add_to(c, "stereo pair");
  c->add_option("--camera1", a->camera1, "camera 1 intrinsics: OpenCV or ROS camera YAML (default: the demo cell's)");
  c->add_option("--camera2", a->camera2, "camera 2 intrinsics (default: the demo cell's)");
  c->add_option("--hand-eye", a->hand_eye, "calib.yaml with X_FC1 and X_FC2 (vgrip calibrate hand-eye; default: the demo cell's)");
  c->add_option("--part-size", a->part_size, "the box's edges along its x, y, z, m")->expected(3)->check(CLI::Range(0.01, 2.0));
  c->add_option("--tag-fill", a->tag_fill, "tag side over each face's shorter side")->check(CLI::Range(0.1, 0.95));
  c->add_option("--first-tag-id", a->first_tag_id, "AprilTag ids of the faces +x -x +y -y +z -z: this and the next five")
      ->check(CLI::NonNegativeNumber);
  add_tag_family_option(c, a->tag_family);
  c->add_option("--quad-decimate", a->quad_decimate, "AprilTag quad search on an image this much smaller")->check(CLI::Range(1.0, 4.0));
  c->add_option("--images-timeout", a->images_timeout_s,
                "no stereo pair for this long (s): publish STATUS_LOST once instead of leaving the last features standing; 0: never")
      ->check(CLI::Range(0.0, 60.0));
  c->add_flag("--no-roi", a->no_roi, "search the whole images every frame (default: the regions predicted from the last two poses, "
                                     "the whole images to (re)acquire)");
  c->add_option("--rescan-s", a->rescan_s,
                "while parts are followed in their regions, search the whole images this often for parts coming into view (0: only to reacquire)")
      ->check(CLI::Range(0.0, 60.0));
  c->add_flag("--no-model-tracking", a->no_model, "publish tag poses only (no edge tracking where the tags fail)");
  c->add_flag("--model-klt", a->klt, "the model-based tracker also follows KLT points on textured faces (slow parts only)");
  c->callback([a, &exit_code] { exit_code = report_errors("tracker", [&] { return run_tracker(*a); }); });
}

}  // namespace vgrip::apps
