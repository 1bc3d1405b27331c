// `vgrip camera`: the camera node of a real cell — two cameras (V4L2, GStreamer, or recordings played
// at a rate) paired into stereo_image_t with the flange's pose at each exposure — as a process on LCM.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_camera_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
