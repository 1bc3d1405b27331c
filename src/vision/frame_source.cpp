#include "vgrip/vision/frame_source.hpp"

#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <stdexcept>
#include <thread>

#include "cv_gray.hpp"
#include "vgrip/vision/image_sequence.hpp"

namespace vgrip {

namespace {

std::int64_t monotonic_now_us() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

bool all_digits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

}  // namespace

struct FrameSource::Impl {
  std::string spec;
  FrameSourceConfig cfg;
  SourceKind kind = SourceKind::Recording;
  cv::VideoCapture cap;
  std::unique_ptr<ImageSequence> recording;
  std::optional<std::chrono::steady_clock::time_point> t0;
  std::int64_t index = 0;
  std::atomic<bool> interrupted{false};
};

FrameSource::FrameSource(const std::string& spec, const FrameSourceConfig& cfg) : impl_(std::make_unique<Impl>()) {
  if (!(cfg.fps > 0 && cfg.fps <= 1000)) throw std::invalid_argument("camera source: fps must be in (0, 1000]");
  if (!(cfg.latency_s >= 0 && cfg.latency_s < 10)) throw std::invalid_argument("camera source: latency must be in [0, 10) s");
  Impl& m = *impl_;
  m.spec = spec;
  m.cfg = cfg;
  if (spec.rfind("/dev/video", 0) == 0 || all_digits(spec)) {
    m.kind = SourceKind::Device;
    const bool opened = all_digits(spec) ? m.cap.open(std::stoi(spec), cv::CAP_V4L2) : m.cap.open(spec, cv::CAP_V4L2);
    if (!opened) throw std::runtime_error("camera " + spec + ": V4L2 cannot open it");
    m.cap.set(cv::CAP_PROP_FPS, cfg.fps);
  } else if (spec.find('!') != std::string::npos) {
    m.kind = SourceKind::Gstreamer;
    if (!m.cap.open(spec, cv::CAP_GSTREAMER)) throw std::runtime_error("camera pipeline '" + spec + "': GStreamer cannot open it");
  } else {
    m.recording = std::make_unique<ImageSequence>(spec);
  }
}

FrameSource::~FrameSource() = default;

void FrameSource::start(std::chrono::steady_clock::time_point t0) { impl_->t0 = t0; }

void FrameSource::interrupt() { impl_->interrupted = true; }

SourceKind FrameSource::kind() const { return impl_->kind; }
const std::string& FrameSource::spec() const { return impl_->spec; }

std::optional<SourceFrame> FrameSource::next() {
  Impl& m = *impl_;
  SourceFrame f;
  f.index = m.index;
  if (m.recording) {
    if (!m.t0) m.t0 = std::chrono::steady_clock::now();
    const auto due = *m.t0 + std::chrono::microseconds(static_cast<std::int64_t>(std::llround(1e6 * static_cast<double>(m.index) / m.cfg.fps)));
    std::optional<SequenceFrame> s = m.recording->next();  // read ahead of its time: the file's reading is not its exposure
    if (!s) return std::nullopt;
    while (std::chrono::steady_clock::now() < due) {  // in slices, so that interrupt() is heard at a slow rate
      if (m.interrupted) return std::nullopt;
      std::this_thread::sleep_until(std::min(due, std::chrono::steady_clock::now() + std::chrono::milliseconds(20)));
    }
    const auto late = std::chrono::steady_clock::now() - due;
    f.exposure_us = realtime_now_us() - std::chrono::duration_cast<std::chrono::microseconds>(late).count();
    f.image = std::move(s->image);
    ++m.index;
    return f;
  }
  cv::Mat img;
  if (!m.cap.read(img) || img.empty()) {
    if (m.kind == SourceKind::Device) throw std::runtime_error("camera " + m.spec + ": no frame from the device");
    return std::nullopt;  // a pipeline at its end of stream
  }
  const std::int64_t now = realtime_now_us();
  f.exposure_us = now - static_cast<std::int64_t>(std::llround(m.cfg.latency_s * 1e6));
  if (m.kind == SourceKind::Device) {
    // V4L2's buffer timestamp (OpenCV's POS_MSEC on that backend) is on CLOCK_MONOTONIC: moved to the
    // real-time clock by how long ago it was, where that is plausible (under a second).
    const double ts_ms = m.cap.get(cv::CAP_PROP_POS_MSEC);
    const std::int64_t age = monotonic_now_us() - static_cast<std::int64_t>(std::llround(ts_ms * 1e3));
    if (ts_ms > 0 && age >= 0 && age < 1000000) {
      f.exposure_us = now - age;
      f.driver_time = true;
    }
  }
  f.image = gray_from_mat(img);
  ++m.index;
  return f;
}

}  // namespace vgrip
