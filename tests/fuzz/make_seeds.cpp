// Writes the fuzzers' seed corpus of message types (one well-formed sample per type, plus one near
// its caps) into DIR/<type>/, or with --check confirms that the corpus in DIR still decodes (the
// seeds go stale when a message type changes).
// Usage: make_seeds DIR | make_seeds --check DIR
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "../support/sample_messages.hpp"
#include "vgrip/msgs/auth.hpp"

namespace fs = std::filesystem;
using namespace vgrip;

namespace {
int failures = 0;

template <class T>
void seeds(const fs::path& dir, bool check, const std::vector<T>& samples) {
  const fs::path d = dir / T::getTypeName();
  if (check) {
    int n = 0;
    for (const auto& e : fs::directory_iterator(d)) {
      std::ifstream f(e.path(), std::ios::binary);
      const std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      T m;
      std::string why;
      if (msgs::decode(b.data(), static_cast<int>(b.size()), m, msgs::WireLimits{}, &why) != msgs::Reject::None) {
        std::fprintf(stderr, "%s: %s\n", e.path().c_str(), why.c_str());
        ++failures;
      }
      ++n;
    }
    std::printf("%s: %d seeds decode\n", d.c_str(), n);
    if (n == 0) ++failures;
    return;
  }
  fs::create_directories(d);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::vector<std::uint8_t> b = msgs::encode(samples[i]);
    std::ofstream(d / ("seed-" + std::to_string(i)), std::ios::binary).write(reinterpret_cast<const char*>(b.data()),
                                                                            static_cast<std::streamsize>(b.size()));
  }
}
}  // namespace

int main(int argc, char** argv) {
  const bool check = argc == 3 && std::string(argv[1]) == "--check";
  if (!(argc == 2 || check)) return std::fprintf(stderr, "usage: make_seeds DIR | make_seeds --check DIR\n"), 2;
  const fs::path dir = argv[argc - 1];
  arm_command_t unsigned_cmd = samples::arm_command(), signed_cmd = samples::arm_command();
  unsigned_cmd.auth_size = 0;
  unsigned_cmd.auth.clear();
  msgs::sign(signed_cmd, msgs::CommandKey(std::vector<std::uint8_t>(32, 0x42)));
  seeds(dir, check, std::vector<image_t>{samples::image(4, 2, 1), samples::image(16, 8, 2)});
  seeds(dir, check, std::vector<stereo_image_t>{samples::stereo()});
  seeds(dir, check, std::vector<arm_status_t>{samples::arm_status()});
  seeds(dir, check, std::vector<arm_command_t>{unsigned_cmd, signed_cmd});
  seeds(dir, check, std::vector<features_t>{samples::features(0), samples::features(3)});
  seeds(dir, check, std::vector<grip_status_t>{samples::grip_status()});
  seeds(dir, check, std::vector<health_t>{samples::health()});
  seeds(dir, check, std::vector<sim_truth_t>{samples::sim_truth()});
  seeds(dir, check, std::vector<step_ack_t>{samples::step_ack()});
  return failures == 0 ? 0 : 1;
}
