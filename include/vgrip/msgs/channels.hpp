// LCM channel names of vgrip, with an optional prefix (--channel-prefix) so that two cells can
// share one network.
#pragma once

#include <string>

namespace vgrip::msgs {

struct Channels {
  std::string prefix;
  std::string stereo() const { return prefix + "VGRIP_STEREO"; }
  std::string arm_status() const { return prefix + "VGRIP_ARM_STATUS"; }
  std::string arm_command() const { return prefix + "VGRIP_ARM_COMMAND"; }
  std::string features() const { return prefix + "VGRIP_FEATURES"; }
  std::string grip_status() const { return prefix + "VGRIP_GRIP_STATUS"; }
  std::string health() const { return prefix + "VGRIP_HEALTH"; }
  std::string conveyor() const { return prefix + "VGRIP_CONVEYOR"; }
  std::string cell() const { return prefix + "VGRIP_CELL"; }
  std::string sim_truth() const { return prefix + "VGRIP_SIM_TRUTH"; }
  std::string lockstep() const { return prefix + "VGRIP_LOCKSTEP"; }
};

}  // namespace vgrip::msgs
