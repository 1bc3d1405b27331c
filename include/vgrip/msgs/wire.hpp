// Safe decoding of vgrip's LCM messages. LCM 1.3's generated decoders allocate whatever array length
// a message claims and throw on zero or negative string lengths; check_wire walks the encoded bytes
// first, against caps, so only well-formed messages of sane size reach them. validate() then checks
// the decoded values (finite numbers, rigid transforms, consistent sizes, known enum values).
#pragma once

#include <string>

#include "vgrip/arm_command_t.hpp"
#include "vgrip/arm_status_t.hpp"
#include "vgrip/features_t.hpp"
#include "vgrip/grip_status_t.hpp"
#include "vgrip/health_t.hpp"
#include "vgrip/sim_truth_t.hpp"
#include "vgrip/step_ack_t.hpp"
#include "vgrip/stereo_image_t.hpp"

namespace vgrip::msgs {

/// Caps on every variable-length field, checked before anything is allocated.
struct WireLimits {
  int max_image_bytes = 4 * 1024 * 1024;  ///< one image's data (640x480 RGB is 0.9 MB)
  int max_features = 4096;
  int max_string = 4096;                  ///< bytes, terminating NUL included
  int max_parts = 256;
  int max_reasons = 64;  ///< also health_t's inputs and drops
};

/// Why a message was turned away. Kept as a closed set so health counters have stable names.
enum class Reject {
  None,
  Truncated,    ///< shorter than its fields
  Fingerprint,  ///< not this type (or another version of it)
  BadLength,    ///< a negative length, a zero string length, a string without its NUL or with one inside
  Oversized,    ///< a length above its cap
  Trailing,     ///< bytes after the message
  NotFinite,    ///< NaN or infinity in a number
  Invalid,      ///< values that cannot be right: a non-rigid transform, size != stride * height, ...
  Duplicate,    ///< seq seen already
  OutOfOrder,   ///< seq or utime older than one already accepted
  Held,         ///< seq or utime jumps ahead of the stream: held until following messages confirm it (runtime/order.hpp)
  Stale,        ///< utime too far behind the node's message clock (or, for arm commands, outside the arm's window)
  Unsigned,         ///< no seal, at a node that holds the cell's key (msgs/auth.hpp)
  UnknownKey,       ///< sealed with a key the node does not hold
  Unauthenticated,  ///< its authentication tag does not verify
  Handler,      ///< the handler itself failed on it
};
const char* to_string(Reject r);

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
