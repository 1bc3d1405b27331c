#include "planner_command.hpp"

#include <yaml-cpp/yaml.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "report_errors.hpp"
#include "stop_signal.hpp"
#include "vgrip/nodes/planner_node.hpp"
#include "vgrip/nodes/teach_recorder.hpp"

namespace vgrip::apps {

namespace {
struct PlannerArgs {
  std::string lcm_url, prefix, taught, out, hand_eye, X_FC1, tool = "1 0 0 0 0 1 0 0 0 0 1 0.2 0 0 0 1";
  std::string method = "15a", place_deg = "-60 -80 100 0 70 0";
  bool no_predict = false;
  double duration = 0;
  int frames = 10;
};

Transform parse16(const std::string& text, const char* what) {
  std::istringstream in(text);
  double m[16];
  for (double& x : m)
    if (!(in >> x)) throw std::invalid_argument(std::string(what) + ": 16 numbers expected (row-major 4x4, metres)");
  return transform_from_row_major(m, what);
}

Transform hand_eye_from_file(const std::string& path) {
  YAML::Node n;
  try {
    n = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (!n["X_FC1"] || !n["X_FC1"].IsSequence() || n["X_FC1"].size() != 16)
    throw std::runtime_error(path + ": no X_FC1 with 16 numbers (the output of vgrip calibrate hand-eye)");
  double m[16];
  for (int i = 0; i < 16; ++i) m[i] = n["X_FC1"][i].as<double>();
  return transform_from_row_major(m, "X_FC1");
}

int run_teach(const PlannerArgs& a) {
  if (a.hand_eye.empty() == a.X_FC1.empty()) throw std::invalid_argument("give either --hand-eye calib.yaml or --X-FC1");
  const Transform X_FC1 = a.hand_eye.empty() ? parse16(a.X_FC1, "X_FC1") : hand_eye_from_file(a.hand_eye);
  lcm::LCM lcm(a.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at '" + a.lcm_url + "'");
  msgs::Channels ch;
  ch.prefix = a.prefix;
  nodes::TeachRecorder rec(lcm, ch, X_FC1, parse16(a.tool, "--tool"), a.frames);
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
  cfg.taught = nodes::load_taught_cell(a.taught);
  cfg.method = a.method == "15b" ? nodes::GripMethod::Relative15b : nodes::GripMethod::Exterior15a;
  cfg.predict = !a.no_predict;
  cfg.channels.prefix = a.prefix;
  std::istringstream in(a.place_deg);
  for (int i = 0; i < 6; ++i) {
    double d = 0;
    if (!(in >> d)) throw std::invalid_argument("--place-deg: 6 joint angles in degrees");
    cfg.q_place[i] = d * M_PI / 180;
  }
  const std::string lim = cfg.limits.violation(cfg.q_place);
  if (!lim.empty()) throw std::invalid_argument("--place-deg: " + lim);
  lcm::LCM lcm(a.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at '" + a.lcm_url + "'");
  nodes::PlannerNode node(lcm, cfg);
  catch_stop_signals();
  const auto t0 = std::chrono::steady_clock::now();
  double next = 1;
  while (!stop_requested()) {
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (a.duration > 0 && wall >= a.duration) break;
    lcm.handleTimeout(50);
    if (wall >= next) {
      next += 5;
      std::fprintf(stderr, "planner: %s: %s (grasps %zu, refused %d, watchdog holds %d, rejected %lld)\n",
                   nodes::to_string(node.phase()), node.last_message().c_str(), node.grasps().size(), node.refused(),
                   node.watchdog_holds(), static_cast<long long>(node.health().rejected_count()));
    }
  }
  return 0;
}
}  // namespace

void add_planner_command(CLI::App& app, int& exit_code) {
  CLI::App* p = app.add_subcommand("planner", "The planner node: teach a grip, then grip moving parts with it");
  p->require_subcommand(1);
  auto a = std::make_shared<PlannerArgs>();
  for (CLI::App* c : {p->add_subcommand("teach", "Record Look, Gb and Ga from a live cell (arm status and tracker) into a YAML file"),
                      p->add_subcommand("run", "Run the planner with a taught cell")}) {
    c->add_option("--lcm-url", a->lcm_url, "LCM URL (default: LCM's own, UDP multicast with ttl=0)");
    c->add_option("--channel-prefix", a->prefix, "prefix of every channel");
  }
  CLI::App* teach = p->get_subcommand("teach");
  teach->add_option("--out", a->out, "taught cell YAML to write")->required();
  teach->add_option("--hand-eye", a->hand_eye, "calib.yaml from vgrip calibrate hand-eye (its X_FC1)");
  teach->add_option("--X-FC1", a->X_FC1, "camera 1 on the flange: 16 numbers, row-major, metres");
  teach->add_option("--tool", a->tool, "TCP on the flange X_FG: 16 numbers, row-major, metres (default 0.2 m along z)");
  teach->add_option("--frames", a->frames, "tracker measurements averaged at Look")->check(CLI::Range(1, 300));
  teach->callback([a, &exit_code] { exit_code = report_errors("planner teach", [&] { return run_teach(*a); }); });
  CLI::App* run = p->get_subcommand("run");
  run->add_option("--taught", a->taught, "taught cell YAML (vgrip planner teach, or a demo's taught_cell.yaml)")->required();
  run->add_option("--method", a->method, "15a (exterior orientation) or 15b (relative orientation)")->check(CLI::IsMember({"15a", "15b"}));
  run->add_flag("--no-predict", a->no_predict, "use each measurement as it is (horizon 0)");
  run->add_option("--place-deg", a->place_deg, "joints A1..A6 of the place position, degrees");
  run->add_option("--duration", a->duration, "wall seconds to run (default: until SIGTERM)");
  run->callback([a, &exit_code] { exit_code = report_errors("planner run", [&] { return run_planner(*a); }); });
}

}  // namespace vgrip::apps
