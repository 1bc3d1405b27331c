#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <thread>

#include "vgrip/arm_status_t.hpp"
#include "vgrip/geometry/se3.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/nodes/camera_node.hpp"
#include "vgrip/nodes/tracker_node.hpp"
#include "vgrip/runtime/inbox.hpp"
#include "vgrip/features_t.hpp"
#include "vgrip/stereo_image_t.hpp"

using namespace vgrip;
namespace fs = std::filesystem;

namespace {

// n 64x48 frames of one grey each (base + k: which frame a pair holds is read off its pixels), as PGM files.
std::string recording(const std::string& name, int n, int base) {
  const fs::path dir = fs::temp_directory_path() / ("vgrip_camera_node_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (int k = 0; k < n; ++k) {
    char file[32];
    std::snprintf(file, sizeof file, "f%04d.pgm", k);
    std::ofstream f(dir / file, std::ios::binary);
    f << "P5\n64 48\n255\n" << std::string(64 * 48, static_cast<char>(base + k));
  }
  return (dir / "f%04d.pgm").string();
}

// The flange moving on one screw (0.1 m/s along x, 0.5 rad/s about z) from T0: what the arm status says,
// and what an interpolation between two of its samples must give exactly.
const Vec6 kTwist = (Vec6() << 0.1, 0.02, 0, 0, 0, 0.5).finished();
Transform X_RF_true(std::int64_t utime, std::int64_t T0) { return se3_exp(1e-6 * static_cast<double>(utime - T0) * kTwist); }

struct Run {
  std::vector<stereo_image_t> pairs;
  std::int64_t last_status_utime = 0;
  std::int64_t unpaired = 0, no_status = 0, ended = 0;
};

// The node on memq with two recordings; arm status published every 2 ms while publish_status(utime) says so.
Run run(const std::string& s1, const std::string& s2, double fps1, double fps2, nodes::CameraNodeConfig cfg,
        const std::function<bool(std::int64_t)>& publish_status) {
  lcm::LCM lcm("memq://");
  cfg.auth = msgs::BusAuth::insecure();
  Run out;
  // The test's listener (through an Inbox, like a node's: LCM 1.3's typed C++ subscribe trips UBSan's
  // vptr check) takes every pair, the first included.
  runtime::Health h("test");
  runtime::MessageClock clock;
  runtime::InboxConfig ic;
  ic.order.confirm_first = false;
  runtime::Inbox<stereo_image_t> pairs(lcm, cfg.auth, cfg.channels.stereo(), h, clock, [&](const stereo_image_t& m) { out.pairs.push_back(m); }, ic);
  FrameSourceConfig c1, c2;
  c1.fps = fps1;
  c2.fps = fps2;
  const std::int64_t T0 = realtime_now_us();
  {
    nodes::CameraNode node(lcm, cfg, std::make_unique<FrameSource>(s1, c1), std::make_unique<FrameSource>(s2, c2));
    std::int64_t next_status = 0, seq = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!node.finished() && std::chrono::steady_clock::now() < deadline) {
      const std::int64_t now = realtime_now_us();
      if (now >= next_status && publish_status(now)) {
        arm_status_t s{};
        s.utime = now;
        s.seq = seq++;
        msgs::to_lcm(X_RF_true(now, T0), s.X_RF);
        s.command_seq = -1;
        msgs::publish(lcm, cfg.auth, cfg.channels.arm_status(), s);
        out.last_status_utime = now;
        next_status = now + 2000;
      }
      lcm.handleTimeout(1);
      node.poll();
    }
    node.poll();
    while (lcm.handleTimeout(0) > 0) {
    }
    REQUIRE(node.finished());
    out.unpaired = node.health().event_count("unpaired");
    out.no_status = node.health().event_count("no_arm_status");
    out.ended = node.health().event_count("source_ended");
    CHECK(node.published() == static_cast<std::int64_t>(out.pairs.size()));
  }
  for (const stereo_image_t& m : out.pairs) {
    INFO("pair " << m.seq);
    const Transform X = msgs::from_lcm(m.X_RF, "X_RF");
    const Transform X_true = cfg.eye_to_hand ? Transform::Identity() : X_RF_true(m.utime, T0);
    CHECK((X.translation() - X_true.translation()).norm() < 1e-6);
    CHECK(rotation_distance(X.linear(), X_true.linear()) < 1e-6);
  }
  return out;
}

}  // namespace

TEST_CASE("camera node: two recordings paired frame by frame, X_RF at each exposure interpolated from the arm status", "[nodes]") {
  const std::string a = recording("a", 20, 10), b = recording("b", 20, 100);
  const Run r = run(a, b, 100, 100, {}, [](std::int64_t) { return true; });
  REQUIRE(r.pairs.size() == 20);
  for (std::size_t k = 0; k < r.pairs.size(); ++k) {
    const stereo_image_t& m = r.pairs[k];
    CHECK(m.seq == static_cast<std::int64_t>(k));
    CHECK(static_cast<int>(static_cast<std::uint8_t>(m.c1.data[0])) == 10 + static_cast<int>(k));  // frame k of each
    CHECK(static_cast<int>(static_cast<std::uint8_t>(m.c2.data[0])) == 100 + static_cast<int>(k));
    CHECK(std::llabs(m.c1.utime - m.c2.utime) <= 5000);
    CHECK(m.utime == m.c1.utime);
    if (k > 0) CHECK(m.utime - r.pairs[k - 1].utime == Approx(10000).margin(2000));  // 100 Hz
  }
  CHECK(r.unpaired == 0);
  CHECK(r.no_status == 0);
  CHECK(r.ended == 2);
}

TEST_CASE("camera node: frames without a partner within the skew are dropped and counted, the rest paired", "[nodes]") {
  // 100 Hz against 50 Hz from the same start: every other frame of camera 1 has a partner.
  const std::string a = recording("c", 20, 10), b = recording("d", 10, 100);
  const Run r = run(a, b, 100, 50, {}, [](std::int64_t) { return true; });
  REQUIRE(r.pairs.size() == 10);
  for (std::size_t k = 0; k < r.pairs.size(); ++k) {
    CHECK(static_cast<int>(static_cast<std::uint8_t>(r.pairs[k].c1.data[0])) == 10 + 2 * static_cast<int>(k));
    CHECK(static_cast<int>(static_cast<std::uint8_t>(r.pairs[k].c2.data[0])) == 100 + static_cast<int>(k));
  }
  CHECK(r.unpaired == 10);
}

TEST_CASE("camera node: pairs the arm status does not bracket are refused, not extrapolated, and eye-to-hand needs none", "[nodes]") {
  const std::string a = recording("e", 30, 10), b = recording("f", 30, 100);
  std::int64_t stop_at = 0;
  const Run r = run(a, b, 100, 100, {}, [&](std::int64_t now) {
    if (stop_at == 0) stop_at = now + 120000;  // the arm status stops 0.12 s in
    return now < stop_at;
  });
  CHECK(r.pairs.size() >= 8);
  CHECK(r.pairs.size() <= 14);
  CHECK(r.no_status + static_cast<std::int64_t>(r.pairs.size()) == 30);
  for (const stereo_image_t& m : r.pairs) CHECK(m.utime <= r.last_status_utime);
  nodes::CameraNodeConfig fixed;
  fixed.eye_to_hand = true;
  const Run e = run(a, b, 100, 100, fixed, [](std::int64_t) { return false; });
  CHECK(e.pairs.size() == 30);
  CHECK(e.no_status == 0);
}

TEST_CASE("tracker node: a stereo stream that falls silent gets one STATUS_LOST, stamped just after its last pair", "[nodes]") {
  lcm::LCM lcm("memq://");
  nodes::TrackerNodeConfig tc;
  tc.rig.c1.width = tc.rig.c2.width = 64;
  tc.rig.c1.height = tc.rig.c2.height = 48;
  tc.rig.c1.intr = tc.rig.c2.intr = Intrinsics{100, 100, 0, 32, 24};
  tc.rig.X_C1C2 = make_transform(Mat3::Identity(), Vec3(0.1, 0, 0));
  tc.model_tracking = false;
  tc.images_timeout_us = 100000;
  std::vector<features_t> got;
  runtime::Health h("test");
  runtime::MessageClock clock;
  runtime::InboxConfig ic;
  ic.order.confirm_first = false;
  runtime::Inbox<features_t> features(lcm, tc.auth, tc.channels.features(), h, clock, [&](const features_t& m) { got.push_back(m); }, ic);
  nodes::TrackerNode node(lcm, tc);
  stereo_image_t m{};
  for (int k = 0; k < 2; ++k) {  // a stream's first pair only confirms it: the second is measured
    m.utime = 5000000 + 33333 * k;
    m.seq = k;
    msgs::to_lcm(Transform::Identity(), m.X_RF);
    m.c1 = msgs::to_lcm(GrayImage(64, 48, 128), m.utime, m.seq);
    m.c2 = m.c1;
    msgs::publish(lcm, tc.auth, tc.channels.stereo(), m);
  }
  for (int i = 0; i < 3; ++i) lcm.handleTimeout(10);  // memq hands on what a handler publishes at the next call
  REQUIRE(got.size() == 1);
  CHECK(int{got[0].status} == int{features_t::STATUS_NO_OBJECT});
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(250)) {
    node.idle(runtime::steady_now_us());
    lcm.handleTimeout(5);
  }
  REQUIRE(got.size() == 2);  // once, not every idle call
  CHECK(int{got[1].status} == int{features_t::STATUS_LOST});
  CHECK_FALSE(got[1].has_pose);
  CHECK(got[1].utime == m.utime + 1);
  CHECK(got[1].seq == got[0].seq + 1);
  CHECK(got[1].images_seq == 1);
  CHECK(node.lost_for_silence() == 1);
}

TEST_CASE("camera node: a source silent for longer than the stall time is said stalled, and its frames still pair after", "[nodes]") {
  // 4 Hz recordings against a 150 ms stall time: each gap between frames is a stall, said once per gap.
  const std::string a = recording("g", 3, 10), b = recording("h", 3, 100);
  nodes::CameraNodeConfig cfg;
  cfg.eye_to_hand = true;
  cfg.stall_us = 150000;
  lcm::LCM lcm("memq://");
  FrameSourceConfig sc;
  sc.fps = 4;
  nodes::CameraNode node(lcm, cfg, std::make_unique<FrameSource>(a, sc), std::make_unique<FrameSource>(b, sc));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!node.finished() && std::chrono::steady_clock::now() < deadline) {
    lcm.handleTimeout(5);
    node.poll();
  }
  REQUIRE(node.finished());
  CHECK(node.published() == 3);
  CHECK(node.health().event_count("source_stalled") >= 2);  // both sources, in the gaps
  CHECK(node.health().event_count("source_ended") == 2);
}
