#include "sim_command.hpp"
#include "report_errors.hpp"
#include "stop_signal.hpp"

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>

#include "vgrip/sim/sim_node.hpp"

namespace vgrip::apps {

namespace {

struct SimArgs {
  std::string config, lcm_url, prefix;
  double duration = 10;
  bool fast = false;
};

// Scenario keys (all optional): belt_speed, parts, part_spacing, seed, baseline, focus, noise_gray,
// camera_hz, status_hz.
sim::SimNodeConfig load_scenario(const std::string& path) {
  sim::SimNodeConfig cfg;
  if (path.empty()) return cfg;
  YAML::Node n;
  try {
    n = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("scenario " + path + ": " + e.what());
  }
  auto num = [&](const char* key, double lo, double hi, double def) {
    if (!n[key]) return def;
    double v = 0;
    try {
      v = n[key].as<double>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error("scenario " + path + ": " + key + " is not a number");
    }
    if (!(v >= lo && v <= hi))
      throw std::runtime_error("scenario " + path + ": " + key + " = " + std::to_string(v) + " outside [" +
                               std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  };
  cfg.world.belt.speed = num("belt_speed", -2, 2, cfg.world.belt.speed);
  cfg.parts = static_cast<int>(num("parts", 0, 20, cfg.parts));
  cfg.part_spacing = num("part_spacing", 0.12, 2, cfg.part_spacing);
  cfg.seed = static_cast<unsigned>(num("seed", 0, 4e9, cfg.seed));
  const double baseline = num("baseline", 0.05, 0.6, 0.22), focus = num("focus", 0.2, 1.0, 0.45);
  cfg.rig = sim::StereoRigConfig::chapter(baseline, focus);
  cfg.rig.noise_gray = num("noise_gray", 0, 20, cfg.rig.noise_gray);
  cfg.camera_hz = num("camera_hz", 1, 120, cfg.camera_hz);
  cfg.status_hz = num("status_hz", 10, 1000, cfg.status_hz);
  return cfg;
}

int run_sim(const SimArgs& a) {
  sim::SimNodeConfig cfg = load_scenario(a.config);
  cfg.channels.prefix = a.prefix;
  lcm::LCM lcm(a.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at '" + a.lcm_url + "'");
  catch_stop_signals();
  sim::SimNode node(lcm, cfg);
  const auto start = std::chrono::steady_clock::now();
  long next_report = 1;
  while (!stop_requested() && node.time() < a.duration) {
    node.step();
    while (lcm.handleTimeout(0) > 0) {
    }
    if (!a.fast)  // free-running against the clock
      std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(node.time())));
    if (node.time() >= next_report) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::fprintf(stderr, "sim: t = %5.1f s  (%.2fx real time)  arm %s  commands rejected %lld\n", node.time(),
                   node.time() / wall, to_string(node.controller().status().mode),
                   static_cast<long long>(node.health().rejected_count()));
      ++next_report;
    }
  }
  return 0;
}

}  // namespace

void add_sim_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<SimArgs>();
  CLI::App* c = app.add_subcommand("sim", "Run the simulated cell (arm, belt, parts, stereo cameras) as an LCM node");
  c->add_option("--config", a->config, "scenario YAML (belt_speed, parts, part_spacing, seed, baseline, focus, noise_gray, camera_hz, status_hz)");
  c->add_option("--lcm-url", a->lcm_url, "LCM URL (default: LCM's own, UDP multicast with ttl=0)");
  c->add_option("--channel-prefix", a->prefix, "prefix of every channel");
  c->add_option("--duration", a->duration, "simulated seconds")->check(CLI::PositiveNumber);
  c->add_flag("--fast", a->fast, "as fast as possible instead of against the clock");
  c->callback([a, &exit_code] { exit_code = report_errors("sim", [&] { return run_sim(*a); }); });
}

}  // namespace vgrip::apps
