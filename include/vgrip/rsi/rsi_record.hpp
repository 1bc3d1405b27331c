// A recording of an RSI link as the node saw it, for replaying offline (the tests; a plant's session looked
// at later): one line per event in the order the node handled it, t in microseconds since the recording began.
//   D t n BYTES   a controller datagram, its n bytes as they came (any bytes: n says where they end)
//   A t n BYTES   the answer sent to it
//   C t n HEX     an arm command the node's guard let through: its arm_command_t encoding, n bytes as hex
//   L t           the link lost (no datagram for the silence window)
// A first line "# vgrip rsi recording 1 cycle_ms C" names the format and the cycle.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace vgrip::rsi {

struct RsiRecordEntry {
  char kind = 0;  ///< 'D', 'A', 'C' or 'L'
  std::int64_t t_us = 0;
  std::string bytes;  ///< the datagram or answer; for 'C' the command's encoding (decoded from hex)
};

/// Writes a recording; buffered (nothing allocated per event), flushed by flush() and when destroyed.
class RsiRecorder {
 public:
  RsiRecorder(const std::string& path, double cycle_ms);  ///< throws std::runtime_error when it cannot open path
  ~RsiRecorder();
  RsiRecorder(const RsiRecorder&) = delete;
  RsiRecorder& operator=(const RsiRecorder&) = delete;
  void datagram(std::int64_t t_us, std::string_view bytes) { put('D', t_us, bytes); }
  void answer(std::int64_t t_us, std::string_view bytes) { put('A', t_us, bytes); }
  void command(std::int64_t t_us, std::string_view encoded);
  void link_lost(std::int64_t t_us);
  void flush();
  /// Whether every write so far reached the file's buffer (false: the disk is full or gone, said once).
  bool good() const { return good_; }

 private:
  void put(char kind, std::int64_t t_us, std::string_view bytes);
  void check(bool ok);
  std::FILE* f_ = nullptr;
  std::string path_;
  std::vector<char> buffer_;
  bool good_ = true;
};

/// Reads a recording written by RsiRecorder; throws std::runtime_error naming the line that is not one.
std::vector<RsiRecordEntry> read_rsi_recording(const std::string& path);

}  // namespace vgrip::rsi
