// Why a message was turned away, and the caps its variable-length fields are checked against: what a
// node's inputs and health speak of, without the message types themselves (msgs/wire.hpp has those).
#pragma once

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

}  // namespace vgrip::msgs
