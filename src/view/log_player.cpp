#include "vgrip/view/log_player.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace vgrip::view {

namespace {
constexpr std::uint32_t kMagic = 0xEDA1DA01;  // every event of an LCM log starts with it (big-endian)
constexpr std::int64_t kBucketUs = 250000;
constexpr std::int32_t kMaxChannel = 256, kMaxData = 256 << 20;

std::uint64_t be(const unsigned char* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}
}  // namespace

LogPlayer::LogPlayer(const std::string& path, std::function<void(double)> progress, std::function<bool(const std::string&)> scan,
                     std::function<void(const LogEvent&)> on_event, double window_s)
    : window_s_(window_s) {
  if (!(window_s > 0)) throw std::invalid_argument("LogPlayer: window_s must be > 0");
  f_ = std::fopen(path.c_str(), "rb");
  if (!f_) throw std::runtime_error("cannot read the log " + path);
  std::fseek(f_, 0, SEEK_END);
  size_ = ftello(f_);
  const double size = static_cast<double>(size_);
  std::fseek(f_, 0, SEEK_SET);
  LogEvent ev;
  long long off = 0;
  std::int64_t next_bucket = 0;
  double next_report = 0.1;
  for (;;) {
    const long long at = ftello(f_);
    if (!read_event(ev, scan && on_event ? &scan : nullptr, false, &off)) break;
    if (events_ == 0) start_us_ = next_bucket = ev.timestamp_us;
    if (ev.timestamp_us < end_us_) {
      // LCM logs are written in arrival order; a clock that stepped back still plays in file order.
      ev.timestamp_us = end_us_;
    }
    end_us_ = ev.timestamp_us;
    if (ev.timestamp_us >= next_bucket) {
      index_.push_back({ev.timestamp_us, at});
      next_bucket = ev.timestamp_us - (ev.timestamp_us - start_us_) % kBucketUs + kBucketUs;
    }
    ++events_;
    if (scan && on_event && scan(ev.channel)) on_event(ev);
    if (progress && size > 0 && at / size >= next_report) {
      progress(at / size);
      next_report += 0.1;
    }
  }
  if (progress) progress(1.0);
  if (events_ == 0) {
    std::fclose(f_);
    f_ = nullptr;
    throw std::runtime_error("the log " + path + " holds no event" + (truncated_ ? " (damaged at its start)" : ""));
  }
  pos_us_ = start_us_ - 1;
  fseeko(f_, 0, SEEK_SET);
}

LogPlayer::~LogPlayer() {
  if (f_) std::fclose(f_);
}

bool LogPlayer::read_event(LogEvent& ev, const std::function<bool(const std::string&)>* want, bool all, long long* offset_before) {
  if (offset_before) *offset_before = ftello(f_);
  unsigned char h[28];
  const std::size_t got = std::fread(h, 1, sizeof h, f_);
  if (got == 0 && std::feof(f_)) return false;
  if (got != sizeof h || be(h, 4) != kMagic) {
    truncated_ = true;
    return false;
  }
  ev.timestamp_us = static_cast<std::int64_t>(be(h + 12, 8));
  const auto clen = static_cast<std::int32_t>(be(h + 20, 4));
  const auto dlen = static_cast<std::int32_t>(be(h + 24, 4));
  if (clen <= 0 || clen > kMaxChannel || dlen < 0 || dlen > kMaxData) {
    truncated_ = true;
    return false;
  }
  ev.channel.resize(static_cast<std::size_t>(clen));
  if (std::fread(ev.channel.data(), 1, ev.channel.size(), f_) != ev.channel.size()) {
    truncated_ = true;
    return false;
  }
  if (all || (want && (*want)(ev.channel))) {
    ev.data.resize(static_cast<std::size_t>(dlen));
    if (std::fread(ev.data.data(), 1, ev.data.size(), f_) != ev.data.size()) {
      truncated_ = true;
      return false;
    }
  } else {
    ev.data.clear();
    if (ftello(f_) + dlen > size_ || fseeko(f_, dlen, SEEK_CUR) != 0) {
      truncated_ = true;
      return false;
    }
  }
  return true;
}

void LogPlayer::feed_until(std::int64_t until_us, Scene& scene) {
  const std::int64_t from_us = until_us - static_cast<std::int64_t>(std::llround(window_s_ * 1e6));
  for (;;) {
    if (!has_pending_) {
      if (!read_event(pending_, nullptr, true)) break;
      pending_.timestamp_us = std::max(pending_.timestamp_us, pos_us_);
      has_pending_ = true;
    }
    if (pending_.timestamp_us > until_us) break;
    has_pending_ = false;
    if (pending_.timestamp_us >= from_us)
      scene.take(pending_.channel, pending_.data.data(), static_cast<int>(pending_.data.size()), pending_.timestamp_us);
    pos_us_ = pending_.timestamp_us;
  }
  pos_us_ = std::max(pos_us_, until_us);
  scene.forget_before(from_us);
}

void LogPlayer::seek(double t_s, Scene& scene) {
  const double t = std::clamp(std::isfinite(t_s) ? t_s : 0.0, 0.0, duration_s());
  const std::int64_t until = start_us_ + static_cast<std::int64_t>(std::llround(t * 1e6));
  const std::int64_t from = until - static_cast<std::int64_t>(std::llround(window_s_ * 1e6));
  auto it = std::upper_bound(index_.begin(), index_.end(), from, [](std::int64_t u, const Entry& e) { return u < e.timestamp_us; });
  const long long off = it == index_.begin() ? 0 : std::prev(it)->offset;
  scene.clear();
  std::clearerr(f_);
  fseeko(f_, off, SEEK_SET);
  has_pending_ = false;
  pos_us_ = std::numeric_limits<std::int64_t>::min();
  feed_until(until, scene);
}

void LogPlayer::advance(double t_s, Scene& scene) {
  const double t = std::clamp(std::isfinite(t_s) ? t_s : 0.0, 0.0, duration_s());
  const std::int64_t until = start_us_ + static_cast<std::int64_t>(std::llround(t * 1e6));
  if (until < pos_us_) return seek(t, scene);
  feed_until(until, scene);
}

}  // namespace vgrip::view
