#include "sim_command.hpp"
#include "tag_family_option.hpp"
#include "cell_files.hpp"
#include "vgrip/calib/calib_file.hpp"
#include "bus_key_args.hpp"
#include "envelope_args.hpp"
#include "report_errors.hpp"
#include "stop_signal.hpp"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>

#include "vgrip/camera/camera_io.hpp"
#include "vgrip/sim/sim_node.hpp"

namespace vgrip::apps {

namespace {

struct SimArgs {
  std::string lcm_url, prefix;
  double duration = 10;
  bool fast = false, lockstep = false;
  double lockstep_timeout = 5;
  sim::SimNodeConfig cfg;
  BusKeyArgs key;
  EnvelopeArgs envelope;
  double command_window = 0.25;
  std::string placement = "belt";
  std::vector<double> station;
  double deviation_mm = 10, deviation_deg = 3;
  double baseline = 0.22, focus = 0.45;
  std::vector<std::string> belt_profile;
  std::string truth_out;
  int truth_every = 1;
  std::string camera1, camera2, hand_eye;
  std::string arm_interface = "lcm";
  double rsi_cycle_ms = 4;
};

int run_sim(const SimArgs& a) {
  sim::SimNodeConfig cfg = a.cfg;
  const double noise = cfg.rig.noise_gray;
  cfg.rig = sim::StereoRigConfig::chapter(a.baseline, a.focus);
  cfg.rig.noise_gray = noise;
  // Another rig than the chapter's: the cameras' own files and a calib.yaml's hand-eye frames.
  if (!a.camera1.empty()) cfg.rig.c1 = load_camera(a.camera1);
  if (!a.camera2.empty()) cfg.rig.c2 = load_camera(a.camera2);
  if (!a.hand_eye.empty()) {
    cfg.rig.X_FC1 = load_calib_frame(a.hand_eye, "X_FC1");
    cfg.rig.X_FC2 = load_calib_frame(a.hand_eye, "X_FC2");
  }
  cfg.channels.prefix = a.prefix;
  cfg.placement = a.placement == "rack" ? sim::Placement::Rack : a.placement == "pallet" ? sim::Placement::Pallet : sim::Placement::Belt;
  if (!a.station.empty()) {
    if (a.station.size() != 3) throw std::invalid_argument("--station: 3 numbers, x y z in m");
    cfg.station = Vec3(a.station[0], a.station[1], a.station[2]);
  }
  cfg.deviation_m = a.deviation_mm * 1e-3;
  cfg.deviation_rad = a.deviation_deg * M_PI / 180;
  const BusKey key = a.key.load("sim");
  cfg.auth = key.auth;
  cfg.command_guard.window_s = a.command_window;
  cfg.envelope = a.envelope.apply(cfg.envelope);
  cfg.belt_profile = sim::BeltProfile::parse(a.belt_profile);
  cfg.arm_interface = a.arm_interface == "rsi" ? sim::ArmInterface::Rsi : sim::ArmInterface::Lcm;
  cfg.rsi.cycle_s = a.rsi_cycle_ms * 1e-3;
  if (cfg.arm_interface == sim::ArmInterface::Rsi && (a.fast || a.lockstep))
    throw std::invalid_argument("--arm-interface rsi runs against the clock (the controller's cycle is wall time): not with --fast or --lockstep");
  std::unique_ptr<sim::TruthLog> truth;
  if (!a.truth_out.empty()) truth = std::make_unique<sim::TruthLog>(a.truth_out);
  InsecureWarning warn("sim", !key.auth.secure());
  lcm::LCM lcm(a.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at '" + a.lcm_url + "'");
  catch_stop_signals();
  sim::SimNode node(lcm, cfg);
  std::unique_ptr<runtime::LockstepGate> gate;
  if (a.lockstep) {
    gate = std::make_unique<runtime::LockstepGate>(lcm, cfg.auth, cfg.channels, runtime::cell_lockstep_peers(cfg.channels), a.lockstep_timeout);
    std::fprintf(stderr, "sim: lockstep: waiting for a tracker and a planner started with --lockstep ...\n");
    if (!gate->wait_for_peers(60, stop_requested)) throw std::runtime_error("lockstep: the tracker or planner is not there");
  }
  const auto start = std::chrono::steady_clock::now();
  long next_report = 1;
  while (!stop_requested() && node.time() < a.duration) {
    warn.tick();
    key.poll();
    if (gate) {
      sim::step_in_lockstep(node, *gate, stop_requested);
    } else {
      node.step();
      while (lcm.handleTimeout(0) > 0) {
      }
    }
    if (truth && node.steps() % a.truth_every == 0) truth->write(node.world(), node.world().gripper_contacts());
    if (!a.fast && !gate)  // free-running against the clock
      std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(node.time())));
    if (node.time() >= next_report) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (const sim::RsiController* r = node.rsi()) {
        const sim::RsiControllerCounters n = r->counters();
        std::fprintf(stderr, "sim: t = %5.1f s  (%.2fx real time)  RSI: %lld datagrams, %lld answered, %lld late, %lld skipped%s\n", node.time(),
                     node.time() / wall, static_cast<long long>(n.sent), static_cast<long long>(n.answered),
                     static_cast<long long>(n.late), static_cast<long long>(n.skipped), n.stopped ? ", motion stopped" : "");
      } else {
        std::fprintf(stderr, "sim: t = %5.1f s  (%.2fx real time)  arm %s  commands rejected %lld\n", node.time(),
                     node.time() / wall, to_string(node.controller().status().mode),
                     static_cast<long long>(node.health().rejected_count()));
      }
      ++next_report;
    }
  }
  return 0;
}

}  // namespace

void add_sim_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<SimArgs>();
  CLI::App* c = app.add_subcommand("sim", "Run the simulated cell (arm, belt, parts, stereo cameras) as an LCM node");
  sim::SimNodeConfig& s = a->cfg;
  c->add_option("--belt-speed", s.world.belt.speed, "belt speed, m/s")->check(CLI::Range(-2.0, 2.0));
  c->add_option("--parts", s.parts, "parts on the belt")->check(CLI::Range(0, 20));
  c->add_option("--belt-profile", a->belt_profile,
                 "belt speed through the run: T:V points (s, m/s), linear in between, the last speed after the last point, "
                 "--belt-speed before the first (e.g. \"0:0.2 10:0.2 12:0.4\")")
      ->delimiter(' ');
  c->add_option("--truth-out", a->truth_out, "write the ground truth (flange, every part, the gripper's contacts) to this CSV");
  c->add_option("--truth-every", a->truth_every, "--truth-out: a sample every this many physics steps (1: every 1 ms step)")
      ->check(CLI::Range(1, 1000));
  c->add_option("--camera1", a->camera1, "camera 1 intrinsics and distortion: OpenCV or ROS camera YAML (default: the chapter's)");
  c->add_option("--camera2", a->camera2, "camera 2 likewise");
  c->add_option("--hand-eye", a->hand_eye, "calib.yaml with the cameras' X_FC1 and X_FC2 (default: the chapter's rig from --baseline, --focus)");
  c->add_option("--part-spacing", s.part_spacing, "distance between parts, m")->check(CLI::Range(0.12, 2.0));
  c->add_option("--seed", s.seed, "scenario seed (part offsets, image noise)");
  c->add_option("--encoder-counts-per-m", s.encoder.counts_per_m, "the belt encoder's scale (conveyor_t on VGRIP_CONVEYOR)")
      ->check(CLI::PositiveNumber);
  c->add_option("--encoder-start", s.encoder.start_counts, "the belt encoder's count at the start");
  c->add_flag_function("--no-encoder", [a](std::int64_t) { a->cfg.encoder.enabled = false; }, "publish no belt encoder");
  add_tag_family_option(c, s.tag_family);
  c->add_option("--baseline", a->baseline, "stereo baseline, m")->check(CLI::Range(0.05, 0.6));
  c->add_option("--focus", a->focus, "distance the cameras converge at, m")->check(CLI::Range(0.2, 1.0));
  c->add_option("--noise-gray", s.rig.noise_gray, "image noise, grey levels (sigma)")->check(CLI::Range(0.0, 20.0));
  c->add_option("--camera-hz", s.camera_hz, "stereo frame rate")->check(CLI::Range(1.0, 120.0));
  c->add_option("--status-hz", s.status_hz, "arm status rate")->check(CLI::Range(10.0, 1000.0));
  c->add_option("--lcm-url", a->lcm_url, "LCM URL (default: LCM's own, UDP multicast with ttl=0)");
  c->add_option("--channel-prefix", a->prefix, "prefix of every channel");
  c->add_option("--duration", a->duration, "simulated seconds")->check(CLI::PositiveNumber);
  a->key.add_to(c);
  a->envelope.add_to(c);
  c->add_option("--placement", a->placement, "parts on the belt, or held still in a rack (a row) or a pallet (rows of three)")
      ->check(CLI::IsMember({"belt", "rack", "pallet"}));
  c->add_option("--station", a->station, "rack or pallet: the first slot's centre \"x y z\", m")->expected(1, 3)->delimiter(' ');
  c->add_option("--deviation-mm", a->deviation_mm, "rack or pallet: each part off its slot by up to this along x, y, z")
      ->check(CLI::Range(0.0, 50.0));
  c->add_option("--deviation-deg", a->deviation_deg, "rack or pallet: and tilted by up to this about x and y")->check(CLI::Range(0.0, 30.0));
  c->add_option("--command-window", a->command_window, "an arm command is executed only if its utime is within this many seconds of the arm's clock")
      ->check(CLI::Range(0.001, 10.0));
  c->add_option("--track-timeout", s.track_timeout_s, "TRACK: no fresh command for this long stops the arm, s")->check(CLI::Range(0.01, 5.0));
  c->add_option("--arm-interface", a->arm_interface, "the arm takes arm_command_t on the bus (lcm), or is a KUKA controller over "
                                                   "RSI that `vgrip arm rsi` drives (rsi)")
      ->check(CLI::IsMember({"lcm", "rsi"}));
  c->add_option("--rsi-peer", s.rsi.peer, "--arm-interface rsi: where `vgrip arm rsi` listens (its --bind), ADDRESS:PORT");
  c->add_option("--rsi-cycle-ms", a->rsi_cycle_ms, "--arm-interface rsi: the controller's cycle, ms (4: #IPO_FAST, 12)")->check(CLI::IsMember({4.0, 12.0}));
  c->add_option("--rsi-max-late", s.rsi.max_late, "--arm-interface rsi: late answers in a row that stop the motion")->check(CLI::Range(1, 100000));
  c->add_flag("--fast", a->fast, "as fast as possible instead of against the clock");
  c->add_flag("--lockstep", a->lockstep, "step only when the tracker and planner (run with --lockstep) have answered the previous step");
  c->add_option("--lockstep-timeout", a->lockstep_timeout, "seconds to wait for an answer before going on without it")
      ->check(CLI::Range(0.1, 600.0));
  c->callback([a, &exit_code] { exit_code = report_errors("sim", [&] { return run_sim(*a); }); });
}

}  // namespace vgrip::apps
