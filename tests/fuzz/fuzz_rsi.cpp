// libFuzzer target: the RSI datagram scanner (rsi/rsi_xml.hpp), both documents. What it accepts has
// finite values, and written back out it reads again to the same IPOC and values (to the 4 decimals written).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "vgrip/rsi/rsi_xml.hpp"

namespace {
void check(bool ok, const char* what) {
  if (!ok) std::fprintf(stderr, "fuzz rsi: %s\n", what), std::abort();
}
bool near(double a, double b) { return std::abs(a - b) <= 0.5e-4 + 1e-12 * std::abs(a); }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vgrip::rsi;
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  static char buf[4 * kMaxDatagram];
  RobotDatagram d;
  if (parse_robot(in, d) == ParseError::None) {
    for (const auto* v : {&d.r_ist, &d.r_sol, &d.ai_pos, &d.as_pos})
      for (double x : *v) check(std::isfinite(x), "a non-finite value accepted");
    check(d.delay >= 0, "a negative delay accepted");
    check(!d.has_gripper || (std::isfinite(d.gripper.opening_mm) && d.gripper.opening_mm >= 0), "a bad gripper opening accepted");
    const std::size_t n = write_robot(d, buf, sizeof buf);
    if (n > 0) {
      RobotDatagram e;
      check(parse_robot(std::string_view(buf, n), e) == ParseError::None, "a written datagram does not parse");
      check(e.ipoc == d.ipoc && e.delay == d.delay, "IPOC or delay changed on the round trip");
      for (int i = 0; i < 6; ++i) check(near(e.ai_pos[i], d.ai_pos[i]), "AIPos changed on the round trip");
      check(e.has_gripper == d.has_gripper && e.gripper.closed == d.gripper.closed && e.gripper.holding == d.gripper.holding &&
                (!d.has_gripper || near(e.gripper.opening_mm, d.gripper.opening_mm)),
            "the gripper's inputs changed on the round trip");
    }
  }
  SensorAnswer a;
  if (parse_answer(in, a) == ParseError::None) {
    for (double x : a.ak) check(std::isfinite(x), "a non-finite correction accepted");
    const std::size_t n = write_answer(a, buf, sizeof buf);
    if (n > 0) {
      SensorAnswer b;
      check(parse_answer(std::string_view(buf, n), b) == ParseError::None, "a written answer does not parse");
      check(b.ipoc == a.ipoc, "IPOC changed on the round trip");
      check(b.has_grip == a.has_grip && b.grip_close == a.grip_close, "the gripper's output changed on the round trip");
      for (int i = 0; i < 6; ++i) check(near(b.ak[i], a.ak[i]), "AK changed on the round trip");
    }
  }
  return 0;
}
