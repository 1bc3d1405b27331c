// A test peer for `vgrip camera` in a cell: an arm held still (arm_status_t at 250 Hz on the wall clock,
// the flange at the identity, sealed with the cell key), and a recorder of what the camera node and the
// tracker say: every features_t (images_seq, status, the pose as ViSP's pose vector) to a CSV, the stereo
// pairs' seq and skew, and the camera node's health reasons. Prints one summary line per stream.
// Usage: camera_peer --url URL --key-file KEY --seconds S --features-out F.csv
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <thread>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/vision/frame_source.hpp"
#include "vgrip/vision/pose_file.hpp"

namespace {

struct Recorder {
  const vgrip::msgs::BusAuth* auth = nullptr;
  std::ofstream* csv = nullptr;
  std::int64_t pairs = 0, max_skew_us = 0, last_pair_seq = -1, features = 0, with_pose = 0;
  int last_status = -1;
  std::map<std::string, std::int64_t> camera_reasons;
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
  std::string url, key_file, out;
  double seconds = 5, hz = 250;
  app.add_option("--url", url)->required();
  app.add_option("--key-file", key_file)->required();
  app.add_option("--seconds", seconds);
  app.add_option("--status-hz", hz);
  app.add_option("--features-out", out)->required();
  CLI11_PARSE(app, argc, argv);
  const vgrip::msgs::BusAuth auth({vgrip::msgs::CellKey::from_file(key_file)});
  lcm::LCM lcm(url);
  if (!lcm.good()) return 2;
  std::ofstream csv(out);
  csv << "images_seq,status,tx,ty,tz,tux,tuy,tuz\n";
  Recorder rec;
  rec.auth = &auth;
  rec.csv = &csv;
  for (const char* c : {"VGRIP_STEREO", "VGRIP_FEATURES", "VGRIP_HEALTH"}) lcm_subscribe(lcm.getUnderlyingLCM(), c, &Recorder::on, &rec);
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  std::int64_t seq = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
    if (std::chrono::steady_clock::now() >= next) {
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
  std::printf("camera_peer: camera health:");
  for (const auto& [k, v] : rec.camera_reasons) std::printf(" %s=%lld", k.c_str(), static_cast<long long>(v));
  std::printf("\n");
  return 0;
}
