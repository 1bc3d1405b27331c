// Safe decoding of vgrip's LCM messages. LCM 1.3's generated decoders allocate whatever array length
// a message claims and throw on zero or negative string lengths; check_wire walks the encoded bytes
// first, against caps, so only well-formed messages of sane size reach them. validate() then checks
// the decoded values (finite numbers, rigid transforms, consistent sizes, known enum values).
#pragma once

#include <string>

#include "vgrip/msgs/reject.hpp"
#include "vgrip/arm_command_t.hpp"
#include "vgrip/arm_status_t.hpp"
#include "vgrip/cell_t.hpp"
#include "vgrip/conveyor_t.hpp"
#include "vgrip/features_t.hpp"
#include "vgrip/grip_status_t.hpp"
#include "vgrip/health_t.hpp"
#include "vgrip/sim_truth_t.hpp"
#include "vgrip/step_ack_t.hpp"
#include "vgrip/stereo_image_t.hpp"

namespace vgrip::msgs {

/// At most this many points of the predicted path in a grip_status_t.
constexpr int kMaxGripPath = 64;

/// Structural check of an encoded message (fingerprint included) of type T.
template <class T>
Reject check_wire(const void* buf, int len, const WireLimits& lim);

/// Semantic check of a decoded message; "" when fine, else what is wrong (Reject::NotFinite or
/// Reject::Invalid in *why).
std::string validate(const image_t& m, Reject* why);
std::string validate(const stereo_image_t& m, Reject* why);
std::string validate(const arm_status_t& m, Reject* why);
std::string validate(const arm_command_t& m, Reject* why);
std::string validate(const features_t& m, Reject* why);
std::string validate(const grip_status_t& m, Reject* why);
std::string validate(const health_t& m, Reject* why);
std::string validate(const sim_truth_t& m, Reject* why);
std::string validate(const step_ack_t& m, Reject* why);
/// Only what one message can say: counts_per_m finite and > 0, direction_R a unit vector. Counts that
/// run backwards or jump are a matter of the stream (track/belt_track.hpp).
std::string validate(const conveyor_t& m, Reject* why);
/// Arm dimensions and part size positive, 1..8 cameras of positive size and focal length, rigid frames, the
/// belt's direction a unit vector and its size positive (where it has one).
std::string validate(const cell_t& m, Reject* why);

/// check_wire, then LCM's decoder, then validate. On failure *detail says what, and out is unspecified.
template <class T>
Reject decode(const void* buf, int len, T& out, const WireLimits& lim, std::string* detail = nullptr) {
  Reject r = check_wire<T>(buf, len, lim);
  if (r != Reject::None) {
    if (detail) *detail = std::string("malformed ") + T::getTypeName() + ": " + to_string(r);
    return r;
  }
  if (out.decode(buf, 0, len) != len) {
    if (detail) *detail = std::string("LCM could not decode ") + T::getTypeName();
    return Reject::Truncated;
  }
  const std::string v = validate(out, &r);
  if (!v.empty()) {
    if (detail) *detail = std::string(T::getTypeName()) + ": " + v;
    return r;
  }
  return Reject::None;
}

}  // namespace vgrip::msgs
