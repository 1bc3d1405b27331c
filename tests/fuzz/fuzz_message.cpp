// libFuzzer target: the path every node's Inbox runs on bytes off the network for one message type
// (VGRIP_FUZZ_TYPE, set by CMake): the seal opened under the cell's key (the seed corpus is sealed with
// it on channel FUZZ), then decode and validate; and the same bytes as an insecure node takes them. What
// either accepts must encode back to the same bytes and decode again; no input may open under a key it
// was not sealed with.
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <vector>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/convert.hpp"

#ifndef VGRIP_FUZZ_TYPE
#error "VGRIP_FUZZ_TYPE: the message type to fuzz"
#endif

namespace {
using T = vgrip::VGRIP_FUZZ_TYPE;

[[noreturn]] void finding(const char* what) {
  std::fprintf(stderr, "fuzz %s: %s\n", T::getTypeName(), what);
  std::abort();
}

void decode_path(const vgrip::msgs::BusAuth& auth, const std::uint8_t* data, std::size_t size) {
  int n = 0;
  std::string why;
  if (auth.open("FUZZ", data, static_cast<int>(size), &n, &why) != vgrip::msgs::Reject::None) return;
  if (n < 0 || static_cast<std::size_t>(n) > size) finding("open gave an encoding size outside the message");
  const vgrip::msgs::WireLimits lim;
  T m;
  if (vgrip::msgs::decode(data, n, m, lim) != vgrip::msgs::Reject::None) return;
  const std::vector<std::uint8_t> again = vgrip::msgs::encode(m);
  if (again != std::vector<std::uint8_t>(data, data + n)) finding("accepted bytes do not encode back to themselves");
  T m2;
  if (vgrip::msgs::decode(again.data(), static_cast<int>(again.size()), m2, lim) != vgrip::msgs::Reject::None)
    finding("its own encoding is refused");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > (1u << 24)) return 0;
  static const vgrip::msgs::BusAuth keyed({vgrip::msgs::CellKey(std::vector<std::uint8_t>(32, 0x42))}), plain,
      other({vgrip::msgs::CellKey(std::vector<std::uint8_t>(32, 0x24))});
  decode_path(keyed, data, size);
  decode_path(plain, data, size);
  int n = 0;
  std::string why;
  if (other.open("FUZZ", data, static_cast<int>(size), &n, &why) == vgrip::msgs::Reject::None)
    finding("an input opened under a key nothing was sealed with");
  return 0;
}
