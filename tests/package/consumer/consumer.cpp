// Uses the installed vgrip: a KUKA frame round trip and a triangulation; exits non-zero on a wrong answer.
#include <cmath>
#include <iostream>

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/grip/grip.hpp"
#include "vgrip/calib/hand_eye.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/stereo/stereo.hpp"

int main() {
  const vgrip::Transform X = vgrip::transform_from_kuka(vgrip::parse_kuka_frame("{X 1200.5, Y -30, Z 850, A 90, B 0, C 180}"));
  const vgrip::KukaFrame f = vgrip::kuka_from_transform(X);
  vgrip::StereoRig rig;
  rig.c1.width = rig.c2.width = 640;
  rig.c1.height = rig.c2.height = 480;
  rig.c1.intr = rig.c2.intr = {2160, 2160, 0, 320, 240};
  rig.X_C1C2.translation() << 0.22, 0, 0;
  const vgrip::Vec3 p(0.05, 0.02, 0.5);
  const auto u1 = rig.c1.project(p), u2 = rig.c2.project(rig.X_C1C2.inverse() * p);
  const vgrip::Triangulation t = vgrip::triangulate(rig, *u1, *u2);
  const double err = (t.p_C1 - p).norm();
  // The generated LCM types and the guarded decoder are installed too.
  vgrip::health_t h{};
  h.node = "consumer";
  h.num_reasons = 0;
  const std::vector<std::uint8_t> buf = vgrip::msgs::encode(h);
  vgrip::health_t back;
  const bool lcm_ok = vgrip::msgs::decode(buf.data(), static_cast<int>(buf.size()), back, {}) == vgrip::msgs::Reject::None &&
                      back.node == "consumer";
  const bool calib_ok = vgrip::hand_eye_method_from_string("park") == vgrip::HandEyeMethod::Park;
  std::cout << "x_mm " << f.x_mm << " triangulation error " << err << " lcm " << lcm_ok << "\n";
  return (std::abs(f.x_mm - 1200.5) < 1e-9 && t.ok() && err < 1e-9 && lcm_ok && calib_ok) ? 0 : 1;
}
