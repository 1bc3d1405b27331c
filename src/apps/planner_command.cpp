#include "planner_command.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "cell_files.hpp"
#include "vgrip/calib/calib_file.hpp"
#include "envelope_args.hpp"
#include "node_runner.hpp"
#include "report_errors.hpp"
#include "stop_signal.hpp"
#include "vgrip/nodes/planner_node.hpp"
#include "vgrip/nodes/teach_recorder.hpp"

namespace vgrip::apps {

namespace {
struct PlannerArgs {
  NodeArgs node;
  EnvelopeArgs envelope;
  std::string cell;
  std::string taught, out, hand_eye, X_FC1, tool = "1 0 0 0 0 1 0 0 0 0 1 0.2 0 0 0 1";
  std::string method = "15a";
  std::vector<double> place_deg{-60, -80, 100, 0, 70, 0}, place_rad;
  bool no_predict = false, no_encoder = false;
  std::vector<double> rest_normal;
  double close_tolerance_mm = 1.5;
  const CLI::Option* place_deg_option = nullptr;
  int frames = 10;
};

int run_teach(const PlannerArgs& a) {
  if (a.hand_eye.empty() == a.X_FC1.empty()) throw std::invalid_argument("give either --hand-eye calib.yaml or --X-FC1");
  const Transform X_FC1 = a.hand_eye.empty() ? parse16(a.X_FC1, "X_FC1") : load_calib_frame(a.hand_eye, "X_FC1");
  lcm::LCM lcm(a.node.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at '" + a.node.lcm_url + "'");
  msgs::Channels ch;
  ch.prefix = a.node.prefix;
  const BusKey key = a.node.key.load("planner teach");
  InsecureWarning warn("planner teach", !key.auth.secure());
  nodes::TeachRecorder rec(lcm, key.auth, ch, X_FC1, parse16(a.tool, "--tool"), a.frames);
  catch_stop_signals();
  std::atomic<int> enters{0};
  std::thread([&enters] {
    std::string line;
    while (std::getline(std::cin, line)) ++enters;
  }).detach();
  const char* prompts[] = {"jog the arm to Look, a part at rest in view of both cameras, and press Enter",
                           "jog the gripper to the before-grip pose Gb and press Enter",
                           "jog the gripper to the after-grip pose Ga (jaws around the part) and press Enter"};
  // 0: waiting for Enter at Look; 1: measuring at Look; 2: waiting at Gb; 3: waiting at Ga; 4: done.
  int step = 0, seen = 0;
  std::fprintf(stderr, "planner teach: %s\n", prompts[0]);
  while (!stop_requested() && step < 4) {
    lcm.handleTimeout(50);
    warn.tick();
    key.poll();
    if (enters.load() > seen) {
      ++seen;
      if (!rec.has_status()) {
        std::fprintf(stderr, "planner teach: no arm status on %s yet; is the robot driver running?\n", ch.arm_status().c_str());
      } else if (step == 0) {
        rec.mark_look();
        step = 1;
        std::fprintf(stderr, "planner teach: measuring the part at Look ...\n");
      } else if (step == 1) {
        std::fprintf(stderr, "planner teach: still measuring at Look (is the part in view of both cameras?)\n");
      } else if (step == 2) {
        rec.mark_gb();
        step = 3;
        std::fprintf(stderr, "planner teach: Gb recorded. %s\n", prompts[2]);
      } else {
        rec.mark_ga();
        step = 4;
      }
    }
    if (step == 1 && rec.look_done()) {
      step = 2;
      std::fprintf(stderr, "planner teach: Look recorded. %s\n", prompts[1]);
    }
  }
  const std::optional<nodes::TaughtCell> c = rec.cell();
  if (!c) throw std::runtime_error("nothing written: " + rec.error());
  nodes::save_taught_cell(*c, a.out);
  std::printf("taught cell written to %s (%zu points for (15b))\n", a.out.c_str(), c->p_C1.size());
  return 0;
}

int run_planner(const PlannerArgs& a) {
  nodes::PlannerNodeConfig cfg;
  cfg.method = nodes::grip_method_from_string(a.method);
  cfg.predict = !a.no_predict;
  cfg.use_encoder = !a.no_encoder;
  if (!a.rest_normal.empty()) {
    const Vec3 n = a.rest_normal.size() == 3 ? Vec3(a.rest_normal[0], a.rest_normal[1], a.rest_normal[2]) : Vec3::Constant(NAN);
    if (!n.allFinite() || !(n.norm() > 1e-6))
      throw std::invalid_argument("--rest-normal: 3 finite numbers, not all zero (the plane's normal in the robot base)");
    cfg.rest_normal_R = n.normalized();
  }
  cfg.close_tolerance_m = 1e-3 * a.close_tolerance_mm;
  cfg.channels.prefix = a.node.prefix;
  if (!a.place_rad.empty() && a.place_deg_option->count() > 0)
    throw std::invalid_argument("give --place-deg or --place-rad, not both");
  if (a.place_deg.size() != 6 || !(a.place_rad.empty() || a.place_rad.size() == 6))
    throw std::invalid_argument("the place position: 6 joint angles, A1 .. A6");
  for (int i = 0; i < 6; ++i) cfg.q_place[i] = a.place_rad.empty() ? a.place_deg[i] * M_PI / 180 : a.place_rad[i];
  const std::string lim = cfg.limits.violation(cfg.q_place);
  if (!lim.empty()) throw std::invalid_argument("place position: " + lim);
  cfg.taught = nodes::load_taught_cell(a.taught);
  if (!a.cell.empty()) cfg.cell = load_cell_files(a.cell, "planner");
  cfg.envelope = a.envelope.apply(cfg.envelope);
  const NodeRun r = a.node.run("planner", cfg.channels, cfg.channels.arm_status(),
                               {cfg.channels.arm_command(), cfg.channels.grip_status(), cfg.channels.health(), cfg.channels.cell()});
  cfg.auth = r.key.auth;
  return run_node(r, [&](lcm::LCM& lcm) {
    auto node = std::make_shared<nodes::PlannerNode>(lcm, cfg);
    return [node] {
      const nodes::PlannerNode& n = *node;
      return std::string(nodes::to_string(n.phase())) + ": " + n.last_message() + " (grasps " + std::to_string(n.grasps().size()) +
             ", refused " + std::to_string(n.refused()) + ", watchdog holds " + std::to_string(n.watchdog_holds()) +
             ", rejected " + std::to_string(n.health().rejected_count()) + ")" + stalled_inputs(n.health());
    };
  });
}
}  // namespace

void add_planner_command(CLI::App& app, int& exit_code) {
  CLI::App* p = app.add_subcommand("planner", "The planner node: teach a grip, then grip moving parts with it");
  p->require_subcommand(1);
  auto a = std::make_shared<PlannerArgs>();
  CLI::App* teach = p->add_subcommand("teach", "Record Look, Gb and Ga from a live cell (arm status and tracker) into a YAML file");
  teach->add_option("--lcm-url", a->node.lcm_url, "LCM URL (default: LCM's own, UDP multicast with ttl=0)");
  teach->add_option("--channel-prefix", a->node.prefix, "prefix of every channel");
  a->node.key.add_to(teach);
  teach->add_option("--out", a->out, "taught cell YAML to write")->required();
  teach->add_option("--hand-eye", a->hand_eye, "calib.yaml from vgrip calibrate hand-eye (its X_FC1)");
  teach->add_option("--X-FC1", a->X_FC1, "camera 1 on the flange: 16 numbers, row-major, metres");
  teach->add_option("--tool", a->tool, "TCP on the flange X_FG: 16 numbers, row-major, metres (default 0.2 m along z)");
  teach->add_option("--frames", a->frames, "tracker measurements averaged at Look")->check(CLI::Range(1, 300));
  teach->callback([a, &exit_code] { exit_code = report_errors("planner teach", [&] { return run_teach(*a); }); });
  CLI::App* run = p->add_subcommand("run", "Run the planner with a taught cell");
  a->node.add_to(run, "arm status");
  a->envelope.add_to(run);
  run->add_option("--taught", a->taught, "taught cell YAML (vgrip planner teach, or a demo's taught_cell.yaml)")->required();
  run->add_option("--method", a->method, "15a (exterior orientation) or 15b (relative orientation)")->check(CLI::IsMember({"15a", "15b"}));
  run->add_flag("--no-predict", a->no_predict, "use each measurement as it is (horizon 0)");
  run->add_option("--cell", a->cell, "the cell's files (a demo's output folder): published as cell_t once a second for vgrip view");
  run->add_flag("--no-encoder", a->no_encoder, "ignore the conveyor's encoder (VGRIP_CONVEYOR): predict from vision alone");
  run->add_option("--rest-normal", a->rest_normal,
                  "the parts lie flat on a plane (a belt) with this normal in the robot base (\"NX NY NZ\"): only their slide on it "
                  "and turn about it are taken from vision; height, roll and pitch stay as taught")
      ->expected(1, 3)
      ->delimiter(' ');
  run->add_option("--close-tolerance-mm", a->close_tolerance_mm, "the jaws close with the TCP this near the after-grip pose Ga, mm")
      ->check(CLI::Range(0.1, 10.0));
  a->place_deg_option = run->add_option("--place-deg", a->place_deg, "joints A1..A6 of the place position, degrees (\"A1 .. A6\")")
                             ->expected(1, 6)
                             ->delimiter(' ');
  run->add_option("--place-rad", a->place_rad, "joints A1..A6 of the place position, radians (\"A1 .. A6\")")
      ->expected(1, 6)
      ->delimiter(' ');

  run->callback([a, &exit_code] { exit_code = report_errors("planner run", [&] { return run_planner(*a); }); });
}

}  // namespace vgrip::apps
