// A KUKA controller's RSI end, written from the protocol, for the tests: every cycle (paced to the wall
// clock) it sends <Rob> with its axes and IPOC to the node and takes the answer's AK as its axes' new
// correction if the answer comes before the next cycle (else it counts a late answer in Delay, and after
// --max-late in a row stops, as RSI does). Also a cell client: with --ptp it sends one signed PTP arm
// command (joint target = start + the offsets) once it has seen the node's arm status. Scripted faults:
// --garbage-at S sends one malformed datagram, --restart-at S goes silent for --restart-gap-ms (0.3 s) and
// switches RSI on again where the axes are (its IPOC, a clock, moves on by the gap; Delay counts the new
// session's late answers). Writes a JSON summary.
#include <netinet/in.h>
#include <poll.h>
#include <ctime>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <memory>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <thread>
#include <vector>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/msgs/channels.hpp"
#include "vgrip/msgs/wire.hpp"
#include "vgrip/rsi/rsi_xml.hpp"
#include "vgrip/rsi/udp.hpp"

using namespace vgrip;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  CLI::App app{"rsi_peer: a KUKA RSI controller end for the tests"};
  std::string node = "127.0.0.1:49152", key_file, lcm_url, out = "rsi_peer.json";
  double cycle_ms = 4, seconds = 3, garbage_at = -1, restart_at = -1, restart_gap_ms = 300;
  int max_late = 100;
  std::vector<double> start = {10, -80, 100, 0, 40, 0}, ptp;
  app.add_option("--node", node, "the node's ADDRESS:PORT");
  app.add_option("--cycle-ms", cycle_ms, "RSI cycle");
  app.add_option("--seconds", seconds, "how long to run");
  app.add_option("--start", start, "axes at RSI_ON, deg")->expected(6)->delimiter(' ');
  app.add_option("--ptp", ptp, "send one signed PTP to start + these offsets (deg) once the node's status is seen")->expected(6)->delimiter(' ');
  app.add_option("--key-file", key_file, "the cell key for --ptp");
  app.add_option("--lcm-url", lcm_url, "LCM URL for --ptp");
  app.add_option("--garbage-at", garbage_at, "send one malformed datagram at this second");
  app.add_option("--restart-at", restart_at, "go silent at this second, then switch RSI on again");
  app.add_option("--restart-gap-ms", restart_gap_ms, "how long RSI is off at --restart-at");
  app.add_option("--max-late", max_late, "late answers in a row that stop the motion");
  app.add_option("--out", out, "JSON summary");
  CLI11_PARSE(app, argc, argv);

  const sockaddr_in addr = rsi::parse_udp_address(node, "--node", 1);
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);

  std::unique_ptr<lcm::LCM> lcm;
  msgs::BusAuth auth;
  const msgs::Channels ch;
  std::int64_t status_utime = 0;
  bool ptp_sent = false;
  if (!ptp.empty()) {
    auth = msgs::BusAuth({msgs::CellKey::from_file(key_file)});
    lcm = std::make_unique<lcm::LCM>(lcm_url);
    lcm->subscribeFunction(ch.arm_status(), +[](const lcm::ReceiveBuffer*, const std::string&, std::int64_t* u) { *u = 1; },
                           &status_utime);
  }
  // The axes: start + the last correction taken.
  std::array<double, 6> q_start{}, q{}, ak{};
  for (int i = 0; i < 6; ++i) q_start[static_cast<std::size_t>(i)] = q[static_cast<std::size_t>(i)] = start[static_cast<std::size_t>(i)];
  const std::uint64_t first_ipoc = 1000000;
  std::uint64_t ipoc = first_ipoc;
  std::int64_t stale = 0, sent = 0, answered = 0, late = 0, session_late = 0, late_in_row = 0, wrong_ipoc = 0, sessions = 1;
  std::vector<double> latency_us;
  bool stopped = false, garbage_done = false, restart_done = false;
  const auto t0 = Clock::now();
  auto next = t0;
  const auto cycle = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(cycle_ms));
  for (;;) {
    const double t = std::chrono::duration<double>(Clock::now() - t0).count();
    if (t >= seconds) break;
    if (restart_at >= 0 && !restart_done && t >= restart_at) {
      restart_done = true;
      std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(restart_gap_ms));
      q_start = q;  // RSI_ON again: corrections relative to the axes now
      ak = {};
      ++sessions;
      session_late = late_in_row = 0;
      ipoc += static_cast<std::uint64_t>(std::lround(restart_gap_ms));
      next = Clock::now();
    }
    rsi::RobotDatagram d;
    d.ipoc = ipoc;
    d.ai_pos = q;
    d.has_delay = true;
    d.delay = session_late;
    char buf[2048];
    std::size_t n = rsi::write_robot(d, buf, sizeof buf);
    if (garbage_at >= 0 && !garbage_done && t >= garbage_at) {
      garbage_done = true;
      n -= 6;  // "</Rob>" lost
    }
    const auto t_send = Clock::now();
    ::sendto(fd, buf, n, 0, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
    ++sent;
    next += cycle;
    bool got = false;
    while (!got) {
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(next - Clock::now()).count();
      pollfd p{fd, POLLIN, 0};
      const timespec ts{static_cast<time_t>(left / 1000000), static_cast<long>(left % 1000000) * 1000};
      if (left <= 0 || ::ppoll(&p, 1, &ts, nullptr) <= 0) break;
      char in[2048];
      const ssize_t r = ::recv(fd, in, sizeof in, 0);
      rsi::SensorAnswer a;
      if (r <= 0 || rsi::parse_answer(std::string_view(in, static_cast<std::size_t>(r)), a) != rsi::ParseError::None) continue;
      if (a.ipoc != ipoc) {  // an answer that came too late (an earlier cycle's IPOC), or one never sent
        const std::uint64_t step = static_cast<std::uint64_t>(std::lround(cycle_ms));
        const bool earlier = a.ipoc >= first_ipoc && a.ipoc < ipoc && (ipoc - a.ipoc) % step == 0;
        ++(earlier ? stale : wrong_ipoc);
        continue;
      }
      got = true;
      latency_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t_send).count());
      if (!stopped) ak = a.ak;
    }
    ipoc += static_cast<std::uint64_t>(std::lround(cycle_ms));  // the controller's IPOC counts milliseconds
    if (got) {
      ++answered;
      late_in_row = 0;
    } else {
      ++late;
      ++session_late;
      if (++late_in_row >= max_late) stopped = true;
    }
    for (int i = 0; i < 6; ++i) q[static_cast<std::size_t>(i)] = q_start[static_cast<std::size_t>(i)] + ak[static_cast<std::size_t>(i)];
    if (lcm) {
      while (lcm->handleTimeout(0) > 0) {
      }
      if (status_utime && !ptp_sent && t > 0.3) {
        ArmCommand c;
        c.mode = ArmMode::Ptp;
        c.joint_target = true;
        for (int i = 0; i < 6; ++i) c.q[i] = (start[static_cast<std::size_t>(i)] + ptp[static_cast<std::size_t>(i)]) * M_PI / 180;
        const std::int64_t now_us =
            std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
        msgs::publish(*lcm, auth, ch.arm_command(), msgs::to_lcm(c, now_us, now_us));
        ptp_sent = true;
      }
    }
    std::this_thread::sleep_until(next);
  }
  std::sort(latency_us.begin(), latency_us.end());
  const auto pct = [&](double p) {
    return latency_us.empty() ? 0.0 : latency_us[std::min(latency_us.size() - 1, static_cast<std::size_t>(p * latency_us.size()))];
  };
  std::ofstream f(out);
  f << "{\"sent\": " << sent << ", \"answered\": " << answered << ", \"late\": " << late << ", \"wrong_ipoc\": " << wrong_ipoc << ", \"stale\": " << stale
    << ", \"sessions\": " << sessions << ", \"stopped\": " << (stopped ? "true" : "false") << ", \"ptp_sent\": " << (ptp_sent ? "true" : "false")
    << ", \"round_trip_us\": {\"p50\": " << pct(0.5) << ", \"p99\": " << pct(0.99) << ", \"max\": " << (latency_us.empty() ? 0 : latency_us.back())
    << "}, \"axes_deg\": [";
  for (int i = 0; i < 6; ++i) f << (i ? ", " : "") << q[static_cast<std::size_t>(i)];
  f << "], \"ak_deg\": [";
  for (int i = 0; i < 6; ++i) f << (i ? ", " : "") << ak[static_cast<std::size_t>(i)];
  f << "]}\n";
  std::printf("rsi_peer: sent %lld, answered %lld, late %lld, sessions %lld\n", static_cast<long long>(sent),
              static_cast<long long>(answered), static_cast<long long>(late), static_cast<long long>(sessions));
  return 0;
}
