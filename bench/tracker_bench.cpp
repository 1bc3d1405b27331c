#include "vgrip/bench/tracker_bench.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/demo/conveyor_demo.hpp"
#include "vgrip/sim/stereo_camera.hpp"
#include "vgrip/vision/model_tracker.hpp"
#include "vgrip/vision/tag_pose.hpp"

namespace vgrip::bench {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct Stat {
  std::vector<double> ms;
  double median() const { return q(0.5); }
  double p95() const { return q(0.95); }
  double q(double f) const {
    if (ms.empty()) return 0;
    std::vector<double> v = ms;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(f * static_cast<double>(v.size())))];
  }
};

/// libapriltag on its own, as a plain C user would call it: 36h11, the same decimation, one thread.
class RawDetector {
 public:
  explicit RawDetector(float decimate) : family_(tag36h11_create()), det_(apriltag_detector_create()) {
    apriltag_detector_add_family(det_, family_);
    det_->quad_decimate = decimate;
    det_->nthreads = 1;
    det_->refine_edges = 1;
  }
  ~RawDetector() {
    apriltag_detector_destroy(det_);
    tag36h11_destroy(family_);
  }
  int detect(GrayImage& img) {
    image_u8_t im{img.width, img.height, img.width, img.pixels.data()};
    zarray_t* d = apriltag_detector_detect(det_, &im);
    const int n = zarray_size(d);
    apriltag_detections_destroy(d);
    return n;
  }

 private:
  apriltag_family_t* family_;
  apriltag_detector_t* det_;
};
}  // namespace

void run_tracker_bench(const TrackerBenchOptions& opt) {
  // The demo cell's rig and part; the part crossing the view at 0.25 m/s, turned a little, 30 Hz.
  const sim::SimNodeConfig cell = demo::demo_cell(demo::ConveyorDemoConfig{});
  nodes::TrackerNodeConfig tc = demo::demo_tracker_config(cell);
  tc.detector.quad_decimate = opt.quad_decimate;
  tc.detector.threads = 1;
  const sim::StereoCamera cams(cell.rig);
  const StereoRig rig = tc.rig;
  std::mt19937 rng(1);
  Transform X_RC1 = Transform::Identity();
  X_RC1.linear() << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  X_RC1.translation() = Vec3(1.1, -0.55, 0.45 + 0.06 + 0.45);
  const Transform X_RF = X_RC1 * cell.rig.X_FC1.inverse();
  std::vector<std::pair<GrayImage, GrayImage>> frames;
  std::vector<Transform> truth;
  for (int k = 0; k < opt.frames; ++k) {
    const double s = -0.03 + 0.06 * k / std::max(1, opt.frames - 1);  // 60 mm along the belt
    const Transform X_RW = make_transform(rotation_from_euler_zyx({0.2 + 0.1 * s, 0, 0}), Vec3(1.1, -0.55 + s, 0.48));
    frames.push_back(cams.render(X_RF, {{&tc.part, X_RW}}, nullptr, rng));
    truth.push_back(X_RC1.inverse() * X_RW);
  }
  if (opt.progress) std::fprintf(stderr, "bench tracker: %d stereo frames rendered\n", opt.frames);
  TagDetector d1(tc.detector), d2(tc.detector);
  const TagPoseEstimator est(rig, tc.part, tc.pose);
  ModelTracker mt(rig, tc.part.size);
  RawDetector raw(opt.quad_decimate);
  Stat det, pose, mbt, total, raw2;
  int poses = 0, tracked = 0, raw_tags = 0;
  for (int pass = 0; pass < 2; ++pass)  // the first pass warms caches and allocations; the second is timed
    for (int k = 0; k < opt.frames; ++k) {
      auto& [a, b] = frames[static_cast<std::size_t>(k)];
      const auto t0 = Clock::now();
      const auto tags1 = d1.detect(a);
      const auto tags2 = d2.detect(b);
      const double t_det = ms_since(t0);
      const auto t1 = Clock::now();
      const TagPoseResult r = est.estimate(tags1, tags2);
      const double t_pose = ms_since(t1);
      const auto t2 = Clock::now();
      std::optional<ModelTrack> m;
      if (r.has_pose) {
        if (!mt.tracking()) mt.init(a, b, r.X_C1W);
        m = mt.track(a, b, r.X_C1W);
      }
      const double t_mbt = ms_since(t2);
      const auto t3 = Clock::now();
      raw_tags += raw.detect(a) + raw.detect(b);
      const double t_raw = ms_since(t3);
      if (pass == 0) continue;
      det.ms.push_back(t_det);
      pose.ms.push_back(t_pose);
      mbt.ms.push_back(t_mbt);
      total.ms.push_back(t_det + t_pose);
      raw2.ms.push_back(t_raw);
      poses += r.has_pose;
      tracked += m.has_value();
    }
  std::printf("tracker, per stereo frame (640x480, one core, quad decimate %.0f), %d frames\n", opt.quad_decimate, opt.frames);
  std::printf("%-52s %10s %10s\n", "stage", "median ms", "p95 ms");
  const auto row = [](const char* what, const Stat& s) { std::printf("%-52s %10.2f %10.2f\n", what, s.median(), s.p95()); };
  row("tag detection, both images (vpDetectorAprilTag)", det);
  row("matching + triangulation + pose (TagPoseEstimator)", pose);
  row("tag tracker total", total);
  row("model-based tracking, both cameras (vpMbGenericTracker)", mbt);
  row("raw apriltag_detector_detect, both images (peer)", raw2);
  std::printf("tag tracker / two raw detections: %.2fx (goal <= 1.3x); model-based tracking: %.2f ms per camera "
              "(goal <= 3 ms); poses %d/%d, model tracked %d/%d, raw tags %d\n",
              total.median() / std::max(1e-9, raw2.median()), 0.5 * mbt.median(), poses, opt.frames, tracked, opt.frames,
              raw_tags / 2);
}

void add_tracker_bench(CLI::App& bench, int& exit_code) {
  auto opt = std::make_shared<TrackerBenchOptions>();
  CLI::App* c = bench.add_subcommand("tracker", "Tracker stages per stereo frame next to the raw AprilTag detector, same images");
  c->add_option("--frames", opt->frames, "stereo frames rendered and timed")->check(CLI::Range(2, 1000));
  c->add_option("--quad-decimate", opt->quad_decimate, "AprilTag quad decimation (the tracker node uses 3)")->check(CLI::Range(1.0, 4.0));
  c->callback([opt, &exit_code] {
    run_tracker_bench(*opt);
    exit_code = 0;
  });
}

}  // namespace vgrip::bench
