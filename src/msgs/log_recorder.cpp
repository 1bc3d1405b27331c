#include "vgrip/msgs/log_recorder.hpp"

#include <stdexcept>

#include "vgrip/camera/clock.hpp"

namespace vgrip::msgs {

LogRecorder::LogRecorder(lcm::LCM& lcm, const std::string& path, const std::vector<std::string>& patterns,
                         std::function<std::int64_t()> clock)
    : lcm_(lcm), log_(std::make_unique<lcm::LogFile>(path, "w")), clock_(std::move(clock)) {
  if (!log_->good()) throw std::runtime_error("cannot write the LCM log " + path);
  if (!clock_) clock_ = realtime_now_us;
  for (const std::string& p : patterns) subs_.push_back(lcm_subscribe(lcm_.getUnderlyingLCM(), p.c_str(), &LogRecorder::on_c_message, this));
}

LogRecorder::~LogRecorder() {
  for (lcm_subscription_t* s : subs_)
    if (s) lcm_unsubscribe(lcm_.getUnderlyingLCM(), s);
}

void LogRecorder::on_c_message(const lcm_recv_buf_t* rbuf, const char* channel, void* self) {
  auto* r = static_cast<LogRecorder*>(self);
  lcm::LogEvent ev;
  ev.eventnum = r->written_;
  ev.timestamp = r->clock_();
  ev.channel = channel;
  ev.datalen = static_cast<std::int32_t>(rbuf->data_size);
  ev.data = rbuf->data;
  if (r->log_->writeEvent(&ev) == 0) ++r->written_;
}

}  // namespace vgrip::msgs
