#include "verify_command.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "report_errors.hpp"
#include "vgrip/verify/experiment.hpp"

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

const char* kCoord[6] = {"kx [mm]", "ky [mm]", "kz [mm]", "A [deg]", "B [deg]", "C [deg]"};
const cv::Scalar kColour[kVariants] = {{200, 80, 0}, {0, 150, 0}, {0, 0, 210}, {160, 0, 160}, {150, 150, 150}, {60, 60, 60}};

void marker(cv::Mat& img, cv::Point p, int variant) {
  const cv::Scalar c = kColour[variant];
  switch (variant) {
    case 0: cv::rectangle(img, p - cv::Point(3, 3), p + cv::Point(3, 3), c, 1, cv::LINE_AA); break;
    case 1: cv::circle(img, p, 4, c, 1, cv::LINE_AA); break;
    case 2: {
      std::vector<cv::Point> t{p + cv::Point(0, -4), p + cv::Point(4, 3), p + cv::Point(-4, 3)};
      cv::polylines(img, t, true, c, 1, cv::LINE_AA);
      break;
    }
    case 3: cv::drawMarker(img, p, c, cv::MARKER_DIAMOND, 8, 1, cv::LINE_AA); break;
    case 4: cv::drawMarker(img, p, c, cv::MARKER_CROSS, 6, 1, cv::LINE_AA); break;
    default: cv::drawMarker(img, p, c, cv::MARKER_TILTED_CROSS, 6, 1, cv::LINE_AA);
  }
}

void text(cv::Mat& img, const std::string& s, int x, int y, double scale = 0.4) {
  cv::putText(img, s, {x, y}, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
}

/// Fig. 11: the repeatability error (pose at each vantage point minus the first of its object
/// position) per coordinate (rows) and baseline (columns), the variants as markers.
void fig11(const ExperimentResult& r, const std::string& path) {
  const int pw = 360, ph = 150, left = 60, top = 96, gap = 22;
  const int cols = static_cast<int>(r.baselines.size());
  cv::Mat img(top + 6 * (ph + gap) + 40, left + cols * (pw + gap) + 10, CV_8UC3, cv::Scalar(255, 255, 255));
  text(img, "Repeatability error vs the first vantage point of each object position (cf. the chapter's Fig. 11); blue band: the GA's data", 10, 18, 0.45);
  for (int v = 0; v < kVariants; ++v) {
    const int lx = 10 + (v % 3) * 300, ly = 38 + (v / 3) * 18;
    marker(img, {lx + 5, ly}, v);
    text(img, to_string(static_cast<Variant>(v)), lx + 14, ly + 4);
  }
  for (int b = 0; b < cols; ++b) {
    const BaselineResult& br = r.baselines[b];
    int n = 0;
    for (const auto& op : br.ops) n += static_cast<int>(op.vps.size());
    for (int c = 0; c < 6; ++c) {
      const int x0 = left + b * (pw + gap), y0 = top + c * (ph + gap);
      std::vector<std::pair<int, double>> pts[kVariants];
      double lim = 1.5;
      int idx = 0;
      for (const auto& op : br.ops) {
        for (const auto& vp : op.vps) {
          for (int v = 0; v < kVariants; ++v) {
            if (!vp.pose[v].ok || !op.vps[0].pose[v].ok) continue;
            double e = vp.pose[v].nlsf.v[c] - op.vps[0].pose[v].nlsf.v[c];
            if (c >= 3) e = std::remainder(e, 360.0);
            pts[v].emplace_back(idx, e);
            lim = std::max(lim, std::min(10.0, 1.1 * std::abs(e)));
          }
          ++idx;
        }
      }
      const auto X = [&](int i) { return x0 + 5 + static_cast<int>((pw - 10) * (i + 0.5) / std::max(1, n)); };
      const auto Y = [&](double e) { return y0 + ph / 2 - static_cast<int>(std::lround(std::clamp(e, -lim, lim) / lim * (ph / 2 - 4))); };
      if (!br.ops.empty())
        cv::rectangle(img, {x0, y0}, {X(static_cast<int>(br.ops[0].vps.size()) - 1) + (pw - 10) / std::max(1, 2 * n), y0 + ph},
                      cv::Scalar(250, 235, 215), cv::FILLED);
      cv::rectangle(img, {x0, y0}, {x0 + pw, y0 + ph}, cv::Scalar(150, 150, 150));
      cv::line(img, {x0, Y(0)}, {x0 + pw, Y(0)}, cv::Scalar(200, 200, 200));
      for (double t : {-1.0, 1.0}) cv::line(img, {x0, Y(t)}, {x0 + pw, Y(t)}, cv::Scalar(120, 120, 230), 1, cv::LINE_AA);
      for (int v = kVariants - 1; v >= 0; --v)
        for (const auto& [i, e] : pts[v]) marker(img, {X(i), Y(e)}, v);
      char lab[64];
      std::snprintf(lab, sizeof lab, "%+.1f", lim);
      text(img, lab, x0 + 3, y0 + 11, 0.35);
      std::snprintf(lab, sizeof lab, "%+.1f", -lim);
      text(img, lab, x0 + 3, y0 + ph - 3, 0.35);
      if (b == 0) text(img, kCoord[c], 4, y0 + ph / 2, 0.38);
      if (c == 0) {
        std::snprintf(lab, sizeof lab, "baseline %.0f mm", br.baseline * 1e3);
        text(img, lab, x0 + pw / 2 - 50, y0 - 6, 0.45);
      }
    }
    text(img, "vantage point (object positions one after another)", left + b * (pw + gap) + 40, top + 6 * (ph + gap) + 10);
  }
  cv::imwrite(path, img);
}

/// Fig. 12: camera 1 to the object's origin at every vantage point, per baseline.
void fig12(const ExperimentResult& r, const std::string& path) {
  const int w = 760, h = 360, left = 60, top = 40, pw = w - left - 20, ph = h - top - 50;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  text(img, "Distance between camera 1 and the object at each vantage point (cf. the chapter's Fig. 12)", 10, 18, 0.45);
  const double lo = 200, hi = 650;
  const auto Y = [&](double d) { return top + ph - static_cast<int>(std::lround((d - lo) / (hi - lo) * ph)); };
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, cv::Scalar(150, 150, 150));
  for (double d : {250.0, 400.0, 600.0}) {
    cv::line(img, {left, Y(d)}, {left + pw, Y(d)}, d == 400 ? cv::Scalar(120, 120, 230) : cv::Scalar(220, 220, 220));
    text(img, std::to_string(static_cast<int>(d)), 20, Y(d) + 4, 0.35);
  }
  text(img, "focus 400 mm", left + pw - 90, Y(400) - 4, 0.35);
  for (std::size_t b = 0; b < r.baselines.size(); ++b) {
    const BaselineResult& br = r.baselines[b];
    std::vector<double> d;
    for (const auto& op : br.ops)
      for (const auto& vp : op.vps) d.push_back(vp.distance_mm);
    for (std::size_t i = 0; i < d.size(); ++i) {
      const cv::Point p(left + 5 + static_cast<int>((pw - 10) * (i + 0.5) / d.size()), Y(d[i]));
      marker(img, p, static_cast<int>(b % 3));
      if (i > 0)
        cv::line(img, {left + 5 + static_cast<int>((pw - 10) * (i - 0.5) / d.size()), Y(d[i - 1])}, p, kColour[b % 3], 1, cv::LINE_AA);
    }
    char lab[64];
    std::snprintf(lab, sizeof lab, "baseline %.0f mm", br.baseline * 1e3);
    marker(img, {left + 10 + static_cast<int>(b) * 160, h - 18}, static_cast<int>(b % 3));
    text(img, lab, left + 20 + static_cast<int>(b) * 160, h - 14);
  }
  text(img, "[mm]", 20, top - 6, 0.35);
  cv::imwrite(path, img);
}

nlohmann::json pose_json(const PoseKuka& p) { return std::vector<double>(p.v, p.v + 6); }

struct Goal {
  double baseline, rp_mm, rp_deg;
};
const Goal kGoals[] = {{0.22, 0.40, 0.85}, {0.45, 0.25, 0.5}};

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
  namespace fs = std::filesystem;
  fs::create_directories(a.out);

  nlohmann::json j;
  j["options"] = {{"baselines_m", a.baselines}, {"object_positions", a.object_positions}, {"vantage_points", a.vantage_points},
                  {"noise_px", a.noise_px}, {"robot_noise_mm", a.robot_noise_mm}, {"robot_noise_deg", a.robot_noise_deg},
                  {"method", a.method}, {"ga_generations", a.ga_generations}, {"ga_runs", a.ga_runs}, {"seed", a.seed}, {"focus_m", o.focus},
                  {"distance_m", {o.min_distance, o.max_distance}}, {"yaw_deg", {o.min_yaw_deg, o.max_yaw_deg}},
                  {"pitch_deg", {o.min_pitch_deg, o.max_pitch_deg}}, {"triangulation", "eq. (14), linear"},
                  {"features", a.images ? "rendered images, AprilTag centres" : "camera model with pixel noise"},
                  {"calibration_corners", a.images ? "rendered chessboard images, cv::findChessboardCornersSB" : "camera model with pixel noise"}};
  nlohmann::json feats = nlohmann::json::array();
  for (const Vec3& f : r.features_O) feats.push_back({f.x() * 1e3, f.y() * 1e3, f.z() * 1e3});
  j["features_O_mm"] = feats;
  j["what"] = {{"repeatability", "per coordinate, |pose_k - pose_1| over the vantage points k >= 2 of an object position (the chapter's measure); worst over the object positions"},
               {"iso9283_rp", "RP = mean + 3 s of the distances to the barycentre (mm); 3 s of each angle (deg, the largest of A, B, C)"},
               {"iso9283_ap", "distance of the barycentre to the true pose (mm); largest offset of a mean angle from the true one (deg)"},
               {"pose", "NLSF fit of the 3 features; eq16: eq. (16) on the frame they span"}};
  j["seconds"] = r.seconds;
  std::ostringstream summary;
  char line[256];
  summary << "vgrip verify: object pose from 3 stereo features, " << a.object_positions << " object positions x " << a.vantage_points
          << " vantage points per baseline, "
          << (a.images ? std::string("features and calibration corners from rendered images (AprilTag centres, chessboard corners)") : std::to_string(a.noise_px).substr(0, 4) + " px noise")
          << "\n";
  bool all_goals = true;
  for (const BaselineResult& br : r.baselines) {
    nlohmann::json jb;
    jb["baseline_mm"] = br.baseline * 1e3;
    jb["ga"] = {{"eq19_initial_mm", br.ga_f_initial_mm}, {"eq19_final_mm", br.ga_f_final_mm}, {"seconds", br.ga_s}, {"runs", br.ga_runs}};
    jb["lsq_rms_px"] = br.lsq_rms_px;
    std::snprintf(line, sizeof line, "\nbaseline %.0f mm (GA: eq. 19 %.1f -> %.1f mm on object position 1, best of %d run%s)\n",
                  br.baseline * 1e3, br.ga_f_initial_mm, br.ga_f_final_mm, br.ga_runs, br.ga_runs == 1 ? "" : "s");
    summary << line;
    summary << "  variant                          repeat mm  deg   RP mm   deg   AP mm   deg   hand-eye C1 mm deg   +-1mm/+-1deg\n";
    for (int v = 0; v < kVariants; ++v) {
      const bool pass = br.worst_repeat_mm[v] <= 1.0 && br.worst_repeat_deg[v] <= 1.0;
      jb["variants"].push_back({{"name", to_string(static_cast<Variant>(v))},
                                {"hand_eye_error", {{"C1", {{"mm", br.hand_eye_err_mm[v][0]}, {"deg", br.hand_eye_err_deg[v][0]}}},
                                                    {"C2", {{"mm", br.hand_eye_err_mm[v][1]}, {"deg", br.hand_eye_err_deg[v][1]}}}}},
                                {"worst", {{"repeat_mm", br.worst_repeat_mm[v]}, {"repeat_deg", br.worst_repeat_deg[v]},
                                           {"rp_mm", br.worst_rp_mm[v]}, {"rp_deg", br.worst_rp_deg[v]},
                                           {"ap_mm", br.worst_ap_mm[v]}, {"ap_deg", br.worst_ap_deg[v]}}},
                                {"pass_1mm_1deg", pass}});
      std::snprintf(line, sizeof line, "  %-32s %6.2f %5.2f  %6.2f %5.2f  %6.2f %5.2f   %6.2f %5.3f        %s\n",
                    to_string(static_cast<Variant>(v)), br.worst_repeat_mm[v], br.worst_repeat_deg[v], br.worst_rp_mm[v],
                    br.worst_rp_deg[v], br.worst_ap_mm[v], br.worst_ap_deg[v], br.hand_eye_err_mm[v][0], br.hand_eye_err_deg[v][0],
                    pass ? "pass" : "FAIL");
      summary << line;
    }
    for (const ObjectPositionResult& op : br.ops) {
      nlohmann::json jo;
      jo["truth"] = pose_json(op.truth);
      for (const VantageMeasurement& m : op.vps) {
        nlohmann::json jv{{"distance_mm", m.distance_mm}, {"yaw_deg", m.yaw_deg}, {"pitch_deg", m.pitch_deg}};
        for (int v = 0; v < kVariants; ++v)
          jv["poses"].push_back(m.pose[v].ok ? nlohmann::json{{"nlsf", pose_json(m.pose[v].nlsf)}, {"eq16", pose_json(m.pose[v].eq16)}}
                                             : nlohmann::json(nullptr));
        jo["vantage_points"].push_back(jv);
      }
      for (int v = 0; v < kVariants; ++v)
        jo["variants"].push_back({{"max_repeatability", pose_json(op.max_repeatability[v])},
                                  {"iso9283", {{"rp_mm", op.iso[v].rp_mm}, {"rp_deg", std::vector<double>(op.iso[v].rp_deg, op.iso[v].rp_deg + 3)},
                                               {"ap_mm", op.iso[v].ap_mm}, {"ap_deg", std::vector<double>(op.iso[v].ap_deg, op.iso[v].ap_deg + 3)}}}});
      jb["object_positions"].push_back(jo);
    }
    for (const Goal& g : kGoals) {
      if (std::abs(g.baseline - br.baseline) > 1e-6) continue;
      const int lsq = static_cast<int>(Variant::Vgrip), tru = static_cast<int>(Variant::TrueVgrip);
      const bool met = br.worst_rp_mm[lsq] <= g.rp_mm && br.worst_rp_deg[lsq] <= g.rp_deg;
      const bool near = br.worst_rp_mm[lsq] <= 1.1 * br.worst_rp_mm[tru] && br.worst_rp_deg[lsq] <= 1.1 * br.worst_rp_deg[tru];
      all_goals = all_goals && met && near;
      jb["goal"] = {{"rp_mm", g.rp_mm}, {"rp_deg", g.rp_deg}, {"met", met}, {"within_10pct_of_true", near}};
      std::snprintf(line, sizeof line, "  goal for vgrip: RP <= %.2f mm / %.2f deg: %s; within 10 %% of the true calibration: %s\n",
                    g.rp_mm, g.rp_deg, met ? "met" : "MISSED", near ? "yes" : "NO");
      summary << line;
    }
    j["baselines"].push_back(jb);
  }
  std::snprintf(line, sizeof line, "\n%.1f s; report.json, fig11.png, fig12.png in %s\n", r.seconds, a.out.c_str());
  summary << line;
  std::ofstream(fs::path(a.out) / "report.json") << j.dump(2) << "\n";
  fig11(r, (fs::path(a.out) / "fig11.png").string());
  fig12(r, (fs::path(a.out) / "fig12.png").string());
  std::ofstream(fs::path(a.out) / "summary.txt") << summary.str();
  std::fputs(summary.str().c_str(), stdout);
  return all_goals ? 0 : 3;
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
