#include "vgrip/runtime/order.hpp"

#include <limits>
#include <stdexcept>

namespace vgrip::runtime {

std::int64_t saturating_sub(std::int64_t a, std::int64_t b) {
  std::int64_t d = 0;
  if (!__builtin_sub_overflow(a, b, &d)) return d;
  return b < 0 ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
}

OrderConfig OrderConfig::strict() {
  OrderConfig c;
  c.max_seq_jump = std::numeric_limits<std::int64_t>::max();
  c.max_utime_jump_us = std::numeric_limits<std::int64_t>::max();
  c.confirm_first = false;
  c.resync_quiet_us = 0;
  return c;
}

StreamOrder::StreamOrder(OrderConfig cfg) : cfg_(cfg) {
  if (cfg_.confirm < 1 || cfg_.max_seq_jump < 1 || cfg_.max_utime_jump_us < 0)
    throw std::invalid_argument("stream order: confirm and max_seq_jump must be >= 1, max_utime_jump_us >= 0");
}

bool StreamOrder::follows(const Candidate& c, std::int64_t seq, std::int64_t utime) const {
  const std::int64_t ds = saturating_sub(seq, c.seq), du = saturating_sub(utime, c.utime);
  return ds > 0 && ds <= cfg_.max_seq_jump && du >= 0 && du <= cfg_.max_utime_jump_us;
}

void StreamOrder::adopt(std::int64_t seq, std::int64_t utime, std::int64_t steady_us) {
  have_ = true;
  last_seq_ = seq;
  last_utime_ = utime;
  last_accept_us_ = steady_us;
  cand_.reset();
}

StreamOrder::Verdict StreamOrder::hold(std::int64_t seq, std::int64_t utime, std::int64_t steady_us, bool back,
                                       std::string* detail) {
  if (cand_ && cand_->back == back && follows(*cand_, seq, utime)) {
    if (++cand_->followers >= cfg_.confirm) {
      const bool was_started = have_;
      const std::int64_t old_seq = last_seq_, old_utime = last_utime_;
      adopt(seq, utime, steady_us);
      if (!was_started) return Verdict::Accept;
      ++resyncs_;
      went_back_ = back;
      *detail = "re-synchronised from seq " + std::to_string(old_seq) + " utime " + std::to_string(old_utime) + " to seq " +
                std::to_string(seq) + " utime " + std::to_string(utime) +
                (back ? " (older messages only, for a while: the sender restarted or its clock was reset)"
                      : " (a jump ahead that the next messages confirmed)");
      return Verdict::Resync;
    }
    cand_->seq = seq;
    cand_->utime = utime;
  } else {
    cand_ = Candidate{seq, utime, 0, back};
  }
  if (!have_) {
    *detail = "seq " + std::to_string(seq) + " utime " + std::to_string(utime) + " begins the stream: held until the next message follows it";
    return Verdict::Starting;
  }
  *detail = back ? "seq " + std::to_string(seq) + " utime " + std::to_string(utime) + " older than the stream (seq " +
                         std::to_string(last_seq_) + " utime " + std::to_string(last_utime_) + ") after a quiet spell: held until confirmed"
                   : "seq " + std::to_string(seq) + " utime " + std::to_string(utime) + " jumps ahead of the stream (seq " +
                         std::to_string(last_seq_) + " utime " + std::to_string(last_utime_) + "): held until confirmed";
  return Verdict::Held;
}

StreamOrder::Verdict StreamOrder::take(std::int64_t seq, std::int64_t utime, std::int64_t steady_us, std::string* detail) {
  if (!have_) {
    if (!cfg_.confirm_first) {
      adopt(seq, utime, steady_us);
      return Verdict::Accept;
    }
    return hold(seq, utime, steady_us, false, detail);
  }
  if (seq == last_seq_) {
    *detail = "seq " + std::to_string(seq) + " again";
    return Verdict::Duplicate;
  }
  const std::int64_t ds = saturating_sub(seq, last_seq_), du = saturating_sub(utime, last_utime_);
  if (ds > 0 && du >= 0) {
    if (ds <= cfg_.max_seq_jump && du <= cfg_.max_utime_jump_us) {
      adopt(seq, utime, steady_us);
      return Verdict::Accept;
    }
    return hold(seq, utime, steady_us, false, detail);
  }
  if (cfg_.resync_quiet_us > 0 && saturating_sub(steady_us, last_accept_us_) >= cfg_.resync_quiet_us)
    return hold(seq, utime, steady_us, true, detail);
  *detail = ds <= 0 ? "seq " + std::to_string(seq) + " after " + std::to_string(last_seq_)
                    : "utime " + std::to_string(utime) + " before " + std::to_string(last_utime_);
  return Verdict::OutOfOrder;
}

}  // namespace vgrip::runtime
