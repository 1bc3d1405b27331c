// A recorded run's stereo pairs as image files, for `vgrip camera` to play: reads a demo's LCM log (sealed
// with the cell key) and writes, for the pairs from `--margin` before the first one the recorded tracker
// gave a pose for to `--margin` after its last, c1/image%04d.png and c2/image%04d.png (numbered from 0),
// pairs.csv (frame, the recorded seq and exposure utime) and truth.csv: the part in camera 1 at each
// pair's exposure, from the simulator's truth (flange and part, interpolated to the exposure) and the
// rig's true hand-eye frame (the demo's hand_eye.yaml), `visible` 1 where the recorded tracker had a pose.
// --max-frames keeps the first N of those pairs only.
// Usage: log_frames --log run.log --key-file K --hand-eye hand_eye.yaml --out DIR [--margin 15] [--max-frames N]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "vgrip/calib/calib_file.hpp"
#include "vgrip/geometry/se3.hpp"
#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/vision/pose_file.hpp"

namespace fs = std::filesystem;
using namespace vgrip;

namespace {

struct Truth {
  Transform X_RF, X_RW;
};

void write_png(const GrayImage& g, const fs::path& p) {
  const cv::Mat m(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(g.pixels.data()));
  if (!cv::imwrite(p.string(), m)) throw std::runtime_error("cannot write " + p.string());
}

// The truth at utime u, interpolated between the samples that bracket it.
Truth truth_at(const std::map<std::int64_t, Truth>& truth, std::int64_t u) {
  auto hi = truth.lower_bound(u);
  if (hi == truth.end() || (hi->first != u && hi == truth.begin())) throw std::runtime_error("no truth brackets utime " + std::to_string(u));
  if (hi->first == u) return hi->second;
  const auto lo = std::prev(hi);
  const double s = static_cast<double>(u - lo->first) / static_cast<double>(hi->first - lo->first);
  return {interpolate_screw(lo->second.X_RF, hi->second.X_RF, s), interpolate_screw(lo->second.X_RW, hi->second.X_RW, s)};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("A recorded run's stereo pairs as image files, with the part's truth in camera 1");
  std::string log_path, key_file, hand_eye, out;
  int margin = 15, max_frames = 100000;
  app.add_option("--log", log_path)->required();
  app.add_option("--key-file", key_file)->required();
  app.add_option("--hand-eye", hand_eye, "the rig's true frames (a calib file with X_FC1)")->required();
  app.add_option("--out", out)->required();
  app.add_option("--margin", margin, "pairs kept before the first and after the last tracked one");
  app.add_option("--max-frames", max_frames, "at most this many pairs")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    const msgs::BusAuth auth({msgs::CellKey::from_file(key_file)});
    const Transform X_FC1 = load_calib_frame(hand_eye, "X_FC1");
    lcm::LogFile in(log_path, "r");
    if (!in.good()) throw std::runtime_error("cannot read " + log_path);
    std::vector<stereo_image_t> pairs;
    std::set<std::int64_t> tracked;  // seq of the pairs the recorded tracker gave a pose for
    std::map<std::int64_t, Truth> truth;
    while (const lcm::LogEvent* ev = in.readNextEvent()) {
      const std::string ch = ev->channel;
      if (ch != "VGRIP_STEREO" && ch != "VGRIP_FEATURES" && ch != "VGRIP_SIM_TRUTH") continue;
      int n = 0;
      std::string why;
      if (auth.open(ch, ev->data, ev->datalen, &n, &why) != msgs::Reject::None) throw std::runtime_error(ch + " in the log does not open: " + why);
      if (ch == "VGRIP_STEREO") {
        stereo_image_t m;
        if (msgs::decode(ev->data, n, m, {}) != msgs::Reject::None) throw std::runtime_error("a stereo pair does not decode");
        pairs.push_back(std::move(m));
      } else if (ch == "VGRIP_FEATURES") {
        features_t f;
        if (msgs::decode(ev->data, n, f, {}) != msgs::Reject::None) throw std::runtime_error("features do not decode");
        if (f.has_pose && f.status == features_t::STATUS_OK) tracked.insert(f.images_seq);
      } else {
        sim_truth_t t;
        if (msgs::decode(ev->data, n, t, {}) != msgs::Reject::None) throw std::runtime_error("a truth does not decode");
        if (t.num_parts < 1) continue;
        truth[t.utime] = {msgs::from_lcm(t.X_RF, "X_RF"), msgs::from_lcm(t.X_RW[0].data(), "X_RW")};
      }
    }
    if (tracked.empty()) throw std::runtime_error("the recorded tracker never had a pose");
    std::size_t first = pairs.size(), last = 0;
    for (std::size_t i = 0; i < pairs.size(); ++i)
      if (tracked.count(pairs[i].seq)) first = std::min(first, i), last = i;
    first = first > static_cast<std::size_t>(margin) ? first - static_cast<std::size_t>(margin) : 0;
    last = std::min({pairs.size() - 1, last + static_cast<std::size_t>(margin), first + static_cast<std::size_t>(max_frames) - 1});
    fs::create_directories(fs::path(out) / "c1");
    fs::create_directories(fs::path(out) / "c2");
    std::ofstream pcsv(fs::path(out) / "pairs.csv"), tcsv(fs::path(out) / "truth.csv");
    pcsv << "frame,seq,utime\n";
    tcsv << "frame,visible,tx,ty,tz,tux,tuy,tuz\n";
    char name[32];
    for (std::size_t i = first; i <= last; ++i) {
      const stereo_image_t& p = pairs[i];
      const std::size_t k = i - first;
      std::snprintf(name, sizeof name, "image%04zu.png", k);
      write_png(msgs::from_lcm(p.c1), fs::path(out) / "c1" / name);
      write_png(msgs::from_lcm(p.c2), fs::path(out) / "c2" / name);
      const Truth t = truth_at(truth, p.c1.utime);
      pcsv << k << "," << p.seq << "," << p.c1.utime << "\n";
      tcsv << k << "," << (tracked.count(p.seq) ? 1 : 0) << "," << visp_pose_vector_csv((t.X_RF * X_FC1).inverse() * t.X_RW) << "\n";
    }
    std::printf("log_frames: %zu pairs written (recorded seq %lld..%lld), %zu of them tracked in the recording\n", last - first + 1,
                static_cast<long long>(pairs[first].seq), static_cast<long long>(pairs[last].seq), tracked.size());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "log_frames: %s\n", e.what());
    return 2;
  }
}
