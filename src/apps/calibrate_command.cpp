#include "calibrate_command.hpp"
#include "report_errors.hpp"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cell_files.hpp"
#include "vgrip/calib/calib_file.hpp"
#include "vgrip/calib/calibrate.hpp"
#include "vgrip/calib/station_plan.hpp"
#include "vgrip/calib/synth.hpp"
#include "vgrip/camera/camera_io.hpp"
#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/geometry/units.hpp"

namespace vgrip::apps {

namespace {

struct SynthArgs {
  SynthOptions opt;
  std::string out;
};

struct PlanArgs {
  StationPlanOptions opt;
  ChessboardTarget target{8, 6, 0.012};
  std::string camera1, camera2, hand_eye, tool1, tool2, board, out;
  bool eye_to_hand = false;
  bool intrinsics = false;  ///< also a plan per camera for its intrinsics, PLAN-intrinsics-cN.yaml
  IntrinsicsPlanOptions intrinsics_opt;
};

struct HandEyeArgs {
  std::string dataset, method = "all", refine = "lsq", out, report, poses = "stereo";
  bool eye_to_hand = false;
  double robot_sigma_mm = 0, robot_sigma_deg = 0, pixel_sigma = 0;
  std::string stereo;  ///< stereo.yaml from vgrip calibrate stereo: X_C1C2 to compare with the hand-eye frames
  bool robot_as_recorded = false, no_check = false;
  unsigned seed = 1;
};

int run_synth(const SynthArgs& a) {
  std::filesystem::create_directories(a.out);
  const SynthDataset s = make_synth_dataset(a.opt);
  save_calib_dataset(s.data, (std::filesystem::path(a.out) / "dataset.yaml").string());
  save_ground_truth(s, (std::filesystem::path(a.out) / "ground_truth.yaml").string());
  for (const auto& [name, cam] : s.data.cameras)
    save_camera_opencv(cam, (std::filesystem::path(a.out) / ("camera" + name.substr(1) + ".yaml")).string());
  std::cout << "wrote " << a.out << "/dataset.yaml (" << s.data.stations.size() << " stations, "
            << s.data.cameras.size() << " cameras), " << a.out << "/ground_truth.yaml and the camera files\n";
  return 0;
}

// A camera's hand frame (X_FC, or X_RC eye-to-hand): a KUKA frame given on the command line, else the key
// in the hand-eye file.
Transform hand_frame(const PlanArgs& a, const std::string& cam, const std::string& kuka) {
  if (!kuka.empty()) return transform_from_kuka(parse_kuka_frame(kuka));
  if (a.hand_eye.empty()) throw std::invalid_argument("give --hand-eye FILE or --tool" + cam.substr(1) + " for camera " + cam);
  return load_calib_frame(a.hand_eye, (a.eye_to_hand ? "X_R" : "X_F") + cam);
}

int run_plan(const PlanArgs& a) {
  CalibDataset d;
  d.target = a.target;
  d.cameras["C1"] = load_camera(a.camera1);
  if (!a.camera2.empty()) d.cameras["C2"] = load_camera(a.camera2);
  std::map<std::string, Transform> hand{{"C1", hand_frame(a, "C1", a.tool1)}};
  if (d.cameras.count("C2")) hand["C2"] = hand_frame(a, "C2", a.tool2);
  const std::string board_key = a.eye_to_hand ? "X_FT" : "X_RT";
  if (a.board.empty() && a.hand_eye.empty())
    throw std::invalid_argument("give --board (the board's frame, " + board_key + ") or a --hand-eye file with " + board_key);
  const Transform X_board = a.board.empty() ? load_calib_frame(a.hand_eye, board_key) : transform_from_kuka(parse_kuka_frame(a.board));
  const std::vector<Transform> X_RF = plan_stations(d.target, d.cameras, hand, X_board, a.eye_to_hand, a.opt);
  for (const Transform& X : X_RF) d.stations.push_back({X, {}});
  save_calib_plan(d, a.out);
  std::vector<Transform> chain;
  for (const Transform& X : X_RF) chain.push_back(robot_chain(X, a.eye_to_hand));
  const StationDiversity div = station_diversity(chain);
  std::cout << "wrote " << a.out << ": " << X_RF.size() << " stations for " << d.cameras.size()
            << " camera(s); record the images it names at each, then run vgrip calibrate hand-eye on it\n";
  for (std::size_t i = 0; i < X_RF.size(); ++i)
    std::cout << "  station " << (i + 1 < 10 ? " " : "") << i + 1 << "  " << format_kuka_frame(kuka_from_transform(X_RF[i]), 2) << "\n";
  std::cout << "stations: " << div.advice << "\n";
  if (a.intrinsics)
    for (const auto& [cam, c] : d.cameras) {
      CalibDataset di;
      di.target = d.target;
      di.cameras[cam] = c;
      for (const Transform& X : plan_intrinsic_stations(d.target, c, hand.at(cam), X_board, a.eye_to_hand, a.intrinsics_opt))
        di.stations.push_back({X, {}});
      std::string lower = cam;
      for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      const std::filesystem::path p(a.out);
      const std::string file = (p.parent_path() / (p.stem().string() + "-intrinsics-" + lower + ".yaml")).string();
      save_calib_plan(di, file, "intr_");
      std::cout << "wrote " << file << ": " << di.stations.size() << " stations for camera " << cam
                << "'s intrinsics (the board at the image's corners and edges, tilted about both axes); record "
                << "images/intr_" << lower << "_NNN.png at each, then vgrip calibrate camera --images '"
                << (p.parent_path() / "images" / ("intr_" + lower + "_*.png")).string() << "'\n";
    }
  std::cout << "check each pose is reachable and free of collisions before you run it: the plan knows the cameras and the board, not the robot\n";
  return 0;
}

nlohmann::json camera_json(const CalibDataset& d, const RigCalibration& c, const std::string& cam) {
  return {{"X", row_major(c.X_hand.at(cam))},
          {"kuka", format_kuka_frame(kuka_from_transform(c.X_hand.at(cam)))},
          {"reprojection_rms_px", reprojection_rms(d, c, cam)}};
}

nlohmann::json calib_json(const CalibDataset& d, const RigCalibration& c) {
  nlohmann::json j;
  j["method"] = c.method;
  for (const auto& [cam, X] : c.X_hand) j["cameras"][cam] = camera_json(d, c, cam);
  j["X_target"] = row_major(c.X_target);
  if (const auto rep = stereo_repeatability(d, c))
    j["repeatability"] = {{"stations", rep->stations}, {"points", rep->points}, {"rms_mm", rep->rms_mm},
                          {"max_mm", rep->max_mm}, {"max_vs_first_mm", rep->max_vs_first_mm}};
  for (const auto& [cam, X] : c.X_hand) {
    const TargetScatter s = target_scatter(d, c, cam);
    j["target_scatter"][cam] = {{"rms_mm", s.rms_mm}, {"rms_deg", s.rms_deg}};
  }
  return j;
}

RigOptions rig_options(const HandEyeArgs& a) {
  RigOptions o;
  if (a.method != "all") o.methods = {hand_eye_method_from_string(a.method)};
  o.eye_to_hand = a.eye_to_hand;
  o.poses = a.poses == "mono" ? TargetPoses::Mono : TargetPoses::Stereo;
  o.refine = a.refine == "lsq" ? Refinement::Lsq : a.refine == "ga" ? Refinement::Ga : Refinement::None;
  o.lsq.robot_sigma_mm = a.robot_sigma_mm;
  o.lsq.robot_sigma_deg = a.robot_sigma_deg;
  o.lsq.pixel_sigma = a.pixel_sigma;
  o.lsq.estimate_robot_noise = !a.robot_as_recorded;
  o.ga.seed = a.seed;
  o.ga.progress = [gens = o.ga.generations](int g, double f) {
    if (g % 25 == 0 || g == gens) std::fprintf(stderr, "ga: generation %3d/%d  f = %.3f mm\n", g, gens, f * 1e3);
  };
  o.check = !a.no_check;
  o.progress = [](const std::string& line) { std::cerr << line << "\n"; };
  return o;
}

nlohmann::json evidence_json(const HeldOutEvidence& e) {
  return {{"loso_rms_px", e.loso_rms_px}, {"stations", e.stations}, {"scatter_mm", e.scatter_mm}, {"scatter_deg", e.scatter_deg}};
}

// The closed forms, each into the report, the best of them refined, and what the check kept.
void report_rig(const HandEyeArgs& a, const CalibDataset& d, const RigResult& r, nlohmann::json& report) {
  for (const auto& [m, cf] : r.closed_forms) {
    nlohmann::json jm = calib_json(d, cf.calib);
    for (const auto& [cam, he] : cf.per_camera) {
      jm["cameras"][cam]["rot_residual_deg"] = he.rot_residual_deg;
      jm["cameras"][cam]["trans_residual_mm"] = he.trans_residual_mm;
    }
    report["methods"][to_string(m)] = jm;
    std::cerr << to_string(m) << ": reprojection " << r.reprojection_px.at(m) << " px\n";
  }
  if (const auto& l = r.lsq) {
    std::cerr << "lsq: reprojection through the recorded robot poses " << l->initial_rms_px << " -> " << l->final_rms_px
              << " px in " << l->iterations << " iterations\n";
    const bool given_robot = a.robot_sigma_mm > 0 && a.robot_sigma_deg > 0;
    if (l->pixel_sigma > 0)
      std::fprintf(stderr, "lsq: noise per axis: corners %.3f px (%s), robot %.3f mm %.4f deg (%s)\n", l->pixel_sigma,
                   a.pixel_sigma > 0 ? "given" : "estimated", l->robot_sigma_mm, l->robot_sigma_deg,
                   given_robot ? "given" : "estimated");
    report["lsq"] = {{"pixel_sigma", l->pixel_sigma},
                     {"pixel_sigma_estimated", l->pixel_sigma > 0 && !(a.pixel_sigma > 0)},
                     {"robot_sigma_mm", l->robot_sigma_mm},
                     {"robot_sigma_deg", l->robot_sigma_deg},
                     {"robot_sigma_estimated", l->pixel_sigma > 0 && !given_robot},
                     {"noise_rounds", l->noise_rounds},
                     {"initial_rms_px", l->initial_rms_px},
                     {"final_rms_px", l->final_rms_px}};
  }
  if (const auto& g = r.ga)
    report["ga"] = {{"f_initial_mm", g->f_initial_m * 1e3}, {"f_final_mm", g->f_final_m * 1e3}, {"bits", g->bits},
                    {"corrections_mm_deg", std::vector<double>(g->corrections, g->corrections + 12)}};
  nlohmann::json check = {{"refinement_kept", r.refinement_kept}, {"verdict", r.verdict}};
  if (r.closed_evidence) check["closed_form"] = evidence_json(*r.closed_evidence);
  if (r.refined_evidence) check["refined"] = evidence_json(*r.refined_evidence);
  report["check"] = check;
  std::cerr << r.verdict << "\n";
}

int run_hand_eye(const HandEyeArgs& a) {
  const CalibDataset d = load_calib_dataset(a.dataset);
  nlohmann::json report;
  report["dataset"] = a.dataset;
  std::vector<Transform> X_RF;
  for (const auto& s : d.stations) X_RF.push_back(robot_chain(s.X_RF, a.eye_to_hand));
  const StationDiversity div = station_diversity(X_RF);
  report["station_diversity"] = {{"stations", div.stations},
                                 {"axis_strength_deg", {div.axis_strength_deg[0], div.axis_strength_deg[1], div.axis_strength_deg[2]}},
                                 {"adequate", div.adequate},
                                 {"advice", div.advice}};
  std::cerr << "stations: " << div.advice << "\n";
  const std::string problem = check_dataset(d);
  if (!problem.empty()) throw std::runtime_error(a.dataset + ": " + problem);
  const StationPoses poses = station_target_poses(d, a.poses == "mono" ? TargetPoses::Mono : TargetPoses::Stereo);
  report["station_poses"] = poses.X_C1C2 ? "stereo" : "mono";
  if (poses.X_C1C2) report["X_C1C2"] = row_major(*poses.X_C1C2);
  std::cerr << "station poses: " << (poses.X_C1C2 ? "one bundle over the pair C1-C2" : "each camera's PnP") << "\n";

  const auto t0 = std::chrono::steady_clock::now();
  const RigResult r = calibrate_rig(d, rig_options(a));
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.ok()) throw std::runtime_error(r.message);
  report_rig(a, d, r, report);
  const RigCalibration& result = r.calib;
  report["result"] = calib_json(d, result);
  report["result"]["refine"] = a.refine;
  report["result"]["refinement_kept"] = r.refinement_kept;
  report["result"]["seconds"] = secs;
  if (!a.stereo.empty()) {
    if (!result.X_hand.count("C1") || !result.X_hand.count("C2")) throw std::runtime_error("--stereo needs a dataset with cameras C1 and C2");
    const Transform X_stereo = load_calib_frame(a.stereo, "X_C1C2");
    const Transform X_he = result.X_hand.at("C1").inverse() * result.X_hand.at("C2");
    const Transform D = X_stereo.inverse() * X_he;
    const double mm = D.translation().norm() * 1e3, deg = rotation_distance(D.linear(), Mat3::Identity()) / kDeg;
    std::fprintf(stderr, "X_C1C2 of the hand-eye frames against %s: %.2f mm %.3f deg apart\n", a.stereo.c_str(), mm, deg);
    report["stereo_agreement"] = {{"file", a.stereo}, {"mm", mm}, {"deg", deg}};
  }
  save_calib_file(result, a.out);
  if (!a.report.empty()) {
    std::ofstream f(a.report);
    f << report.dump(1) << "\n";
    if (!f) throw std::runtime_error("cannot write " + a.report);
  }
  std::cout << "wrote " << a.out << " (" << result.method << ")\n";
  for (const auto& [cam, X] : result.X_hand)
    std::cout << (a.eye_to_hand ? "X_R" : "X_F") << cam << " " << format_kuka_frame(kuka_from_transform(X)) << "\n";
  return 0;
}

}  // namespace

void add_calibrate_command(CLI::App& app, int& exit_code) {
  CLI::App* cal = app.add_subcommand("calibrate", "Camera and hand-eye calibration");
  cal->require_subcommand(1);

  auto sa = std::make_shared<SynthArgs>();
  CLI::App* synth = cal->add_subcommand("synth", "Write a synthetic dataset and its ground truth");
  synth->add_option("--out", sa->out, "output folder")->required();
  synth->add_option("--poses", sa->opt.poses, "stations")->check(CLI::PositiveNumber);
  synth->add_option("--noise-px", sa->opt.noise_px, "corner noise, px")->check(CLI::NonNegativeNumber);
  synth->add_option("--robot-noise-mm", sa->opt.robot_noise_mm, "robot translation noise")->check(CLI::NonNegativeNumber);
  synth->add_option("--robot-noise-deg", sa->opt.robot_noise_deg, "robot rotation noise")->check(CLI::NonNegativeNumber);
  synth->add_option("--baseline", sa->opt.baseline, "stereo baseline, m (0: one camera)")->check(CLI::NonNegativeNumber);
  synth->add_option("--seed", sa->opt.seed, "random seed");
  synth->add_flag("--eye-to-hand", sa->opt.eye_to_hand, "cameras fixed in the cell, board on the flange");
  synth->add_flag("--planned", sa->opt.planned, "stations as vgrip calibrate plan places them, not drawn at random");
  synth->callback([sa, &exit_code] { exit_code = report_errors("calibrate synth", [&] { return run_synth(*sa); }); });

  auto pa = std::make_shared<PlanArgs>();
  CLI::App* plan = cal->add_subcommand("plan", "Plan the stations of a calibration: robot poses that excite every rotation axis");
  plan->add_option("--camera1", pa->camera1, "camera 1 intrinsics and distortion: OpenCV or ROS camera YAML")->required();
  plan->add_option("--camera2", pa->camera2, "camera 2, the same (stereo: every station sees the board in both)");
  plan->add_option("--hand-eye", pa->hand_eye,
                   "nominal hand-eye frames (X_FC1, X_FC2; eye-to-hand X_RC1, X_RC2) and, unless --board, the board's frame "
                   "(X_RT; X_FT): a calib.yaml or a file of those keys, 16 numbers each");
  plan->add_option("--tool1", pa->tool1, "camera 1's nominal X_FC1 (X_RC1) as a KUKA frame, mm and deg, instead of --hand-eye");
  plan->add_option("--tool2", pa->tool2, "camera 2's, the same");
  plan->add_option("--board", pa->board, "the board's frame X_RT (eye-to-hand: X_FT) as a KUKA frame, mm and deg");
  plan->add_option("--cols", pa->target.cols, "board: inner corners along x")->check(CLI::Range(2, 100));
  plan->add_option("--rows", pa->target.rows, "board: inner corners along y")->check(CLI::Range(2, 100));
  plan->add_option("--square", pa->target.square, "board: square size, m")->check(CLI::PositiveNumber);
  plan->add_option("--stations", pa->opt.stations, "stations")->check(CLI::Range(3, 200));
  plan->add_option("--distance", pa->opt.distance, "camera 1 to the board's centre, m")->check(CLI::PositiveNumber);
  plan->add_option("--max-tilt", pa->opt.max_tilt_deg, "camera axis off the board's normal, deg")->check(CLI::Range(0.0, 79.0));
  plan->add_option("--max-roll", pa->opt.max_roll_deg, "about the camera axis, deg")->check(CLI::Range(0.0, 180.0));
  plan->add_flag("--eye-to-hand", pa->eye_to_hand, "cameras fixed in the cell, board on the flange");
  plan->add_flag("--intrinsics", pa->intrinsics,
                 "also plan each camera's intrinsics calibration: PLAN-intrinsics-c1.yaml (-c2), images/intr_c1_NNN.png");
  plan->add_option("--intrinsics-views", pa->intrinsics_opt.views, "views per camera for its intrinsics")->check(CLI::Range(3, 200));
  plan->add_option("--intrinsics-tilt", pa->intrinsics_opt.max_tilt_deg, "the board's tilt in them, deg")->check(CLI::Range(0.0, 79.0));
  plan->add_option("--intrinsics-fill", pa->intrinsics_opt.fill, "the board's width as a fraction of the image's")
      ->check(CLI::Range(0.05, 0.95));
  plan->add_option("--out", pa->out, "the plan: a dataset YAML with KUKA frames and image names")->required();
  plan->callback([pa, &exit_code] { exit_code = report_errors("calibrate plan", [&] { return run_plan(*pa); }); });

  add_camera_calibration_commands(cal, exit_code);

  auto ha = std::make_shared<HandEyeArgs>();
  CLI::App* he = cal->add_subcommand("hand-eye", "Calibrate the hand-eye frames of a dataset");
  he->add_option("dataset", ha->dataset, "dataset YAML")->required();
  he->add_option("--method", ha->method, "tsai|park|daniilidis|all (all: keep the best reprojection)")
      ->check(CLI::IsMember({"tsai", "park", "daniilidis", "all"}));
  he->add_option("--refine", ha->refine, "none|ga|lsq")->check(CLI::IsMember({"none", "ga", "lsq"}));
  he->add_option("--out", ha->out, "calibration YAML")->required();
  he->add_option("--report", ha->report, "JSON report");
  he->add_flag("--eye-to-hand", ha->eye_to_hand, "camera fixed in the cell, target on the flange");
  he->add_option("--poses", ha->poses,
                 "station target poses for the closed forms: stereo (a bundle over the pair C1-C2, each camera's PnP "
                 "without one) or mono (each camera's own PnP)")
      ->check(CLI::IsMember({"stereo", "mono"}));
  he->add_option("--robot-sigma-mm", ha->robot_sigma_mm,
                 "the robot's pose noise per axis for lsq, mm (with --robot-sigma-deg; default: estimated from the data)")
      ->check(CLI::NonNegativeNumber);
  he->add_option("--robot-sigma-deg", ha->robot_sigma_deg, "the same, deg")->check(CLI::NonNegativeNumber);
  he->add_flag("--robot-as-recorded", ha->robot_as_recorded,
               "lsq trusts the recorded robot poses exactly (no per-station corrections), unless --robot-sigma-* are given");
  he->add_option("--stereo", ha->stereo,
                 "stereo.yaml from vgrip calibrate stereo: prints how far its X_C1C2 lies from the hand-eye frames' (a check)");
  he->add_flag("--no-check", ha->no_check,
               "keep the refinement without comparing it to the closed form on held-out stations and target scatter");
  he->add_option("--pixel-sigma", ha->pixel_sigma,
                 "corner noise, px per axis, that the robot priors weigh against (default: estimated from the residuals)")
      ->check(CLI::NonNegativeNumber);
  he->add_option("--seed", ha->seed, "GA seed");
  he->callback([ha, &exit_code] { exit_code = report_errors("calibrate hand-eye", [&] { return run_hand_eye(*ha); }); });
}

}  // namespace vgrip::apps
