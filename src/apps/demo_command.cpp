#include "demo_command.hpp"
#include "tag_family_option.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "bus_key_args.hpp"
#include "report_errors.hpp"
#include "stop_signal.hpp"
#include "vgrip/demo/conveyor_demo.hpp"
#include "vgrip/view/live.hpp"

namespace vgrip::apps {

namespace {
struct DemoArgs {
  demo::ConveyorDemoConfig cfg;
  std::string method = "15a", node = "all", arm_interface = "lcm";
  double rsi_cycle_ms = 4;
  int view_port = -1;  ///< --view: off below 0
  bool no_predict = false, no_video = false, no_encoder = false, no_roi = false, free_pose = false;
  BusKeyArgs key;
  std::vector<std::string> faults, restarts;
};

demo::ConveyorDemoConfig::Restart parse_restart(const std::string& s) {
  // NODE@T[+DOWN]
  const std::size_t at = s.find('@');
  if (at == std::string::npos) throw std::invalid_argument("--restart '" + s + "': NODE@T[+DOWN] expected (tracker@12+1)");
  demo::ConveyorDemoConfig::Restart r;
  r.node = s.substr(0, at);
  const std::string rest = s.substr(at + 1);
  const std::size_t plus = rest.find('+');
  try {
    r.t_s = std::stod(rest.substr(0, plus));
    r.down_s = plus == std::string::npos ? 1.0 : std::stod(rest.substr(plus + 1));
  } catch (const std::exception&) {
    throw std::invalid_argument("--restart '" + s + "': NODE@T[+DOWN] with numbers T and DOWN in seconds");
  }
  return r;
}

int run_demo(DemoArgs& a) {
  a.cfg.method = nodes::grip_method_from_string(a.method);
  a.cfg.predict = !a.no_predict;
  a.cfg.roi = !a.no_roi;
  a.cfg.encoder = !a.no_encoder;
  a.cfg.on_plane = !a.free_pose;
  a.cfg.video = !a.no_video;
  a.cfg.progress = [](const std::string& s) { std::fprintf(stderr, "demo: %s\n", s.c_str()); };
  a.cfg.node = a.node == "sim" ? demo::DemoNode::Sim : demo::DemoNode::All;
  a.cfg.arm_interface = a.arm_interface == "rsi" ? sim::ArmInterface::Rsi : sim::ArmInterface::Lcm;
  a.cfg.rsi.cycle_s = a.rsi_cycle_ms * 1e-3;
  catch_stop_signals();
  BusKey key;
  if (a.cfg.node == demo::DemoNode::Sim) {
    key = a.key.load("demo (simulator)");
    a.cfg.auth = key.auth;
  } else {
    if (a.key.insecure) throw std::invalid_argument("--insecure is for --node sim (one process signs with a fresh key of its own)");
    if (!a.key.key_file.empty()) {
      key = a.key.load("demo");
      a.cfg.auth = key.auth;
    }
  }
  for (const std::string& f : a.faults) a.cfg.faults.push_back(msgs::parse_fault(f));
  for (const std::string& r : a.restarts) a.cfg.restarts.push_back(parse_restart(r));
  auto warn = std::make_shared<InsecureWarning>("demo", a.cfg.auth && !a.cfg.auth->secure());
  a.cfg.should_stop = [warn, key] {
    warn->tick();
    key.poll();
    return stop_requested();
  };
  if (a.cfg.node != demo::DemoNode::All && a.cfg.lcm_url == "memq://")
    throw std::invalid_argument("--node " + a.node + " talks to other processes: give --lcm-url (e.g. udpm://239.255.76.67:7667?ttl=0)");
  if (a.cfg.lockstep && a.cfg.node != demo::DemoNode::Sim)
    throw std::invalid_argument("--lockstep is for --node sim (all nodes in one process always run in lockstep)");
  // --view: the run paced to the clock and served to a browser as it goes (vgrip view's scene on the planner's bus).
  std::unique_ptr<view::ViewServer> server;
  std::unique_ptr<view::Scene> scene;
  std::unique_ptr<view::SceneCast> cast;
  std::unique_ptr<view::BusTap> tap;
  if (a.view_port >= 0) {
    if (a.cfg.node != demo::DemoNode::All) throw std::invalid_argument("--view is for the one-process demo (vgrip view --lcm-url watches the others)");
    if (!a.cfg.auth) a.cfg.auth = msgs::BusAuth({msgs::CellKey::random()});  // the run's key, shared with the viewer
    a.cfg.realtime = true;
    view::ServerConfig vc;
    vc.port = a.view_port;
    server = std::make_unique<view::ViewServer>(vc, nullptr);
    scene = std::make_unique<view::Scene>(view::CellView{}, *a.cfg.auth, msgs::Channels{a.cfg.channel_prefix});
    cast = std::make_unique<view::SceneCast>(*scene, *server);
    std::fprintf(stderr, "demo: view at http://127.0.0.1:%d/ (the run keeps pace with the clock)\n", server->port());
    a.cfg.on_bus = [&](lcm::LCM& bus) { tap = std::make_unique<view::BusTap>(bus, *scene, msgs::Channels{a.cfg.channel_prefix}); };
    auto next = std::chrono::steady_clock::now();
    a.cfg.on_step = [&, next](double t) mutable {
      const auto now = std::chrono::steady_clock::now();
      if (now < next) return;
      next = std::max(now, next + std::chrono::microseconds(33333));
      cast->frame(t);
    };
  }
  const demo::ConveyorDemoReport r = demo::run_conveyor_demo(a.cfg);
  if (tap) tap->release();  // the run's bus is gone
  std::printf("gripped %d of %d parts (%.0f %%) at %.2f m/s, method %s%s\n", r.grasped, r.parts, 100 * r.success_rate,
              a.cfg.belt_speed, a.method.c_str(), a.cfg.predict ? "" : ", predictor off");
  if (a.cfg.stream() || a.cfg.attempts > 0)
    std::printf("went for %d parts, %d of them not gripped, %d let pass; %d grasps on another part than the one tracked, "
                "%d following samples nearer another part; %d collision samples\n",
                r.attempted, r.attempts_missed, r.passed, r.wrong_instance, r.target_switches, r.collision_samples);
  std::printf("grasp error: median %.2f mm / %.2f deg, p95 %.2f mm / %.2f deg, max %.2f mm / %.2f deg\n",
              r.grasp_error_mm.median, r.grasp_error_deg.median, r.grasp_error_mm.p95, r.grasp_error_deg.p95,
              r.grasp_error_mm.max, r.grasp_error_deg.max);
  if (!a.cfg.faults.empty() || !a.cfg.restarts.empty())
    std::printf("faults: %d collision samples%s%s; belt stopped by the interlock %d times; arm at rest %s after each planner kill\n%s",
                r.collision_samples, r.first_collision.empty() ? "" : ", first ", r.first_collision.c_str(), r.belt_interlock_stops,
                [&] {
                  std::string s;
                  for (double x : r.planner_kill_to_rest_s) s += std::to_string(x).substr(0, 5) + " s ";
                  return s.empty() ? std::string("(none)") : s;
                }().c_str(),
                r.relay_summary.c_str());
  if (r.rsi)
    std::printf("RSI (the controller's side): %lld datagrams, %lld answered in time, %lld late%s, %lld cycles skipped (thread not run); round trip p50 %.0f us, p99 %.0f us, max %.0f us; "
                "largest axis step between datagrams %.1f cycles at the joint's speed limit; %lld camera frames dropped to keep up\n",
                static_cast<long long>(r.rsi->n.sent), static_cast<long long>(r.rsi->n.answered), static_cast<long long>(r.rsi->n.late),
                r.rsi->n.stopped ? ", the motion stopped on them" : "", static_cast<long long>(r.rsi->n.skipped), r.rsi->rtt_p50_us, r.rsi->rtt_p99_us, r.rsi->rtt_max_us,
                r.rsi->n.max_step_ratio, static_cast<long long>(r.rsi->frames_dropped));
  std::printf("exposure-to-command compute: median %.2f ms, p95 %.2f ms; %.1f s simulated in %.1f s (%.2fx real time)\n",
              r.latency_ms.median, r.latency_ms.p95, r.sim_time_s, r.wall_s, r.realtime_factor);
  if (!a.cfg.out.empty()) std::printf("report and pictures in %s\n", a.cfg.out.c_str());
  // A stream closer than the arm's cycle is judged by the parts it went for; any other run by every part.
  const bool ok = r.wrong_instance == 0 && (a.cfg.stream() || a.cfg.attempts > 0 ? r.attempts_missed == 0 : r.grasped == r.parts);
  return ok ? 0 : 3;
}
}  // namespace

void add_demo_command(CLI::App& app, int& exit_code) {
  CLI::App* demo = app.add_subcommand("demo", "Demonstrations in the simulated cell");
  demo->require_subcommand(1);
  auto a = std::make_shared<DemoArgs>();
  CLI::App* c = demo->add_subcommand("conveyor", "Grip parts off a moving conveyor: simulator, tracker and planner over LCM");
  c->add_option("--speed", a->cfg.belt_speed, "belt speed, m/s (above 0.5 the cell is laid out upstream; at 1 m/s use --camera-hz 60)")
      ->check(CLI::Range(0.0, 1.2));
  c->add_option("--parts", a->cfg.parts, "parts fed onto the belt")->check(CLI::Range(1, 2000));
  c->add_option("--seed", a->cfg.seed, "scenario seed (part offsets and yaw, image noise)");
  add_tag_family_option(c, a->cfg.tag_family);
  c->add_option("--method", a->method, "loop equation: 15a (exterior orientation) or 15b (relative orientation)")
      ->check(CLI::IsMember({"15a", "15b"}));
  c->add_option("--baseline", a->cfg.baseline, "stereo baseline, m")->check(CLI::Range(0.1, 0.5));
  c->add_option("--period", a->cfg.spawn_period_s,
                "seconds between parts (parts at least 0.15 m apart on the belt; under 3 s most pass, and the planner "
                "picks one at a time)")
      ->check(CLI::Range(0.1, 60.0));
  c->add_option("--attempts", a->cfg.attempts, "end once the planner has gone for this many parts (--parts is then the most fed)")
      ->check(CLI::Range(1, 10000));
  c->add_option("--out", a->cfg.out, "folder for report.json, pictures, overview.mp4 and the nodes' config files");
  c->add_option("--lcm-url", a->cfg.lcm_url, "LCM URL the nodes talk over (default memq://: one process, lockstep)");
  c->add_option("--channel-prefix", a->cfg.channel_prefix, "prefix of every channel");
  c->add_flag("--no-predict", a->no_predict, "planner uses each measurement as it is (prediction horizon 0)");
  c->add_flag("--no-roi", a->no_roi, "the tracker searches the whole images every frame, not the regions predicted from its last poses");
  c->add_flag("--no-video", a->no_video, "skip overview.mp4");
  c->add_flag("--no-encoder", a->no_encoder, "the belt without its encoder: the planner predicts from vision alone");
  c->add_flag("--free-pose", a->free_pose,
              "the planner takes the part's height, roll and pitch from vision too (by default it lies flat on the belt)");
  c->add_option("--belt-profile", a->cfg.belt_profile,
                "the belt's speed through the run: T:V points (s, m/s), linear in between (as vgrip sim takes it)")
      ->delimiter(' ');
  c->add_option("--belt-events", a->cfg.belt_events,
                "N random belt events (speed steps of up to +-30 %, stops of 0.5-3 s and restarts), seeded by --seed")
      ->check(CLI::Range(0, 1000));
  c->add_option("--camera-hz", a->cfg.camera_hz, "the stereo pair's rate")->check(CLI::Range(5.0, 120.0));
  c->add_option("--belt-step-at-grip", a->cfg.belt_step_at_grip,
                "multiply the belt's speed by this as each blind approach starts (set back after): the worst case")
      ->check(CLI::Range(0.0, 2.0));
  c->add_option("--node", a->node, "run all nodes (default), or only the simulator: the tracker and planner are then "
                                   "`vgrip tracker --config OUT/tracker.yaml` and `vgrip planner run --config OUT/planner.yaml` "
                                   "processes on the same --lcm-url")
      ->check(CLI::IsMember({"all", "sim"}));
  c->add_option("--arm-interface", a->arm_interface, "--node sim: the arm takes arm_command_t on the bus (lcm), or is a KUKA "
                                                   "controller over RSI that `vgrip arm rsi` drives (rsi)")
      ->check(CLI::IsMember({"lcm", "rsi"}));
  c->add_option("--rsi-peer", a->cfg.rsi.peer, "--arm-interface rsi: where `vgrip arm rsi` listens (its --bind), ADDRESS:PORT");
  c->add_option("--rsi-cycle-ms", a->rsi_cycle_ms, "--arm-interface rsi: the controller's cycle, ms (4: #IPO_FAST, 12)")->check(CLI::IsMember({4.0, 12.0}));
  c->add_option("--rsi-max-late", a->cfg.rsi.max_late, "--arm-interface rsi: late answers in a row that stop the motion")->check(CLI::Range(1, 100000));
  c->add_flag("--realtime", a->cfg.realtime, "pace the simulation against the clock (always with --node sim, unless --lockstep)");
  c->add_flag("--lockstep", a->cfg.lockstep, "--node sim: step only when the tracker and planner (run with --lockstep) have answered");
  a->key.add_to(c);
  c->add_option("--fault", a->faults, "inject faults between simulator and nodes: CHANNEL_REGEX:drop=0.2,delay=0.01,jitter=0.01,"
                                       "spike=0.1,spike_prob=0.05,dup=0.1,reorder=0.1,outage=FROM-TO (repeatable)");
  c->add_option("--restart", a->restarts, "kill a node and start it anew: tracker@T[+DOWN] or planner@T[+DOWN], seconds (repeatable)");
  c->add_option("--view", a->view_port, "serve the run to a browser at http://127.0.0.1:PORT/ while it runs, paced to the clock (0: any free port)")
      ->check(CLI::Range(0, 65535));
  c->add_option("--record", a->cfg.record, "write every message of the run to this LCM log (lcm-logplayer, file:// URLs)");
  c->callback([a, &exit_code] {
    exit_code = report_errors("demo", [&] {
      if (a->cfg.out.empty()) throw std::invalid_argument("--out DIR is required (the report and pictures go there)");
      return run_demo(*a);
    });
  });
}

}  // namespace vgrip::apps
