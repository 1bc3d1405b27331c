// Conversions between vgrip types and LCM message fields, and consistency checks before encoding
// (LCM 1.3 encodes `num` elements whatever the vector holds: a mismatch overflows the heap).
#pragma once

#include <lcm/lcm-cpp.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "vgrip/camera/image.hpp"
#include "vgrip/geometry/transform.hpp"
#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/wire.hpp"
#include "vgrip/robot/arm_command.hpp"

namespace vgrip::msgs {

/// Row-major 16 numbers of a transform into an LCM double[16] field.
void to_lcm(const Transform& X, double* m16);
/// Transform of an LCM double[16] field; throws std::invalid_argument when it is not rigid.
Transform from_lcm(const double* m16, const char* what);

/// An LCM image of a grayscale image (mono8, stride = width).
image_t to_lcm(const GrayImage& img, std::int64_t utime, std::int64_t seq);
/// The grayscale image of an LCM mono8 image; throws std::invalid_argument for other formats.
GrayImage from_lcm(const image_t& m);

/// The vgrip command an arm_command_t asks for (validate() it first). X_RG / q fill the target, the
/// limits map onto the PTP speed fraction and the LIN/TRACK speeds.
ArmCommand from_lcm(const arm_command_t& m);
arm_command_t to_lcm(const ArmCommand& c, std::int64_t utime, std::int64_t seq);
std::int8_t to_lcm_mode(ArmMode m);

/// "" when every length field of m matches its vector(s), else which one does not.
std::string length_mismatch(const image_t& m);
std::string length_mismatch(const stereo_image_t& m);
std::string length_mismatch(const arm_status_t& m);
std::string length_mismatch(const arm_command_t& m);
std::string length_mismatch(const features_t& m);
std::string length_mismatch(const grip_status_t& m);
std::string length_mismatch(const health_t& m);
std::string length_mismatch(const sim_truth_t& m);
std::string length_mismatch(const conveyor_t& m);
std::string length_mismatch(const cell_t& m);
inline std::string length_mismatch(const step_ack_t&) { return ""; }  // no arrays

/// Encodes m after checking its lengths; throws std::invalid_argument naming the bad field.
template <class T>
std::vector<std::uint8_t> encode(const T& m) {
  const std::string e = length_mismatch(m);
  if (!e.empty()) throw std::invalid_argument(std::string(T::getTypeName()) + ": " + e);
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  if (m.encode(buf.data(), 0, static_cast<int>(buf.size())) != static_cast<int>(buf.size()))
    throw std::invalid_argument(std::string(T::getTypeName()) + ": encoding failed");
  return buf;
}

/// Publishes m on channel after the length check, sealed under auth's key (msgs/auth.hpp); returns
/// LCM's status (0 on success).
template <class T>
int publish(lcm::LCM& lcm, const BusAuth& auth, const std::string& channel, const T& m) {
  const std::vector<std::uint8_t> buf = auth.seal(channel, encode(m));
  return lcm.publish(channel, buf.data(), static_cast<unsigned>(buf.size()));
}

}  // namespace vgrip::msgs
