// Test helper: do two LCM logs hold the same messages, in the same order, on the given channels?
// Messages are compared without their seal (the demo signs with a fresh key per run; a replay writes
// them unsigned), features_t without processing_ms (a wall-clock time). Exit 0 when they do, 1 with the
// first difference (each side's message there, in a line) when not, 2 on bad arguments.
// Usage: log_diff A.log B.log CHANNEL [CHANNEL ...]
#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "vgrip/msgs/convert.hpp"

namespace {
using Bytes = std::vector<std::uint8_t>;

Bytes comparable(const std::uint8_t* data, int len) {
  if (vgrip::msgs::has_seal(data, len)) len -= vgrip::msgs::kSealBytes;
  vgrip::features_t f;
  if (vgrip::msgs::decode(data, len, f, vgrip::msgs::WireLimits{}) == vgrip::msgs::Reject::None) {
    f.processing_ms = 0;
    return vgrip::msgs::encode(f);
  }
  return Bytes(data, data + len);
}

// One line on a message: a features_t's stamps and verdict, else its size.
std::string describe(const std::vector<Bytes>& log, std::size_t i) {
  if (i >= log.size()) return "none (the log ends)";
  vgrip::features_t f;
  const Bytes& m = log[i];
  char line[256];
  if (vgrip::msgs::decode(m.data(), static_cast<int>(m.size()), f, vgrip::msgs::WireLimits{}) == vgrip::msgs::Reject::None)
    std::snprintf(line, sizeof line, "features utime %lld seq %lld images_seq %lld status %d pose %d features %d track %d of %d",
                  static_cast<long long>(f.utime), static_cast<long long>(f.seq), static_cast<long long>(f.images_seq), f.status,
                  f.has_pose ? 1 : 0, f.num_features, f.track_id, f.num_tracks);
  else
    std::snprintf(line, sizeof line, "%zu bytes", m.size());
  return line;
}

bool read(const char* path, const std::vector<std::string>& channels, std::map<std::string, std::vector<Bytes>>& out) {
  lcm::LogFile log(path, "r");
  if (!log.good()) return std::fprintf(stderr, "log_diff: cannot read %s\n", path), false;
  for (const std::string& c : channels) out[c];
  while (const lcm::LogEvent* ev = log.readNextEvent())
    if (out.count(ev->channel)) out[ev->channel].push_back(comparable(static_cast<const std::uint8_t*>(ev->data), ev->datalen));
  return true;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) return std::fprintf(stderr, "usage: log_diff A.log B.log CHANNEL [CHANNEL ...]\n"), 2;
  const std::vector<std::string> channels(argv + 3, argv + argc);
  std::map<std::string, std::vector<Bytes>> a, b;
  if (!read(argv[1], channels, a) || !read(argv[2], channels, b)) return 2;
  int status = 0;
  for (const std::string& c : channels) {
    const std::vector<Bytes>&ma = a[c], &mb = b[c];
    std::size_t same = 0;
    while (same < ma.size() && same < mb.size() && ma[same] == mb[same]) ++same;
    if (ma.size() == mb.size() && same == ma.size()) {
      std::printf("%s: %zu messages, identical\n", c.c_str(), ma.size());
      if (ma.empty()) status = 1;  // nothing compared is no evidence
    } else {
      std::printf("%s: %zu vs %zu messages, the first %zu identical, then they differ\n  first: %s\n  second: %s\n", c.c_str(),
                  ma.size(), mb.size(), same, describe(ma, same).c_str(), describe(mb, same).c_str());
      status = 1;
    }
  }
  return status;
}
