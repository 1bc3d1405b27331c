// Writes the fuzzers' seed corpus into DIR/<type>/: per type well-formed samples, sealed with the fuzz
// key on channel FUZZ (ok-sealed-N) and unsigned (ok-plain-N), and one seed per rejection reason the
// authenticated decode path can give (reject-<reason>). With --check it confirms that every seed in DIR
// still gets the verdict its name says (seeds go stale when a message type or the seal changes).
// Usage: make_seeds DIR | make_seeds --check DIR
#include <cmath>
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
using Bytes = std::vector<std::uint8_t>;

namespace {
int failures = 0;
const msgs::BusAuth& fuzz_key() {
  static const msgs::BusAuth a({msgs::CellKey(std::vector<std::uint8_t>(32, 0x42))});
  return a;
}

/// What a node holding the fuzz key makes of the bytes.
template <class T>
msgs::Reject verdict(const Bytes& b, const msgs::BusAuth& auth) {
  int n = 0;
  std::string why;
  const msgs::Reject r = auth.open("FUZZ", b.data(), static_cast<int>(b.size()), &n, &why);
  if (r != msgs::Reject::None) return r;
  T m;
  return msgs::decode(b.data(), n, m, msgs::WireLimits{});
}

/// One seed per reason, from a sample's encoding (what each type can show).
template <class T>
std::vector<std::pair<std::string, Bytes>> rejections(const T& sample) {
  const Bytes enc = msgs::encode(sample);
  const Bytes sealed = fuzz_key().seal("FUZZ", enc);
  std::vector<std::pair<std::string, Bytes>> r;
  r.emplace_back("unsigned-is-ok-for-insecure", enc);
  Bytes tag = sealed;
  tag[enc.size() + msgs::kKeyIdBytes] ^= 1;
  r.emplace_back("unauthenticated", tag);
  r.emplace_back("unknown_key", msgs::BusAuth({msgs::CellKey(std::vector<std::uint8_t>(32, 0x99))}).seal("FUZZ", enc));
  r.emplace_back("unauthenticated-channel", msgs::BusAuth(fuzz_key()).seal("OTHER", enc));
  r.emplace_back("truncated", fuzz_key().seal("FUZZ", Bytes(enc.begin(), enc.begin() + static_cast<long>(enc.size() / 2))));
  Bytes fp = enc;
  fp[0] ^= 1;
  r.emplace_back("fingerprint", fuzz_key().seal("FUZZ", fp));
  Bytes trailing = enc;
  trailing.push_back(0);
  r.emplace_back("trailing_bytes", fuzz_key().seal("FUZZ", trailing));
  return r;
}

template <class T>
void seeds(const fs::path& dir, bool check, const std::vector<T>& samples, std::vector<std::pair<std::string, Bytes>> more = {}) {
  const fs::path d = dir / T::getTypeName();
  if (check) {
    int n = 0;
    for (const auto& e : fs::directory_iterator(d)) {
      std::ifstream f(e.path(), std::ios::binary);
      const Bytes b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      const std::string name = e.path().filename().string();
      const bool plain = name.rfind("ok-plain", 0) == 0;
      const msgs::Reject got = verdict<T>(b, plain ? msgs::BusAuth::insecure() : fuzz_key());
      std::string want = name.rfind("ok-", 0) == 0 ? "none" : name.substr(7);
      if (want.rfind("unsigned-is-ok", 0) == 0) want = "unsigned";
      if (want.rfind("unauthenticated", 0) == 0) want = "unauthenticated";
      if (msgs::to_string(got) != want) {
        std::fprintf(stderr, "%s: %s, not %s\n", e.path().c_str(), msgs::to_string(got), want.c_str());
        ++failures;
      }
      ++n;
    }
    std::printf("%s: %d seeds as named\n", d.c_str(), n);
    if (n == 0) ++failures;
    return;
  }
  fs::create_directories(d);
  const auto write = [&](const std::string& name, const Bytes& b) {
    std::ofstream(d / name, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  };
  for (std::size_t i = 0; i < samples.size(); ++i) {
    write("ok-plain-" + std::to_string(i), msgs::encode(samples[i]));
    write("ok-sealed-" + std::to_string(i), fuzz_key().seal("FUZZ", msgs::encode(samples[i])));
  }
  for (auto& [reason, b] : rejections(samples.front())) more.emplace_back(reason, b);
  for (const auto& [reason, b] : more) write("reject-" + reason, b);
}
}  // namespace

int main(int argc, char** argv) {
  const bool check = argc == 3 && std::string(argv[1]) == "--check";
  if (!(argc == 2 || check)) return std::fprintf(stderr, "usage: make_seeds DIR | make_seeds --check DIR\n"), 2;
  const fs::path dir = argv[argc - 1];
  const auto sealed = [](const auto& m) { return fuzz_key().seal("FUZZ", msgs::encode(m)); };
  // The reasons particular to a type's contents.
  arm_status_t nan = samples::arm_status();
  nan.q[0] = NAN;
  grip_status_t bad_phase = samples::grip_status();
  bad_phase.phase = 42;
  Bytes zero_len = msgs::encode(samples::health()), huge_len = zero_len;
  samples::put_i32(zero_len, 24, 0);             // the node string's length: zero
  samples::put_i32(huge_len, 24 + 4 + 8 + 24, 100000000);  // num_reasons after node "planner\0" and three counters
  seeds(dir, check, std::vector<image_t>{samples::image(4, 2, 1), samples::image(16, 8, 2)});
  seeds(dir, check, std::vector<stereo_image_t>{samples::stereo()});
  seeds(dir, check, std::vector<arm_status_t>{samples::arm_status()}, {{"not_finite", sealed(nan)}});
  seeds(dir, check, std::vector<arm_command_t>{samples::arm_command()});
  seeds(dir, check, std::vector<features_t>{samples::features(0), samples::features(3)});
  seeds(dir, check, std::vector<grip_status_t>{samples::grip_status()}, {{"invalid", sealed(bad_phase)}});
  seeds(dir, check, std::vector<health_t>{samples::health()},
        {{"bad_length", fuzz_key().seal("FUZZ", zero_len)}, {"oversized", fuzz_key().seal("FUZZ", huge_len)}});
  seeds(dir, check, std::vector<sim_truth_t>{samples::sim_truth()});
  seeds(dir, check, std::vector<conveyor_t>{samples::conveyor()});
  seeds(dir, check, std::vector<cell_t>{samples::cell()});
  seeds(dir, check, std::vector<step_ack_t>{samples::step_ack()});
  return failures == 0 ? 0 : 1;
}
