#include "view_command.hpp"

#include <poll.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <lcm/lcm-cpp.hpp>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "bus_key_args.hpp"
#include "cell_files.hpp"
#include "report_errors.hpp"
#include "stop_signal.hpp"
#include "vgrip/view/live.hpp"
#include "vgrip/view/log_player.hpp"
#include "vgrip/view/plot_history.hpp"
#include "vgrip/view/server.hpp"

namespace vgrip::apps {

namespace {
namespace fs = std::filesystem;

struct ViewArgs {
  std::string lcm_url, log, cell, bind = "127.0.0.1:7070", prefix;
  BusKeyArgs key;
  int max_connections = 8;
  double seconds = 0, speed = 1, rate_hz = 30;
  bool paused = false;
};

std::pair<std::string, int> host_port(const std::string& s) {
  const auto colon = s.rfind(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("");
    const int port = std::stoi(s.substr(colon + 1));
    if (port < 0 || port > 65535) throw std::invalid_argument("");
    return {s.substr(0, colon), port};
  } catch (const std::exception&) {
    throw std::invalid_argument("--bind '" + s + "': HOST:PORT, e.g. 127.0.0.1:7070 (port 0: any free one)");
  }
}

struct Controls {
  std::mutex m;
  std::vector<view::Control> pending;
  void push(const view::Control& c) {
    std::lock_guard<std::mutex> l(m);
    if (pending.size() < 64) pending.push_back(c);
  }
  std::vector<view::Control> take() {
    std::lock_guard<std::mutex> l(m);
    return std::exchange(pending, {});
  }
};

int run_view(const ViewArgs& a) {
  if (a.lcm_url.empty() == a.log.empty()) throw std::invalid_argument("give --lcm-url URL (live) or --log FILE (a recording), one of them");
  const BusKey key = a.key.load("vgrip view");
  if (!key.auth.secure()) std::fprintf(stderr, "view: --insecure: messages are drawn without checking who sent them\n");
  const auto [host, port] = host_port(a.bind);
  if (host != "127.0.0.1" && host != "localhost" && host != "::1")
    std::fprintf(stderr, "view: warning: --bind %s: anyone who reaches this address sees the cell (read-only)\n", host.c_str());
  msgs::Channels ch{a.prefix};
  if (a.cell.empty()) std::fprintf(stderr, "view: no --cell DIR: drawn with the defaults until the planner's cell_t comes\n");
  const view::CellView cell = a.cell.empty() ? view::CellView{} : load_cell_files(a.cell, "view");
  view::Scene scene(cell, key.auth, ch);
  Controls controls;
  view::ServerConfig sc;
  sc.bind = host == "localhost" ? "127.0.0.1" : host;
  sc.port = port;
  sc.max_connections = a.max_connections;
  view::ViewServer server(sc, [&](const view::Control& c) { controls.push(c); });
  view::SceneCast cast(scene, server);

  std::unique_ptr<view::LogPlayer> player;
  view::PlotHistory plots;
  std::unique_ptr<lcm::LCM> lcm;
  std::unique_ptr<view::BusTap> tap;
  bool playing = !a.paused, live = !a.lcm_url.empty();
  double speed = a.speed, head = 0;
  if (!live) {
    // One pass over the log: its index, when the arm holds a part, and every closing of the jaws scored
    // against the truth (for the page and the tests).
    view::Scene scratch(cell, key.auth, ch);
    std::vector<std::pair<double, double>> holding;
    bool held = false;
    std::int64_t t0 = -1;
    double sampled_bucket = -1;
    player = std::make_unique<view::LogPlayer>(
        a.log, [](double f) { std::fprintf(stderr, "view: indexing the log: %3.0f %%\n", 100 * f); },
        [&](const std::string& c) {
          return c == ch.arm_status() || c == ch.sim_truth() || c == ch.cell() || c == ch.features() || c == ch.grip_status() ||
                 c == ch.arm_command();
        },
        [&](const view::LogEvent& ev) {
          if (t0 < 0) t0 = ev.timestamp_us;
          const double t = 1e-6 * static_cast<double>(ev.timestamp_us - t0);
          // The plots' sample of each 0.1 s: the scene as its last event left it.
          if (std::floor(t / 0.1) != sampled_bucket) {
            if (sampled_bucket >= 0) plots.add((sampled_bucket + 0.5) * 0.1, scratch.plot_sample());
            sampled_bucket = std::floor(t / 0.1);
          }
          if (!scratch.take(ev.channel, ev.data.data(), static_cast<int>(ev.data.size()), ev.timestamp_us)) return;
          if (scratch.holding() && !held) holding.push_back({t, t});
          if (scratch.holding()) holding.back().second = t;
          held = scratch.holding();
        });
    if (sampled_bucket >= 0) plots.add((sampled_bucket + 0.5) * 0.1, scratch.plot_sample());
    nlohmann::json h = nlohmann::json::array(), g = nlohmann::json::array();
    for (const auto& [b, e] : holding) h.push_back({b, e});
    for (const view::GraspScore& s : scratch.grasps()) {
      nlohmann::json e = {{"t", 1e-6 * static_cast<double>(s.stamp - t0)}, {"part", s.part}, {"held", s.held}};
      if (s.error_mm >= 0) e["error_mm"] = s.error_mm, e["error_deg"] = s.error_deg;
      g.push_back(e);
    }
    scene.set_grasp_history(scratch.grasps());
    server.set_info(nlohmann::json{{"log", a.log}, {"duration_s", player->duration_s()}, {"events", player->events()},
                                   {"truncated", player->truncated()}, {"holding", h}, {"grasps", g}}
                        .dump());
    std::fprintf(stderr, "view: %s: %.1f s, %lld events%s, the arm holds a part %zu times, the jaws closed %zu times\n", a.log.c_str(),
                 player->duration_s(), static_cast<long long>(player->events()),
                 player->truncated() ? " (cut short: played to its last whole event)" : "", holding.size(), scratch.grasps().size());
    player->seek(0, scene);
    server.set_history(plots.json(0), false);
  } else {
    lcm = std::make_unique<lcm::LCM>(a.lcm_url);
    if (!lcm->good()) throw std::runtime_error("cannot open LCM at '" + a.lcm_url + "'");
    tap = std::make_unique<view::BusTap>(*lcm, scene, ch);
    server.set_info(nlohmann::json{{"live", a.lcm_url}}.dump());
  }
  std::fprintf(stderr, "view: open http://%s:%d/ (%s)\n", host.c_str(), server.port(), live ? "live" : "log");
  catch_stop_signals();
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  const auto period = std::chrono::duration<double>(1.0 / a.rate_hz);
  bool said_bus_cell = false;
  auto next = start, next_play = start, last = start;
  while (!stop_requested() && (a.seconds <= 0 || clock::now() - start < std::chrono::duration<double>(a.seconds))) {
    key.poll();
    bool changed = false;
    for (const view::Control& c : controls.take()) {
      changed = true;
      if (live) continue;  // nothing to steer in a live cell
      switch (c.op) {
        case view::Control::Op::Play: playing = true; break;
        case view::Control::Op::Pause: playing = false; break;
        case view::Control::Op::Speed: speed = c.value; break;
        case view::Control::Op::Seek:
          head = std::min(c.value, player->duration_s());
          player->seek(head, scene);
          server.set_history(plots.json(head), true);
          break;
      }
    }
    const auto now = clock::now();
    if (!live) {
      if (playing) {
        head = std::min(player->duration_s(), head + speed * std::chrono::duration<double>(now - last).count());
        player->advance(head, scene);
        if (head >= player->duration_s()) playing = false, changed = true;
      }
    }
    last = now;
    if (changed || now >= next_play) {
      if (!live) server.set_history(plots.json(head), false);  // for a page that connects later
      server.broadcast(nlohmann::json{{"type", "play"}, {"live", live}, {"playing", live || playing}, {"speed", speed},
                                      {"duration_s", live ? 0.0 : player->duration_s()}}
                           .dump());
      next_play = now + std::chrono::milliseconds(500);
    }
    if (scene.cell_from_bus() && !said_bus_cell) {
      std::fprintf(stderr, "view: the cell's description from the bus (cell_t on %s)%s\n", ch.cell().c_str(),
                   a.cell.empty() ? "" : ", over --cell's while it comes");
      said_bus_cell = true;
    }
    cast.frame(live ? std::chrono::duration<double>(now - start).count() : head);
    next += std::chrono::duration_cast<clock::duration>(period);
    if (next < now) next = now;
    // Live: take the bus until the next frame is due.
    while (clock::now() < next) {
      const int ms = static_cast<int>(std::chrono::duration<double, std::milli>(next - clock::now()).count()) + 1;
      if (lcm) {
        pollfd fd{lcm->getFileno(), POLLIN, 0};
        if (::poll(&fd, 1, ms) > 0 && (fd.revents & POLLIN)) lcm->handle();
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(ms));
      }
    }
  }
  const view::ServerStats s = server.stats();
  std::fprintf(stderr, "view: stopped; pages accepted %lld, refused %lld; frames sent %lld, skipped %lld; controls %lld, dropped %lld; "
               "http %lld ok, %lld not found; messages drawn %lld, refused %zu kinds\n",
               static_cast<long long>(s.accepted), static_cast<long long>(s.refused), static_cast<long long>(s.frames_sent),
               static_cast<long long>(s.frames_skipped), static_cast<long long>(s.controls), static_cast<long long>(s.dropped),
               static_cast<long long>(s.http_ok), static_cast<long long>(s.http_not_found), static_cast<long long>(scene.taken()),
               scene.refused().size());
  for (const auto& [why, n] : scene.refused()) std::fprintf(stderr, "view:   refused %lld: %s\n", static_cast<long long>(n), why.c_str());
  return 0;
}
}  // namespace

void add_view_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* c = app.add_subcommand("view", "The cell in 3D in a browser: live from the bus or from a recorded log");
  c->add_option("--lcm-url", a->lcm_url, "live: the cell's bus");
  c->add_option("--log", a->log, "a recorded run (vgrip demo --record, lcm-logger)");
  c->add_option("--cell", a->cell, "the cell's files (camera1.yaml, camera2.yaml, hand_eye.yaml, taught_cell.yaml, tracker.yaml, belt.yaml), "
                                   "drawn with until the planner's cell_t comes");
  c->add_option("--bind", a->bind, "HOST:PORT the page is served on (127.0.0.1 by default; elsewhere: a warning)");
  c->add_option("--channel-prefix", a->prefix, "the cell's channel prefix");
  c->add_option("--max-connections", a->max_connections, "pages at once")->check(CLI::Range(1, 64));
  c->add_option("--speed", a->speed, "log: playback speed")->check(CLI::Range(0.01, 100.0));
  c->add_flag("--paused", a->paused, "log: start paused at its beginning");
  c->add_option("--rate", a->rate_hz, "scene frames per second sent to the pages")->check(CLI::Range(1.0, 120.0));
  c->add_option("--seconds", a->seconds, "stop after this many seconds (default: until SIGINT or SIGTERM)");
  a->key.add_to(c);
  c->callback([a, &exit_code] { exit_code = report_errors("view", [&] { return run_view(*a); }); });
}

}  // namespace vgrip::apps
