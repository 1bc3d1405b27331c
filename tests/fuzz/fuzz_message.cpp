// libFuzzer target: the decode-and-validate path of one message type (VGRIP_FUZZ_TYPE, set by CMake),
// the one every node's Inbox runs on bytes off the network. What it accepts must encode back to the
// same bytes and decode again; an arm command's tag check must run on it without fault.
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <type_traits>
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

template <class M>
void extra(const M& m) {
  if constexpr (std::is_same_v<M, vgrip::arm_command_t>) {
    // Not the key the seed corpus is signed with: no input can carry a tag that verifies under it.
    static const vgrip::msgs::CommandKey key(std::vector<std::uint8_t>(32, 0x24));
    if (vgrip::msgs::verify(m, key)) finding("a fuzzed command verified under the key");
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > (1u << 24)) return 0;
  const vgrip::msgs::WireLimits lim;
  T m;
  if (vgrip::msgs::decode(data, static_cast<int>(size), m, lim) != vgrip::msgs::Reject::None) return 0;
  const std::vector<std::uint8_t> again = vgrip::msgs::encode(m);
  if (again != std::vector<std::uint8_t>(data, data + size)) finding("accepted bytes do not encode back to themselves");
  T m2;
  if (vgrip::msgs::decode(again.data(), static_cast<int>(again.size()), m2, lim) != vgrip::msgs::Reject::None)
    finding("its own encoding is refused");
  extra(m);
  return 0;
}
