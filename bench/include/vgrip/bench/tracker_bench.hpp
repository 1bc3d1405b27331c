// `vgrip bench tracker`: per stereo frame at 640x480 on one core, the tracker's stages — tag detection
// in both images, matching + triangulation + pose, model-based tracking — next to the raw AprilTag
// detector (libapriltag's apriltag_detector_detect, same settings) on the same rendered images, and the
// tag tracker as the node runs it by default (tags searched in the regions predicted from its last two
// poses, the whole images to (re)acquire); then
// ViSP's real recordings: the cube sequence next to vpMbGenericTracker, the AprilTag photo next to
// vpDetectorAprilTag, in the same run.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::bench {

struct TrackerBenchOptions {
  int frames = 60;
  float quad_decimate = 3.0f;  ///< the tracker node's setting
  bool progress = true;
  bool real = true;      ///< the rows on ViSP's recordings (where visp-images-data is installed)
  int real_repeats = 3;
};

void run_tracker_bench(const TrackerBenchOptions& opt);
void add_tracker_bench(CLI::App& bench, int& exit_code);

}  // namespace vgrip::bench
