// --tag-family: the AprilTag family printed on the parts, one option shared by the simulator, the demo,
// the tracker node and `vgrip track` (a name libapriltag knows, checked while the command line is parsed).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "vgrip/vision/tag_detector.hpp"

namespace vgrip::apps {

inline CLI::Option* add_tag_family_option(CLI::App* c, TagFamily& family, const std::string& name = "--tag-family") {
  return c
      ->add_option_function<std::string>(
          name, [&family](const std::string& s) { family = parse_tag_family(s); },
          "AprilTag family: 36h11 (default), 25h9, 16h5, 36h10, Circle21h7, Circle49h12, Custom48h12, Standard41h12, Standard52h13")
      ->check(CLI::Validator(
          [](std::string& s) {
            try {
              parse_tag_family(s);
              return std::string();
            } catch (const std::exception& e) {
              return std::string(e.what());
            }
          },
          "FAMILY"));
}

}  // namespace vgrip::apps
