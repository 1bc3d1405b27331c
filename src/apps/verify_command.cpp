#include "verify_command.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

#include "report_errors.hpp"
#include "vgrip/verify/report.hpp"

namespace vgrip::apps {

namespace {
struct VerifyArgs {
  std::vector<double> baselines{0.45, 0.33, 0.22};
  int object_positions = 3, vantage_points = 10, ga_generations = 300, ga_runs = 3;
  double noise_px = 0.5, robot_noise_mm = 0, robot_noise_deg = 0, feature_size = 0.12;
  unsigned seed = 1;
  bool images = false;
  std::string method = "tsai", out;
};

int run_verify(const VerifyArgs& a) {
  ExperimentOptions o;
  o.baselines = a.baselines;
  o.object_positions = a.object_positions;
  o.feature_size = a.feature_size;
  o.images = a.images;
  o.vantage_points = a.vantage_points;
  o.noise_px = a.noise_px;
  o.robot_noise_mm = a.robot_noise_mm;
  o.robot_noise_deg = a.robot_noise_deg;
  o.ga_generations = a.ga_generations;
  o.ga_runs = a.ga_runs;
  o.seed = a.seed;
  o.method = hand_eye_method_from_string(a.method);
  o.progress = [](const std::string& s) { std::fprintf(stderr, "verify: %s\n", s.c_str()); };
  const ExperimentResult r = run_experiment(o);
  const VerifyVerdict v = write_verify_report(r, a.out);
  std::fputs(v.summary.c_str(), stdout);
  return v.goals_met ? 0 : 3;
}
}  // namespace

void add_verify_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<VerifyArgs>();
  CLI::App* c = app.add_subcommand("verify", "The chapter's experiment (section 5, Fig. 11/12): calibrate per baseline, then "
                                             "measure an object's pose from vantage points and judge its repeatability");
  c->add_option("--baselines", a->baselines, "stereo baselines, m")->delimiter(',')->check(CLI::Range(0.05, 1.0));
  c->add_option("--object-positions", a->object_positions, "object positions per baseline")->check(CLI::Range(1, 20));
  c->add_option("--vantage-points", a->vantage_points, "vantage points per object position")->check(CLI::Range(2, 100));
  c->add_option("--feature-size", a->feature_size,
                "the object's 3 features: a triangle this long (and 2/3 as wide), m (default 0.12; with --images 0.06, so that "
                "a whole tag fits around each feature in both views)")
      ->check(CLI::Range(0.01, 0.5));
  c->add_option("--noise-px", a->noise_px, "pixel noise, px (sigma)")->check(CLI::Range(0.0, 5.0));
  c->add_option("--robot-noise-mm", a->robot_noise_mm, "noise on the calibration stations' X_RF translation, mm (sigma)")->check(CLI::Range(0.0, 5.0));
  c->add_option("--robot-noise-deg", a->robot_noise_deg, "noise on their rotation, deg (sigma)")->check(CLI::Range(0.0, 1.0));
  c->add_option("--method", a->method, "closed-form hand-eye before the GA")->check(CLI::IsMember({"tsai", "park", "daniilidis"}));
  c->add_option("--ga-generations", a->ga_generations, "GA generations (the chapter: 300)")->check(CLI::Range(1, 10000));
  c->add_option("--ga-runs", a->ga_runs, "GA runs at most per baseline, until its own data repeat within +-1 mm (the chapter: 3)")
      ->check(CLI::Range(1, 20));
  c->add_option("--seed", a->seed, "seed of the scene and the noise");
  c->add_flag("--images", a->images, "features from rendered images through the AprilTag detector (the centres of three "
                                     "small tags), and the calibration's corners from rendered chessboard images, instead of "
                                     "the camera model with --noise-px");
  c->add_option("--out", a->out, "folder for report.json, fig11.png, fig12.png, summary.txt")->required();
  c->callback([a, c, &exit_code] {
    if (a->images && c->count("--feature-size") == 0) a->feature_size = 0.06;
    exit_code = report_errors("verify", [&] { return run_verify(*a); });
  });
}

}  // namespace vgrip::apps
