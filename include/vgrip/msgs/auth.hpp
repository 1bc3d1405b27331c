// Authentication of every message on the cell bus. LCM has none of its own: without it any host on the
// network could publish arm states, features or images, or move the arm. A sender seals the LCM encoding
// of a message with a 48-byte trailer: the key's id, HMAC-SHA256 over (channel, NUL, the encoding) under
// the cell's key, and a magic. A receiver opens it before anything else reads the bytes. The channel is
// under the tag, so a message cannot be replayed onto another channel; the encoding includes the
// type's fingerprint, so not as another type either. LCM tools (lcm-spy, lcm-logger, lcm-logplayer)
// see a message followed by 48 bytes they ignore.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "vgrip/msgs/reject.hpp"

namespace vgrip::msgs {

constexpr int kAuthTagBytes = 32;  ///< HMAC-SHA256
constexpr int kKeyIdBytes = 8;
constexpr int kSealBytes = kKeyIdBytes + kAuthTagBytes + 8;  ///< key id, tag, magic
constexpr int kMinKeyBytes = 32;

/// A key file that cannot be used: missing, readable by others than its owner, too short.
struct KeyFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

using KeyId = std::array<std::uint8_t, kKeyIdBytes>;
std::string to_hex(const KeyId& id);

/// The cell's shared secret: every node on the bus holds it (planner, tracker, simulator or arm and
/// camera drivers, viewer).
class CellKey {
 public:
  /// At least kMinKeyBytes bytes, else std::invalid_argument.
  explicit CellKey(std::vector<std::uint8_t> secret);
  /// The whole content of a file of mode 0600 or stricter (0400), at least kMinKeyBytes bytes.
  static CellKey from_file(const std::string& path);
  /// A fresh key from OpenSSL's random generator (for a run whose nodes share one process).
  static CellKey random();
  /// Writes a fresh random key to a new file created with mode 0600 (refuses to overwrite one).
  static void write_new_file(const std::string& path);
  const std::vector<std::uint8_t>& bytes() const { return secret_; }
  /// Names the key in a seal without giving it away: the first 8 bytes of SHA-256("vgrip key id", key).
  const KeyId& id() const { return id_; }

 private:
  std::vector<std::uint8_t> secret_;
  KeyId id_{};
};

/// What a node holds to speak on the bus. Default: insecure (sends unsigned, takes unsigned and signed
/// messages alike, the latter without checking them, so a signed recording replays --insecure as
/// recorded). With keys: signs with the first, takes only messages sealed with one of them (during a key
/// change the old and the new; see set_keys). A handle: copies share the keys, so a key change reaches
/// every node of a process at once. Thread-safe.
class BusAuth {
 public:
  BusAuth();
  explicit BusAuth(std::vector<CellKey> keys);
  static BusAuth insecure() { return BusAuth(); }
  bool secure() const;
  /// Replaces the keys: signs with keys[0] from now on, accepts every one of them (empty: insecure).
  void set_keys(std::vector<CellKey> keys);
  /// The ids of the keys accepted, the signing one first.
  std::vector<KeyId> key_ids() const;
  /// The message as it goes on the bus: encoding + seal (unchanged when insecure).
  std::vector<std::uint8_t> seal(const std::string& channel, std::vector<std::uint8_t> encoding) const;
  /// Checks a received message. Reject::None: its first *encoding_size bytes are the LCM encoding.
  /// Else Unsigned (no seal where keys are held), UnknownKey, Unauthenticated (tag does not verify);
  /// *detail says what.
  Reject open(const std::string& channel, const void* data, int size, int* encoding_size, std::string* detail) const;

 private:
  struct Keys;
  std::shared_ptr<Keys> keys_;
};

/// True when the last bytes of a message are a seal's magic (whatever its tag).
bool has_seal(const void* data, int size);

}  // namespace vgrip::msgs

namespace vgrip::msgs {

/// A key change without a stop. The node's key file F is looked at once a second: a file F.next beside
/// it is accepted as well (the new key on its way to every host); when F's content changes (F.next moved
/// onto it), the node signs with the new key and still accepts the old one for overlap_s, then drops it.
/// So: copy the new key to every host as F.next; once all have it, `mv F.next F` on each; within
/// overlap_s of the first move, the last. Each change is logged; a file that cannot be read keeps the
/// keys as they are (and says so).
class KeyFileWatch {
 public:
  /// Loads F (and F.next, if there) into auth now; throws KeyFileError as CellKey::from_file does.
  KeyFileWatch(std::string path, BusAuth auth, double overlap_s = 60);
  /// Call often with the node's steady clock (seconds); looks at the files once a second.
  void poll(double steady_s);
  std::string summary() const;  ///< "key 1a2b.. (accepting also 3c4d.. until 12.0 s)"

 private:
  void apply(double steady_s);
  std::string path_;
  BusAuth auth_;
  double overlap_s_, next_look_s_ = 0;
  std::vector<std::uint8_t> current_bytes_;
  std::optional<CellKey> current_, next_, old_;
  double old_until_s_ = 0;
};

}  // namespace vgrip::msgs
