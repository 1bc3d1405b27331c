// A test peer for `vgrip camera` in a cell: an arm on the bus, sealed with the cell key, either held still
// (arm_status_t at 250 Hz on the cell's clock, the flange at the identity) or, with --arm-log, the arm of a
// recorded run: its statuses from --arm-from-us on, played at their pace and re-stamped onto the cell's
// clock (utime + offset, the offset fixed at the start). With the recorded arm, every stereo pair's X_RF
// is checked against the recording at the pair's exposure (its utime less the offset), interpolated
// independently of the node (translation linearly, rotation by slerp). It records what the camera node and
// the tracker say: every features_t (images_seq, status, the pose as ViSP's pose vector) to a CSV, the
// stereo pairs' seq and skew, and the camera node's health reasons. Prints one summary line per stream.
// Usage: camera_peer --url URL --key-file KEY --seconds S --features-out F.csv [--arm-log run.log --arm-from-us U]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <optional>
#include <thread>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/vision/frame_source.hpp"
#include "vgrip/vision/pose_file.hpp"

namespace {

// A recorded arm: its statuses in utime order, and where the flange was between them.
struct RecordedArm {
  std::vector<vgrip::arm_status_t> statuses;
  std::int64_t offset_us = 0;  // cell clock = recorded utime + offset
  // The flange at recorded utime u, or nothing outside the recording.
  std::optional<vgrip::Transform> X_RF_at(std::int64_t u) const {
    const auto hi = std::lower_bound(statuses.begin(), statuses.end(), u, [](const vgrip::arm_status_t& s, std::int64_t t) { return s.utime < t; });
    if (hi == statuses.end() || hi == statuses.begin()) return std::nullopt;
    const auto& a = *std::prev(hi);
    const auto& b = *hi;
    const vgrip::Transform A = vgrip::msgs::from_lcm(a.X_RF, "X_RF"), B = vgrip::msgs::from_lcm(b.X_RF, "X_RF");
    const double s = static_cast<double>(u - a.utime) / static_cast<double>(b.utime - a.utime);
    const Eigen::Quaterniond q = Eigen::Quaterniond(A.rotation()).slerp(s, Eigen::Quaterniond(B.rotation()));
    return vgrip::make_transform(q.toRotationMatrix(), (1 - s) * A.translation() + s * B.translation());
  }
};

struct Recorder {
  const vgrip::msgs::BusAuth* auth = nullptr;
  std::ofstream* csv = nullptr;
  std::int64_t pairs = 0, max_skew_us = 0, last_pair_seq = -1, features = 0, with_pose = 0;
  int last_status = -1;
  std::map<std::string, std::int64_t> camera_reasons;
  const RecordedArm* arm = nullptr;  // with a recorded arm: each pair's X_RF against it
  double worst_dp = 0, worst_dr = 0, travel = 0;
  std::int64_t checked = 0, unbracketed = 0;
  std::optional<vgrip::Vec3> first_p;
  static void on(const lcm_recv_buf_t* rb, const char* channel, void* self) {
    auto* r = static_cast<Recorder*>(self);
    int n = 0;
    std::string why;
    if (r->auth->open(channel, rb->data, static_cast<int>(rb->data_size), &n, &why) != vgrip::msgs::Reject::None) return;
    const std::string ch = channel;
    if (ch == "VGRIP_STEREO") {
      vgrip::stereo_image_t m;
      if (vgrip::msgs::decode(rb->data, n, m, {}) != vgrip::msgs::Reject::None) return;
      ++r->pairs;
      r->last_pair_seq = m.seq;
      r->max_skew_us = std::max<std::int64_t>(r->max_skew_us, std::llabs(m.c1.utime - m.c2.utime));
      if (r->arm) {
        const vgrip::Transform X = vgrip::msgs::from_lcm(m.X_RF, "X_RF");
        const auto want = r->arm->X_RF_at(m.utime - r->arm->offset_us);
        if (!want) {
          ++r->unbracketed;
          return;
        }
        ++r->checked;
        r->worst_dp = std::max(r->worst_dp, (X.translation() - want->translation()).norm());
        r->worst_dr = std::max(r->worst_dr, Eigen::AngleAxisd(want->rotation().transpose() * X.rotation()).angle());
        if (!r->first_p) r->first_p = X.translation();
        r->travel = std::max(r->travel, (X.translation() - *r->first_p).norm());
      }
    } else if (ch == "VGRIP_FEATURES") {
      vgrip::features_t f;
      if (vgrip::msgs::decode(rb->data, n, f, {}) != vgrip::msgs::Reject::None) return;
      ++r->features;
      r->last_status = f.status;
      *r->csv << f.images_seq << "," << static_cast<int>(f.status) << ",";
      if (f.has_pose) {
        ++r->with_pose;
        *r->csv << vgrip::visp_pose_vector_csv(vgrip::msgs::from_lcm(f.X_C1W, "X_C1W"));
      } else {
        *r->csv << ",,,,,";
      }
      *r->csv << "\n";
    } else if (ch == "VGRIP_HEALTH") {
      vgrip::health_t h;
      if (vgrip::msgs::decode(rb->data, n, h, {}) != vgrip::msgs::Reject::None || h.node != "camera") return;
      for (int i = 0; i < h.num_reasons; ++i) r->camera_reasons[h.reasons[static_cast<std::size_t>(i)]] = h.reason_counts[static_cast<std::size_t>(i)];
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("A still arm on the bus, and a recorder of the camera node's and the tracker's outputs");
  std::string url, key_file, out, arm_log;
  double seconds = 5, hz = 250;
  std::int64_t arm_from_us = 0;
  app.add_option("--url", url)->required();
  app.add_option("--key-file", key_file)->required();
  app.add_option("--seconds", seconds);
  app.add_option("--status-hz", hz);
  app.add_option("--features-out", out)->required();
  app.add_option("--arm-log", arm_log, "play the arm of this recorded run (sealed with the same key)");
  app.add_option("--arm-from-us", arm_from_us, "the recorded utime to start the arm's playback at");
  CLI11_PARSE(app, argc, argv);
  const vgrip::msgs::BusAuth auth({vgrip::msgs::CellKey::from_file(key_file)});
  RecordedArm arm;
  if (!arm_log.empty()) {
    lcm::LogFile in(arm_log, "r");
    if (!in.good()) return std::fprintf(stderr, "camera_peer: cannot read %s\n", arm_log.c_str()), 2;
    while (const lcm::LogEvent* ev = in.readNextEvent()) {
      if (std::string(ev->channel) != "VGRIP_ARM_STATUS") continue;
      int n = 0;
      std::string why;
      vgrip::arm_status_t s;
      if (auth.open(ev->channel, ev->data, ev->datalen, &n, &why) != vgrip::msgs::Reject::None ||
          vgrip::msgs::decode(ev->data, n, s, {}) != vgrip::msgs::Reject::None)
        return std::fprintf(stderr, "camera_peer: an arm status in %s does not open: %s\n", arm_log.c_str(), why.c_str()), 2;
      if (s.utime >= arm_from_us && (arm.statuses.empty() || s.utime > arm.statuses.back().utime)) arm.statuses.push_back(s);
    }
    if (arm.statuses.size() < 2) return std::fprintf(stderr, "camera_peer: no arm statuses after %lld in %s\n", static_cast<long long>(arm_from_us), arm_log.c_str()), 2;
  }
  lcm::LCM lcm(url);
  if (!lcm.good()) return 2;
  std::ofstream csv(out);
  csv << "images_seq,status,tx,ty,tz,tux,tuy,tuz\n";
  Recorder rec;
  rec.auth = &auth;
  rec.csv = &csv;
  if (!arm.statuses.empty()) {
    arm.offset_us = vgrip::realtime_now_us() - arm.statuses.front().utime;
    rec.arm = &arm;
  }
  for (const char* c : {"VGRIP_STEREO", "VGRIP_FEATURES", "VGRIP_HEALTH"}) lcm_subscribe(lcm.getUnderlyingLCM(), c, &Recorder::on, &rec);
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  std::int64_t seq = 0;
  std::size_t played = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
    if (rec.arm) {
      while (played < arm.statuses.size() && arm.statuses[played].utime + arm.offset_us <= vgrip::realtime_now_us()) {
        vgrip::arm_status_t s = arm.statuses[played++];
        s.utime += arm.offset_us;
        vgrip::msgs::publish(lcm, auth, "VGRIP_ARM_STATUS", s);
        ++seq;
      }
    } else if (std::chrono::steady_clock::now() >= next) {
      vgrip::arm_status_t s{};
      s.utime = vgrip::realtime_now_us();
      s.seq = seq++;
      vgrip::msgs::to_lcm(vgrip::Transform::Identity(), s.X_RF);
      s.command_seq = -1;
      vgrip::msgs::publish(lcm, auth, "VGRIP_ARM_STATUS", s);
      next += std::chrono::microseconds(static_cast<std::int64_t>(1e6 / hz));
    }
    lcm.handleTimeout(1);
  }
  std::printf("camera_peer: %lld arm statuses sent; %lld stereo pairs (last seq %lld, worst skew %lld us); %lld features, %lld with a pose, the last status %d\n",
              static_cast<long long>(seq), static_cast<long long>(rec.pairs), static_cast<long long>(rec.last_pair_seq),
              static_cast<long long>(rec.max_skew_us), static_cast<long long>(rec.features), static_cast<long long>(rec.with_pose), rec.last_status);
  if (rec.arm)
    std::printf("camera_peer: X_RF against the recorded arm: worst %.4f mm / %.4f deg over %lld pairs (%lld outside the recording); the flange moved %.1f mm over them\n",
                rec.worst_dp * 1e3, rec.worst_dr * 180 / M_PI, static_cast<long long>(rec.checked), static_cast<long long>(rec.unbracketed), rec.travel * 1e3);
  std::printf("camera_peer: camera health:");
  for (const auto& [k, v] : rec.camera_reasons) std::printf(" %s=%lld", k.c_str(), static_cast<long long>(v));
  std::printf("\n");
  return 0;
}
