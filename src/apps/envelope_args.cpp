#include "envelope_args.hpp"

#include <stdexcept>

namespace vgrip::apps {

void EnvelopeArgs::add_to(CLI::App* c) {
  c->add_option("--envelope-box", box, "where the TCP may be sent: \"x0 y0 z0 x1 y1 z1\" in the robot base, m")
      ->expected(1, 6)
      ->delimiter(' ');
  c->add_option("--envelope-speed", speed, "the highest TCP speed a command may ask for, m/s")->check(CLI::Range(0.01, 5.0));
}

Envelope EnvelopeArgs::apply(Envelope e) const {
  if (!box.empty()) {
    if (box.size() != 6) throw std::invalid_argument("--envelope-box: 6 numbers, x0 y0 z0 x1 y1 z1");
    e.tcp_min = Vec3(box[0], box[1], box[2]);
    e.tcp_max = Vec3(box[3], box[4], box[5]);
  }
  if (speed > 0) e.max_speed_mps = speed;
  e.validate();
  return e;
}

}  // namespace vgrip::apps
