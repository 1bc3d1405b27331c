// Authentication of arm commands: an HMAC-SHA256 tag over the encoded arm_command_t with its tag
// bytes zeroed, keyed by a shared secret. LCM has no authentication of its own; without this any
// packet on the multicast group could move the arm.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "vgrip/arm_command_t.hpp"

namespace vgrip::msgs {

constexpr int kAuthTagBytes = 32;  ///< HMAC-SHA256
constexpr int kMinKeyBytes = 32;

/// A key file that cannot be used: missing, readable by others than its owner, too short.
struct KeyFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The shared secret of the planner (signs) and the arm side (verifies).
class CommandKey {
 public:
  /// At least kMinKeyBytes bytes, else std::invalid_argument.
  explicit CommandKey(std::vector<std::uint8_t> secret);
  /// The whole content of a file of mode 0600 or stricter (0400), at least kMinKeyBytes bytes.
  static CommandKey from_file(const std::string& path);
  /// A fresh key from OpenSSL's random generator (for a run whose nodes share one process).
  static CommandKey random();
  /// Writes a fresh random key to a new file created with mode 0600 (refuses to overwrite one).
  static void write_new_file(const std::string& path);
  const std::vector<std::uint8_t>& bytes() const { return secret_; }

 private:
  std::vector<std::uint8_t> secret_;
};

/// Sets m.auth to the tag of m under key (auth_size = kAuthTagBytes).
void sign(arm_command_t& m, const CommandKey& key);
/// True when m carries a tag of kAuthTagBytes that matches its content under key (constant-time compare).
bool verify(const arm_command_t& m, const CommandKey& key);

}  // namespace vgrip::msgs
