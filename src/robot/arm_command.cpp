#include "vgrip/robot/arm_command.hpp"

namespace vgrip {

const char* to_string(ArmMode m) {
  switch (m) {
    case ArmMode::Hold: return "HOLD";
    case ArmMode::Stop: return "STOP";
    case ArmMode::Ptp: return "PTP";
    case ArmMode::Lin: return "LIN";
    case ArmMode::Track: return "TRACK";
  }
  return "?";
}

}  // namespace vgrip
