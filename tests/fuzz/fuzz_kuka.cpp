// libFuzzer target: the KUKA frame parser ({X 1200.5, Y -30, Z 850, A 90, B 0, C 180}). A frame it accepts
// has finite values, and its transform and the frame of that transform must come out finite too.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "vgrip/geometry/kuka.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;
  vgrip::KukaFrame f;
  try {
    f = vgrip::parse_kuka_frame(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const std::invalid_argument&) {
    return 0;
  }
  for (double v : {f.x_mm, f.y_mm, f.z_mm, f.a_deg, f.b_deg, f.c_deg})
    if (!std::isfinite(v)) std::fprintf(stderr, "fuzz kuka: a non-finite value accepted\n"), std::abort();
  const vgrip::KukaFrame back = vgrip::kuka_from_transform(vgrip::transform_from_kuka(f));
  for (double v : {back.x_mm, back.y_mm, back.z_mm, back.a_deg, back.b_deg, back.c_deg})
    if (!std::isfinite(v)) std::fprintf(stderr, "fuzz kuka: the round trip is not finite\n"), std::abort();
  (void)vgrip::format_kuka_frame(f);
  return 0;
}
