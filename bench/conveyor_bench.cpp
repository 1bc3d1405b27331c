#include "vgrip/bench/conveyor_bench.hpp"

#include <cstdio>
#include <stdexcept>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "vgrip/demo/conveyor_demo.hpp"

namespace vgrip::bench {

namespace {
int run_conveyor_bench(const ConveyorBenchOptions& opt) {
  std::vector<demo::ConveyorDemoReport> rows;
  const std::size_t total = opt.speeds.size() * opt.methods.size() * opt.predictor.size() * opt.encoder.size() * opt.plane.size();
  for (double v : opt.speeds)
    for (const std::string& m : opt.methods)
      for (const std::string& p : opt.predictor)
        for (const std::string& e : opt.encoder)
          for (const std::string& pl : opt.plane) {
            demo::ConveyorDemoConfig cfg;
            cfg.belt_speed = v;
            cfg.parts = opt.parts;
            cfg.attempts = opt.attempts;
            if (opt.spacing_m > 0 && v > 0) cfg.spawn_period_s = opt.spacing_m / v;
            cfg.seed = opt.seed;
            cfg.method = nodes::grip_method_from_string(m);
            cfg.predict = p == "on";
            cfg.encoder = e == "on";
            cfg.on_plane = pl == "on";
            cfg.belt_step_at_grip = opt.belt_step_at_grip;
            cfg.belt_profile = opt.belt_profile;
            cfg.belt_events = opt.belt_events;
            cfg.camera_hz = opt.camera_hz;
            cfg.progress = [](const std::string& line) { std::fprintf(stderr, "  %s\n", line.c_str()); };  // a line a part
            std::fprintf(stderr, "bench conveyor [%zu/%zu] %.2f m/s, %s, predictor %s, encoder %s, plane %s, belt x%.2f at grip, %d parts\n",
                         rows.size() + 1, total, v, m.c_str(), p.c_str(), e.c_str(), pl.c_str(), opt.belt_step_at_grip, opt.parts);
            rows.push_back(demo::run_conveyor_demo(cfg));
            const demo::ConveyorDemoReport& r = rows.back();
            std::fprintf(stderr, "  gripped %d/%d (went for %d, %d of them missed, %d on another part), p95 %.2f mm %.2f deg, %.2fx real time\n",
                         r.grasped, r.parts, r.attempted, r.attempts_missed, r.wrong_instance, r.grasp_error_mm.p95,
                         r.grasp_error_deg.p95, r.realtime_factor);
          }
  std::printf("%-6s %-6s %-5s %-5s %-5s %5s %8s %6s %6s %6s %9s %9s %9s %9s %9s %10s %10s %8s %6s\n", "m/s", "method", "pred", "enc", "plane",
              "step", "success", "tried", "missed", "wrong", "mm med", "mm p95", "mm max", "deg p95", "deg max", "close mm", "lat med", "lat p95", "RTF");
  nlohmann::json j = nlohmann::json::array();
  for (const demo::ConveyorDemoReport& r : rows) {
    std::printf("%-6.2f %-6s %-5s %-5s %-5s %5.2f %7.0f%% %6d %6d %6d %9.2f %9.2f %9.2f %9.2f %9.2f %10.1f %10.2f %8.2f %6.2f\n",
                r.config.belt_speed, nodes::to_string(r.config.method), r.config.predict ? "on" : "off", r.config.encoder ? "on" : "off",
                r.config.on_plane ? "on" : "off", r.config.belt_step_at_grip, 100 * r.success_rate, r.attempted, r.attempts_missed, r.wrong_instance,
                r.grasp_error_mm.median, r.grasp_error_mm.p95, r.grasp_error_mm.max, r.grasp_error_deg.p95,
                r.grasp_error_deg.max, r.close_error_mm.median, r.latency_ms.median, r.latency_ms.p95, r.realtime_factor);
    j.push_back(nlohmann::json::parse(r.to_json()));
  }
  if (!opt.json.empty()) {
    std::ofstream f(opt.json);
    f << j.dump(1) << "\n";
    if (!f) throw std::runtime_error("cannot write " + opt.json);
  }
  return 0;
}
}  // namespace

void add_conveyor_bench(CLI::App& bench, int& exit_code) {
  auto opt = std::make_shared<ConveyorBenchOptions>();
  CLI::App* c = bench.add_subcommand("conveyor", "The conveyor demo over belt speeds and methods, with and without prediction");
  c->add_option("--speeds", opt->speeds, "belt speeds, m/s")->delimiter(',');
  c->add_option("--methods", opt->methods, "15a and/or 15b")->delimiter(',')->check(CLI::IsMember({"15a", "15b"}));
  c->add_option("--predictor", opt->predictor, "on and/or off")->delimiter(',')->check(CLI::IsMember({"on", "off"}));
  c->add_option("--encoder", opt->encoder, "on and/or off: the belt's encoder")->delimiter(',')->check(CLI::IsMember({"on", "off"}));
  c->add_option("--plane", opt->plane, "on and/or off: the planner keeps the part flat on the belt (off: its full pose from vision)")
      ->delimiter(',')
      ->check(CLI::IsMember({"on", "off"}));
  c->add_option("--belt-step-at-grip", opt->belt_step_at_grip, "the belt's speed times this as each blind approach starts")
      ->check(CLI::Range(0.0, 2.0));
  c->add_option("--belt-profile", opt->belt_profile, "the belt's speed through each run: T:V points (s, m/s)")->delimiter(' ');
  c->add_option("--belt-events", opt->belt_events, "N random belt events a run (speed steps, stops), seeded by --seed")
      ->check(CLI::Range(0, 1000));
  c->add_option("--camera-hz", opt->camera_hz, "the stereo pair's rate")->check(CLI::Range(5.0, 120.0));
  c->add_option("--parts", opt->parts, "parts per run (with --attempts: the most fed)")->check(CLI::Range(1, 5000));
  c->add_option("--spacing", opt->spacing_m, "parts this far apart on the belt, m (at least 0.15; else the demo's 7 s period)")
      ->check(CLI::Range(0.15, 100.0));
  c->add_option("--attempts", opt->attempts, "each run ends once the planner has gone for this many parts")->check(CLI::Range(1, 10000));
  c->add_option("--seed", opt->seed, "scenario seed");
  c->add_option("--json", opt->json, "also write the rows (each run's report) to this file");
  c->callback([opt, &exit_code] { exit_code = run_conveyor_bench(*opt); });
}

}  // namespace vgrip::bench
