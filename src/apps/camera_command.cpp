#include "camera_command.hpp"

#include <chrono>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <memory>

#include "bus_key_args.hpp"
#include "report_errors.hpp"
#include "stop_signal.hpp"
#include "vgrip/nodes/camera_node.hpp"

namespace vgrip::apps {

namespace {

struct CameraArgs {
  std::string source1, source2, lcm_url, prefix;
  double max_skew_ms = 5, latency_ms = 0, fps = 30, duration = 0;
  bool eye_to_hand = false, exit_at_end = false;
  BusKeyArgs key;
};

int run_camera(const CameraArgs& a) {
  catch_stop_signals();
  const BusKey key = a.key.load("camera");
  nodes::CameraNodeConfig cfg;
  cfg.channels.prefix = a.prefix;
  cfg.auth = key.auth;
  cfg.max_skew_us = static_cast<std::int64_t>(a.max_skew_ms * 1000);
  cfg.eye_to_hand = a.eye_to_hand;
  FrameSourceConfig sc;
  sc.fps = a.fps;
  sc.latency_s = a.latency_ms * 1e-3;
  auto s1 = std::make_unique<FrameSource>(a.source1, sc);
  auto s2 = std::make_unique<FrameSource>(a.source2, sc);
  lcm::LCM lcm(a.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at '" + a.lcm_url + "'");
  nodes::CameraNode node(lcm, cfg, std::move(s1), std::move(s2));
  std::fprintf(stderr, "camera running on %s: %s and %s%s\n", a.lcm_url.empty() ? "LCM's default URL" : a.lcm_url.c_str(),
               a.source1.c_str(), a.source2.c_str(), a.eye_to_hand ? ", eye-to-hand (X_RF the identity)" : ", X_RF from the arm status");
  InsecureWarning warn("camera", !key.auth.secure());
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  auto status = [&] {
    const runtime::Health& h = node.health();
    return std::to_string(node.published()) + " stereo pairs published; " + std::to_string(h.event_count("unpaired")) + " frames unpaired, " +
           std::to_string(h.event_count("no_arm_status")) + " pairs without arm status, " + std::to_string(h.rejected_count()) +
           " arm statuses rejected";
  };
  double next = 5;
  while (!stop_requested() && (a.duration <= 0 || since() < a.duration)) {
    lcm.handleTimeout(2);
    node.poll();
    warn.tick();
    key.poll();
    if (a.exit_at_end && node.finished()) break;
    if (since() >= next) {
      next += 5;
      std::fprintf(stderr, "camera: %s\n", status().c_str());
    }
  }
  std::fprintf(stderr, "camera: stopped; %s\n", status().c_str());
  return 0;
}

}  // namespace

void add_camera_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<CameraArgs>();
  CLI::App* c = app.add_subcommand("camera", "The camera node: two cameras paired into stereo_image_t, the flange's pose at each exposure");
  c->add_option("--source1", a->source1, "camera 1: /dev/videoN or N (V4L2), a GStreamer pipeline ending in appsink, or a recording "
                                         "(video, printf pattern, folder, glob) played at --fps")->required();
  c->add_option("--source2", a->source2, "camera 2, likewise")->required();
  c->add_option("--max-skew-ms", a->max_skew_ms, "the two exposures of a pair at most this far apart")->check(CLI::Range(0.0, 1000.0));
  c->add_option("--latency-ms", a->latency_ms, "arrival minus exposure, where the driver gives no timestamp")->check(CLI::Range(0.0, 1000.0));
  c->add_option("--fps", a->fps, "a recording's rate; asked of a device")->check(CLI::Range(0.1, 1000.0));
  c->add_flag("--eye-to-hand", a->eye_to_hand, "the cameras are fixed in the cell: no arm status, X_RF the identity");
  c->add_option("--lcm-url", a->lcm_url, "LCM URL (default: LCM's own, UDP multicast with ttl=0)");
  c->add_option("--channel-prefix", a->prefix, "prefix of every channel");
  c->add_option("--duration", a->duration, "wall seconds to run (default: until SIGTERM)");
  c->add_flag("--exit-at-end", a->exit_at_end, "exit when both sources have ended (recordings) instead of waiting for SIGTERM");
  a->key.add_to(c);
  c->callback([a, &exit_code] { exit_code = report_errors("camera", [&] { return run_camera(*a); }); });
}

}  // namespace vgrip::apps
