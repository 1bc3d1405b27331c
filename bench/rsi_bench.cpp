#include "vgrip/bench/rsi_bench.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "vgrip/rsi/rsi_driver.hpp"
#include "vgrip/rsi/rsi_node.hpp"
#include "vgrip/rsi/udp.hpp"
#include "vgrip/sim/rsi_controller.hpp"

namespace vgrip::bench {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kDeg = M_PI / 180.0;

/// Processes that spin until killed: every core busy.
struct Spinners {
  std::vector<pid_t> pids;
  explicit Spinners(int n) {
    for (int i = 0; i < n; ++i) {
      const pid_t p = ::fork();
      if (p == 0) {
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives the bench
        volatile unsigned long x = 0;
        for (;;) x = x + 1;
      }
      if (p > 0) pids.push_back(p);
    }
  }
  ~Spinners() {
    for (pid_t p : pids) ::kill(p, SIGKILL);
    for (pid_t p : pids) ::waitpid(p, nullptr, 0);
  }
};

/// The floor: a UDP socket on 127.0.0.1 that answers each datagram with a fixed correction and its IPOC,
/// found by a string search (no parsing, no arm), with the same histogram as the node.
struct BareAnswerer {
  rsi::UdpSocket sock = rsi::UdpSocket::bound(rsi::parse_udp_address("127.0.0.1:0", "bench rsi", 0), "bench rsi: 127.0.0.1:0");
  int fd = sock.fd(), port = sock.port();
  rsi::LatencyHistogram latency;
  bool poll_once(int timeout_ms) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return true;
    char in[4096], out[256];
    sockaddr_in from{};
    socklen_t from_len = sizeof from;
    const ssize_t r = ::recvfrom(fd, in, sizeof in, 0, reinterpret_cast<sockaddr*>(&from), &from_len);
    const auto t0 = Clock::now();
    if (r <= 0) return true;
    const std::string_view s(in, static_cast<std::size_t>(r));
    const std::size_t a = s.find("<IPOC>"), b = s.find("</IPOC>");
    if (a == std::string_view::npos || b == std::string_view::npos || b < a) return true;
    const std::string_view ipoc = s.substr(a + 6, b - a - 6);
    int n = std::snprintf(out, sizeof out, "<Sen Type=\"ImFree\"><AK A1=\"0\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/><IPOC>%.*s</IPOC></Sen>",
                          static_cast<int>(ipoc.size()), ipoc.data());
    ::sendto(fd, out, static_cast<std::size_t>(n), 0, reinterpret_cast<const sockaddr*>(&from), from_len);
    latency.add(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    return true;
  }
};

struct Row {
  std::string phase, answerer;
  std::int64_t sent = 0, answered = 0, late = 0;
  rsi::LatencyHistogram answer, round_trip;
};

bool set_realtime(int priority) {
  if (priority <= 0) return false;
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

/// One phase: the simulated controller sends a datagram every cycle to an answerer in a thread of its own
/// for opt.seconds; the arm's axes follow the correction exactly.
Row run_phase(const std::string& phase, bool vgrip_node, const RsiBenchOptions& opt, bool& rt_ok) {
  const ArmModel model;
  Row row;
  row.phase = phase;
  row.answerer = vgrip_node ? "vgrip arm rsi (RsiNode)" : "bare answerer";
  std::atomic<bool> quit{false};
  std::unique_ptr<lcm::LCM> lcm;
  std::unique_ptr<rsi::RsiNode> node;
  std::unique_ptr<BareAnswerer> bare;
  int port = 0;
  if (vgrip_node) {
    lcm = std::make_unique<lcm::LCM>("memq://");
    rsi::RsiNodeConfig nc;
    nc.bind = "127.0.0.1:0";
    nc.driver.cycle_s = opt.cycle_ms * 1e-3;
    nc.silence_s = 1.0;
    node = std::make_unique<rsi::RsiNode>(*lcm, nc);
    port = node->port();
  } else {
    bare = std::make_unique<BareAnswerer>();
    port = bare->port;
  }
  std::atomic<bool> rt{false};
  std::thread answerer([&] {
    rt = set_realtime(opt.rt_priority);
    while (!quit) {
      if (node) node->spin_once(0.01);
      else bare->poll_once(10);
    }
  });
  sim::RsiControllerConfig cc;
  cc.peer = "127.0.0.1:" + std::to_string(port);
  cc.cycle_s = opt.cycle_ms * 1e-3;
  cc.max_late = 1 << 30;
  sim::RsiController ctl(model, cc);
  const Joints q0 = (Joints() << 10, -80, 100, 0, 40, 0).finished() * kDeg;
  ctl.start(q0);
  const auto t_end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(opt.seconds));
  while (Clock::now() < t_end) {
    const sim::RsiSetpoint sp = ctl.setpoint();
    ctl.report(sp.q, 0.0, rsi::GripperInputs{});
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const sim::RsiControllerCounters n = ctl.counters();
  row.round_trip = ctl.round_trip();
  quit = true;
  answerer.join();
  rt_ok = rt_ok && rt;
  row.sent = n.sent;
  row.answered = n.answered;
  row.late = n.late;
  row.answer = node ? node->latency() : bare->latency;
  return row;
}

/// The driver alone, in process: ns per datagram (parse, checks, controller step, answer) in a mode.
double driver_ns(const std::function<void(rsi::RsiDriver&, int)>& command_at, int n) {
  const ArmModel model;
  rsi::RsiDriver drv(model, Transform(Eigen::Translation3d(0, 0, 0.2)), rsi::RsiDriverConfig{});
  Joints q = (Joints() << 10, -80, 100, 0, 40, 0).finished() * kDeg;
  const Joints q_start = q;
  rsi::RobotDatagram d;
  char in[2048], out[512];
  double total = 0;
  for (int k = 0; k < n; ++k) {
    command_at(drv, k);
    d.ipoc = 1000 + 4 * static_cast<std::uint64_t>(k);
    for (int i = 0; i < 6; ++i) d.ai_pos[static_cast<std::size_t>(i)] = q[i] / kDeg;
    const std::size_t len = rsi::write_robot(d, in, sizeof in);
    const auto t0 = Clock::now();
    const std::size_t m = drv.on_datagram(std::string_view(in, len), out, sizeof out);
    total += std::chrono::duration<double, std::nano>(Clock::now() - t0).count();
    rsi::SensorAnswer a;
    if (m > 0 && rsi::parse_answer(std::string_view(out, m), a) == rsi::ParseError::None)
      for (int i = 0; i < 6; ++i) q[i] = q_start[i] + a.ak[static_cast<std::size_t>(i)] * kDeg;
  }
  return total / n;
}

void print_row(const Row& r) {
  std::printf("%-24s %-24s %9lld %6lld %8.0f %8.0f %8.0f %9.0f %8.0f %8.0f\n", r.phase.c_str(), r.answerer.c_str(),
              static_cast<long long>(r.sent), static_cast<long long>(r.late), r.answer.quantile(0.5), r.answer.quantile(0.99),
              r.answer.max_us, r.round_trip.quantile(0.5), r.round_trip.quantile(0.99), r.round_trip.max_us);
}

}  // namespace

int run_rsi_bench(const RsiBenchOptions& opt) {
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  const int spinners = opt.spinners > 0 ? opt.spinners : std::max(1, cores);
  std::printf("RSI at %.0f ms against the clock over UDP on 127.0.0.1, %.1f s per phase; loaded: %d spinning processes on %d cores\n",
              opt.cycle_ms, opt.seconds, spinners, cores);
  std::printf("%-24s %-24s %9s %6s %8s %8s %8s %9s %8s %8s\n", "phase", "answerer", "datagrams", "late", "ans p50", "ans p99",
              "ans max", "rtt p50", "rtt p99", "rtt max");
  std::printf("%-24s %-24s %9s %6s %8s %8s %8s %9s %8s %8s\n", "", "", "", "", "us", "us", "us", "us", "us", "us");
  bool rt_ok = true;
  std::vector<Row> rows;
  for (const bool loaded : {false, true}) {
    std::unique_ptr<Spinners> spin;
    if (loaded) spin = std::make_unique<Spinners>(spinners);
    for (const bool node : {false, true}) {
      const std::string phase = loaded ? "all cores busy" : "idle";
      if (opt.progress) std::fprintf(stderr, "bench rsi: %s, %s ...\n", phase.c_str(), node ? "vgrip arm rsi" : "bare answerer");
      rows.push_back(run_phase(phase, node, opt, rt_ok));
      print_row(rows.back());
    }
  }
  if (opt.rt_priority > 0)
    std::printf("answering thread SCHED_FIFO %d: %s\n", opt.rt_priority, rt_ok ? "granted" : "refused here (no CAP_SYS_NICE): ran SCHED_OTHER");
  for (std::size_t i = 0; i + 1 < rows.size(); i += 2)
    std::printf("%s: vgrip's round trip p50 / p99 %.2fx / %.2fx the bare answerer's\n", rows[i].phase.c_str(),
                rows[i + 1].round_trip.quantile(0.5) / std::max(1.0, rows[i].round_trip.quantile(0.5)),
                rows[i + 1].round_trip.quantile(0.99) / std::max(1.0, rows[i].round_trip.quantile(0.99)));
  // The driver alone: what the node spends on one datagram, per mode.
  constexpr int kN = 20000;
  const double hold = driver_ns([](rsi::RsiDriver&, int) {}, kN);
  const double ptp = driver_ns(
      [](rsi::RsiDriver& d, int k) {
        if (k != 1) return;
        ArmCommand c;
        c.mode = ArmMode::Ptp;
        c.joint_target = true;
        c.q = (Joints() << 80, -60, 80, 20, 40, 90).finished() * kDeg;  // long enough to last the run
        c.speed_fraction = 0.05;
        d.submit(c);
      },
      kN);
  const ArmModel model;
  const Transform X_RG0 = model.forward((Joints() << 10, -80, 100, 0, 40, 0).finished() * kDeg) * Transform(Eigen::Translation3d(0, 0, 0.2));
  const double track = driver_ns(
      [&](rsi::RsiDriver& d, int k) {
        if (k < 1 || k % 4 != 0) return;
        ArmCommand c;
        c.mode = ArmMode::Track;
        c.X_RG = X_RG0;
        c.X_RG.translation().y() += 0.1 * std::sin(k * 0.004);
        c.target_twist[1] = 0.1 * std::cos(k * 0.004);
        d.submit(c);
      },
      kN);
  std::printf("driver alone, per datagram (parse, checks, arm controller step, answer): hold %.1f us, PTP %.1f us, TRACK %.1f us\n",
              hold * 1e-3, ptp * 1e-3, track * 1e-3);
  return 0;
}

void add_rsi_bench(CLI::App& bench, int& exit_code) {
  auto opt = std::make_shared<RsiBenchOptions>();
  CLI::App* c = bench.add_subcommand("rsi", "RSI answer latency and round trip against the clock, idle and loaded, next to a bare answerer");
  c->add_option("--seconds", opt->seconds, "seconds per phase")->check(CLI::Range(0.5, 600.0));
  c->add_option("--cycle-ms", opt->cycle_ms, "the RSI cycle: 4 or 12")->check(CLI::IsMember({4.0, 12.0}));
  c->add_option("--spinners", opt->spinners, "busy processes in the loaded phases (default: one per core)")->check(CLI::Range(0, 64));
  c->add_option("--rt-priority", opt->rt_priority, "run the answering thread SCHED_FIFO at this priority, where allowed")->check(CLI::Range(0, 99));
  c->callback([opt, &exit_code] { exit_code = run_rsi_bench(*opt); });
}

}  // namespace vgrip::bench
