#include "vgrip/sim/rsi_controller.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <spdlog/spdlog.h>
#include <stdexcept>

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/rsi/udp_address.hpp"

namespace vgrip::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr std::uint64_t kFirstIpoc = 1000000;
using Clock = std::chrono::steady_clock;

double steady_s() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

}  // namespace

RsiController::RsiController(const ArmModel& model, const RsiControllerConfig& cfg) : model_(model), cfg_(cfg) {
  if (!(cfg.cycle_s >= 0.001 && cfg.cycle_s <= 0.1)) throw std::invalid_argument("RSI cycle: 1 to 100 ms");
  if (cfg.max_late < 1) throw std::invalid_argument("RSI: the late answers that stop the motion must be at least 1");
  const sockaddr_in peer = rsi::parse_udp_address(cfg.peer, "--rsi-peer", 1);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("RSI socket: ") + std::strerror(errno));
  // Connected: only the sensor's answers come in, and send() needs no address.
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    throw std::runtime_error("RSI: cannot address " + cfg.peer + ": " + why);
  }
}

RsiController::~RsiController() {
  quit_ = true;
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) ::close(fd_);
}

void RsiController::start(const Joints& q) {
  {
    std::lock_guard<std::mutex> l(m_);
    q_start_ = q_actual_ = set_from_ = set_to_ = out_.q = q;
    out_.qd.setZero();
    set_t0_ = steady_s();
  }
  thread_ = std::thread([this] { run(); });
}

void RsiController::report(const Joints& q, const rsi::GripperInputs& g) {
  std::lock_guard<std::mutex> l(m_);
  q_actual_ = q;
  gripper_ = g;
}

RsiSetpoint RsiController::setpoint() const {
  std::lock_guard<std::mutex> l(m_);
  RsiSetpoint s = out_;
  // The fine interpolator: from the previous correction to the new one over one cycle.
  const double u = std::clamp((steady_s() - set_t0_) / cfg_.cycle_s, 0.0, 1.0);
  s.q = set_from_ + u * (set_to_ - set_from_);
  s.qd = u < 1.0 ? Joints((set_to_ - set_from_) / cfg_.cycle_s) : Joints(Joints::Zero());
  return s;
}

RsiControllerCounters RsiController::counters() const {
  std::lock_guard<std::mutex> l(m_);
  return n_;
}

rsi::LatencyHistogram RsiController::round_trip() const {
  std::lock_guard<std::mutex> l(m_);
  return rtt_;
}

void RsiController::run() {
  const auto cycle = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(cfg_.cycle_s));
  const std::uint64_t ipoc_step = static_cast<std::uint64_t>(std::lround(cfg_.cycle_s * 1e3));
  std::uint64_t ipoc = kFirstIpoc;
  int late_in_row = 0;
  char buf[2048], in[2048];
  auto next = Clock::now();
  Joints q_sent = q_start_;
  while (!quit_) {
    rsi::RobotDatagram d;
    {
      std::lock_guard<std::mutex> l(m_);
      const Joints step = (q_actual_ - q_sent).cwiseAbs().cwiseQuotient(model_.limits().max_velocity * cfg_.cycle_s);
      n_.max_step_ratio = std::max(n_.max_step_ratio, step.maxCoeff());
      q_sent = q_actual_;
      const Transform X_RT = model_.forward(q_actual_) * cfg_.X_F_tool;
      const KukaFrame f = kuka_from_transform(cfg_.X_R_base.inverse() * X_RT);
      d.r_ist = {f.x_mm, f.y_mm, f.z_mm, f.a_deg, f.b_deg, f.c_deg};
      d.has_r_ist = true;
      for (int i = 0; i < 6; ++i) {
        d.ai_pos[static_cast<std::size_t>(i)] = q_actual_[i] / kDeg;
        d.as_pos[static_cast<std::size_t>(i)] = set_to_[i] / kDeg;
      }
      d.has_as_pos = true;
      d.delay = n_.late;
      d.has_delay = true;
      d.gripper = gripper_;
      d.has_gripper = true;
    }
    d.ipoc = ipoc;
    const std::size_t len = rsi::write_robot(d, buf, sizeof buf);
    const auto t_send = Clock::now();
    next += cycle;
    if (len > 0 && ::send(fd_, buf, len, 0) >= 0) {
      std::lock_guard<std::mutex> l(m_);
      ++n_.sent;
    }
    bool got = false;
    rsi::SensorAnswer a;
    while (!got && !quit_) {
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(next - Clock::now()).count();
      if (left <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      const timespec ts{static_cast<time_t>(left / 1000000), static_cast<long>(left % 1000000) * 1000};
      if (::ppoll(&p, 1, &ts, nullptr) <= 0) continue;
      const ssize_t r = ::recv(fd_, in, sizeof in, 0);
      if (r <= 0) continue;  // ECONNREFUSED: no sensor there yet
      if (rsi::parse_answer(std::string_view(in, static_cast<std::size_t>(r)), a) != rsi::ParseError::None) {
        std::lock_guard<std::mutex> l(m_);
        ++n_.malformed;
        continue;
      }
      if (a.ipoc != ipoc) {  // an earlier cycle's answer, come too late (counted late already), or an IPOC never sent
        const bool earlier = a.ipoc >= kFirstIpoc && a.ipoc < ipoc && (ipoc - a.ipoc) % ipoc_step == 0;
        std::lock_guard<std::mutex> l(m_);
        ++(earlier ? n_.stale : n_.wrong_ipoc);
        continue;
      }
      got = true;
    }
    {
      std::lock_guard<std::mutex> l(m_);
      if (got) {
        ++n_.answered;
        late_in_row = 0;
        rtt_.add(std::chrono::duration<double, std::micro>(Clock::now() - t_send).count());
        if (!n_.stopped) {
          Joints target;
          for (int i = 0; i < 6; ++i) target[i] = q_start_[i] + a.ak[static_cast<std::size_t>(i)] * kDeg;
          // Where the interpolator is now is where the next cycle starts from.
          const double u = std::clamp((steady_s() - set_t0_) / cfg_.cycle_s, 0.0, 1.0);
          set_from_ = set_from_ + u * (set_to_ - set_from_);
          const JointLimits& L = model_.limits();
          set_to_ = target.cwiseMax(L.lower).cwiseMin(L.upper);  // a controller never commands past its software limits
          set_t0_ = steady_s();
          if (a.has_grip) out_.has_grip = true, out_.grip_close = a.grip_close;
        }
      } else {
        ++n_.late;
        if (++late_in_row >= cfg_.max_late && !n_.stopped) {
          n_.stopped = true;
          spdlog::error("sim: RSI: {} late answers in a row: the motion is stopped", late_in_row);
        }
      }
      if (n_.stopped) {  // the axes stay where the interpolator got to
        const double u = std::clamp((steady_s() - set_t0_) / cfg_.cycle_s, 0.0, 1.0);
        set_from_ = set_to_ = set_from_ + u * (set_to_ - set_from_);
      }
    }
    ipoc += ipoc_step;
    std::this_thread::sleep_until(next);
  }
}

}  // namespace vgrip::sim
