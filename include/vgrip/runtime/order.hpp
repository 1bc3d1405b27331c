// Ordering of one input stream that no single message can poison, signed or not (a sender with a wrong
// clock, a restarted driver or a corrupted packet are faults, not only attacks). The stream's high-water
// marks (seq, utime) move by small steps only; a message that jumps ahead of them by more than a window
// is held, and the stream moves there only when the next messages follow it; older messages are dropped,
// unless nothing has been accepted for a while, when they are the stream now (its sender restarted, its
// clock was reset) and the stream re-synchronises to them, saying so.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace vgrip::runtime {

/// a - b, saturated at the int64 limits (a forged or corrupted value gives a huge difference, not
/// signed overflow).
std::int64_t saturating_sub(std::int64_t a, std::int64_t b);

struct OrderConfig {
  std::int64_t max_seq_jump = 10000;           ///< a seq further ahead of the stream than this is held
  std::int64_t max_utime_jump_us = 2000000;    ///< a utime further ahead than this is held, us
  int confirm = 1;                             ///< in-order messages close to a held one that move the stream there
  bool confirm_first = true;                   ///< the stream's first message is held like a jump
  /// Older messages while nothing was accepted for this long (the receiver's steady clock) re-synchronise
  /// the stream to them, once confirmed. <= 0: never (arm commands: never a lower seq).
  std::int64_t resync_quiet_us = 200000;

  /// Arm commands: no window ahead (the arm's guard bounds seq and utime by its own clock), never back.
  static OrderConfig strict();
};

class StreamOrder {
 public:
  enum class Verdict {
    Accept,      ///< in order: hand it on
    Resync,      ///< the stream moved to it (a confirmed jump ahead, or re-synchronised back): hand it on
    Duplicate,   ///< the same seq as the newest accepted
    OutOfOrder,  ///< older than the stream
    Held,        ///< a jump ahead (or back, after a quiet spell) waiting for confirmation
    Starting,    ///< the stream has not begun: this one waits for the next to follow it (not a fault)
  };
  explicit StreamOrder(OrderConfig cfg = {});
  /// Decides on a message with (seq, utime) arriving at steady_us on the receiver's own clock; *detail
  /// says why unless Accept.
  Verdict take(std::int64_t seq, std::int64_t utime, std::int64_t steady_us, std::string* detail);
  bool started() const { return have_; }
  std::int64_t last_seq() const { return last_seq_; }
  std::int64_t last_utime() const { return last_utime_; }
  std::int64_t resyncs() const { return resyncs_; }
  /// Set by the last Resync: the stream went back in time (its clock was reset, its sender restarted).
  bool went_back() const { return went_back_; }

 private:
  struct Candidate {
    std::int64_t seq, utime;
    int followers;
    bool back;
  };
  bool follows(const Candidate& c, std::int64_t seq, std::int64_t utime) const;
  Verdict hold(std::int64_t seq, std::int64_t utime, std::int64_t steady_us, bool back, std::string* detail);
  void adopt(std::int64_t seq, std::int64_t utime, std::int64_t steady_us);
  OrderConfig cfg_;
  bool have_ = false, went_back_ = false;
  std::int64_t last_seq_ = 0, last_utime_ = 0, last_accept_us_ = 0, resyncs_ = 0;
  std::optional<Candidate> cand_;
};

/// The node's notion of now: message time, moved only by messages its inputs accepted (so by windowed
/// steps, StreamOrder) and set back when an input re-synchronised back in time.
class MessageClock {
 public:
  std::int64_t now() const { return now_utime_; }
  bool started() const { return now_utime_ != INT64_MIN; }
  void advance(std::int64_t utime) {
    if (utime > now_utime_) now_utime_ = utime;
  }
  void reset_to(std::int64_t utime) { now_utime_ = utime; }

 private:
  std::int64_t now_utime_ = INT64_MIN;
};

}  // namespace vgrip::runtime
