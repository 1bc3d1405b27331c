#include "vgrip/sim/conveyor_demo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <fstream>
#include <memory>
#include <set>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "demo_buses.hpp"
#include "demo_drawing.hpp"
#include "demo_pictures.hpp"
#include "vgrip/camera/camera_io.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/log_recorder.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/nodes/teach_recorder.hpp"
#include "vgrip/nodes/tracker_node.hpp"

namespace vgrip::sim {

namespace {
using Clock = std::chrono::steady_clock;
constexpr double kLookY = -0.55;        // m, where the cameras wait over the belt
constexpr double kLookHeight = 0.45;    // m, camera 1 above the part's top face at Look
constexpr double kGbBelowLook = 0.05;   // m, Gb: the Look TCP this much lower (the cameras still see the part)
const Vec3 kPartSize(0.10, 0.08, 0.06);

/// The part pose the cell is taught on: at rest on the belt under Look.
Transform teach_part_pose(const SimNodeConfig& c) {
  Transform X = Transform::Identity();
  X.translation() = Vec3(c.world.belt.centre.x(), kLookY, c.world.belt.centre.z() + 0.5 * kPartSize.z());
  return X;
}

Transform look_flange(const SimNodeConfig& c) {
  Transform X_RC1 = Transform::Identity();
  // Optical axis down, image x (the long side) along the belt: a part stays longest in view.
  X_RC1.linear() << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  X_RC1.translation() = teach_part_pose(c).translation() + Vec3(0, 0, 0.5 * kPartSize.z() + kLookHeight);
  return X_RC1 * c.rig.X_FC1.inverse();
}

void pump(lcm::LCM& lcm) {
  while (lcm.handleTimeout(0) > 0) {
  }
}

double pos_err_mm(const Transform& A, const Transform& B) { return (A.translation() - B.translation()).norm() * 1e3; }
double rot_err_deg(const Transform& A, const Transform& B) { return rotation_distance(A.linear(), B.linear()) * 180 / M_PI; }

nlohmann::json stats_json(const Stats& s) { return {{"median", s.median}, {"p95", s.p95}, {"max", s.max}}; }

// The tracker and planner of a one-process run: restarts kill them and start them again; what a killed
// node had counted is kept.
struct DemoNodes {
  DemoNodes(lcm::LCM& tbus, lcm::LCM& pbus, nodes::TrackerNodeConfig tc, nodes::PlannerNodeConfig pc)
      : tracker_bus(tbus), planner_bus(pbus), tracker_cfg(std::move(tc)), planner_cfg(std::move(pc)) {}
  lcm::LCM &tracker_bus, &planner_bus;
  nodes::TrackerNodeConfig tracker_cfg;
  nodes::PlannerNodeConfig planner_cfg;
  std::unique_ptr<nodes::TrackerNode> tracker;
  std::unique_ptr<nodes::PlannerNode> planner;
  int refused = 0, holds = 0, resent = 0;
  std::int64_t rejected = 0;
  std::vector<double> latencies;

  void start(const std::string& node) {
    if (node == "tracker") tracker = std::make_unique<nodes::TrackerNode>(tracker_bus, tracker_cfg);
    else planner = std::make_unique<nodes::PlannerNode>(planner_bus, planner_cfg);
  }
  void kill(const std::string& node) {
    if (node == "tracker" && tracker) {
      rejected += tracker->health().rejected_count();
      tracker.reset();
    } else if (node == "planner" && planner) {
      refused += planner->refused();
      holds += planner->watchdog_holds();
      resent += planner->resent();
      rejected += planner->health().rejected_count();
      latencies.insert(latencies.end(), planner->latency_ms().begin(), planner->latency_ms().end());
      planner.reset();
    }
  }
};

// A closing of the jaws scored against the part's true grip pose: the nearest of its symmetric twins
// (the planner may grip it turned), whose turn about the part's z is returned in `turn`.
PartOutcome score_close(const GripperClose& c, const nodes::TaughtCell& taught, const Transform& X_WGa_true, double& turn) {
  PartOutcome o;
  o.part = c.part;
  double best_deg = 1e9;
  for (int k = 0; k < taught.symmetry; ++k) {
    const double a = 2 * M_PI * k / taught.symmetry;
    const Transform X = c.X_RW * make_transform(rotation_exp(Vec3(0, 0, a)), Vec3::Zero()) * X_WGa_true;
    if (rot_err_deg(c.X_RG, X) < best_deg) best_deg = rot_err_deg(c.X_RG, X), o.grasp_error_mm = pos_err_mm(c.X_RG, X), turn = a;
  }
  o.grasp_error_deg = best_deg;
  o.t_grasp_s = c.utime * 1e-6;
  o.blind_s = (c.utime - c.features_utime) * 1e-6;
  return o;
}
}  // namespace

Stats Stats::of(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto q = [&](double f) { return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::ceil(f * v.size()) - 1))]; };
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  s.p95 = q(0.95);
  s.max = v.back();
  return s;
}

nodes::TrackerNodeConfig demo_tracker_config(const SimNodeConfig& sc) {
  nodes::TrackerNodeConfig tc;
  tc.rig = StereoRig{sc.rig.c1, sc.rig.c2, sc.rig.X_FC1.inverse() * sc.rig.X_FC2};
  tc.X_FC1 = sc.rig.X_FC1;
  tc.part = BoxPartModel::with_tags(kPartSize, 0, sc.tag_fill);
  tc.channels = sc.channels;
  return tc;
}

nodes::PlannerNodeConfig demo_planner_config(const ConveyorDemoConfig& cfg, const nodes::TaughtCell& taught,
                                             const SimNodeConfig& sc) {
  nodes::PlannerNodeConfig pc;
  pc.taught = taught;
  pc.method = cfg.method;
  pc.predict = cfg.predict;
  pc.geometry = sc.world.geometry;
  pc.limits = sc.world.limits;
  pc.channels = sc.channels;
  pc.envelope = sc.envelope;
  pc.q_place = taught.q_look;
  pc.q_place[0] -= 1.2;  // swing A1 away from the belt and drop the part beside the robot
  return pc;
}

SimNodeConfig demo_cell(const ConveyorDemoConfig& cfg) {
  SimNodeConfig c;
  c.world.belt.centre = Vec3(1.1, 0.4, 0.45);
  c.world.belt.direction = Vec3(0, 1, 0);
  c.world.belt.length = 3.0;
  c.world.belt.width = 0.5;
  c.world.belt.speed = cfg.belt_speed;
  c.rig = StereoRigConfig::chapter(cfg.baseline);
  c.parts = cfg.parts;
  c.spawn_period_s = cfg.spawn_period_s;
  c.spawn_along_m = 0.25;
  c.spawn_offset_m = 0.015;
  c.tag_fill = 0.5;  // 40 mm tags: a turned part's top tag fits the view over a longer stretch of belt
  c.spawn_yaw_rad = M_PI;
  c.identical_parts = true;
  c.seed = cfg.seed;
  c.channels.prefix = cfg.channel_prefix;
  // The cell's envelope: within the arm's reach, and the TCP never lower than 1 cm above the belt (it
  // grips the box at its centre, 3 cm above the belt).
  c.envelope.tcp_min = Vec3(-2.2, -2.2, c.world.belt.centre.z() + 0.01);
  c.envelope.tcp_max = Vec3(2.2, 2.2, 2.2);
  const ArmModel model(c.world.geometry, c.world.limits);
  const IkResult ik = model.inverse(look_flange(c), ArmModel::home());
  if (!ik.ok()) throw std::logic_error("demo cell: Look is out of reach: " + ik.message);
  c.world.q_initial = ik.q;
  return c;
}

DemoTeaching teach_demo_grip(const ConveyorDemoConfig& cfg) {
  SimNodeConfig sc = demo_cell(cfg);
  sc.world.belt.speed = 0;
  sc.parts = 0;
  sc.spawn_period_s = 0;
  lcm::LCM lcm("memq://");
  SimNode sim(lcm, sc);
  sim.add_part(teach_part_pose(sc));
  nodes::TrackerNode tracker(lcm, demo_tracker_config(sc));
  nodes::TeachRecorder rec(lcm, sc.channels, sc.rig.X_FC1, sc.world.X_FG, 15);
  const auto run_until = [&](double t_max, const std::function<bool()>& done) {
    while (sim.time() < t_max && !done()) {
      sim.step();
      pump(lcm);
    }
  };
  run_until(0.2, [] { return false; });  // the part settles on the belt
  rec.mark_look();
  run_until(1.5, [&] { return rec.look_done(); });
  // The grips a person would jog to: Gb a little below Look, Ga with the TCP at the part's centre.
  const Transform X_RG_look = sim.world().X_RF() * sc.world.X_FG;
  Transform X_RGb = X_RG_look, X_RGa = X_RG_look;
  X_RGb.translation().z() -= kGbBelowLook;
  X_RGa.translation() = sim.world().part_pose(0).translation();
  rec.mark_gb(X_RGb);
  rec.mark_ga(X_RGa);
  std::optional<nodes::TaughtCell> c = rec.cell();
  if (!c) throw std::runtime_error("teach: " + rec.error());
  c->symmetry = 2;  // the jaws grip the box the same way turned by half a turn
  return {*c, sim.world().part_pose(0)};
}

std::string ConveyorDemoReport::to_json() const {
  nlohmann::json j;
  j["parts"] = parts;
  j["grasped"] = grasped;
  j["success_rate"] = success_rate;
  j["belt_speed_mps"] = config.belt_speed;
  j["method"] = nodes::to_string(config.method);
  j["predictor"] = config.predict;
  j["baseline_m"] = config.baseline;
  j["seed"] = config.seed;
  j["grasp_error_mm"] = stats_json(grasp_error_mm);
  j["grasp_error_deg"] = stats_json(grasp_error_deg);
  j["latency_ms"] = stats_json(latency_ms);
  j["latency_ms"]["what"] = "exposure to command, compute: tracker processing + planner, wall clock";
  j["predictor_error_mm"] = stats_json(predictor_error_mm);
  j["close_error_mm"] = stats_json(close_error_mm);
  j["close_error_mm"]["what"] = "TCP to the true grip pose at every closing of the jaws, gripped or missed";
  j["realtime_factor"] = realtime_factor;
  j["sim_time_s"] = sim_time_s;
  j["wall_s"] = wall_s;
  j["refused_targets"] = refused;
  j["watchdog_holds"] = watchdog_holds;
  j["resent_commands"] = resent_commands;
  j["rejected_messages"] = rejected_messages;
  j["collisions"] = {{"samples", collision_samples}, {"first", first_collision},
                     {"what", "4 ms truth samples in which the gripper body touched the belt, the floor or a part it did not hold"}};
  j["planner_kill_to_rest_s"] = planner_kill_to_rest_s;
  if (!config.faults.empty() || !config.restarts.empty()) {
    nlohmann::json f = nlohmann::json::array();
    for (const auto& [pattern, s] : config.faults)
      f.push_back({{"channel", pattern}, {"drop", s.drop}, {"delay_s", s.delay_s}, {"jitter_s", s.jitter_s}, {"spike_s", s.spike_s},
                   {"spike_prob", s.spike_prob}, {"duplicate", s.duplicate}, {"reorder", s.reorder},
                   {"outage_s", {s.outage_from_s, s.outage_to_s}}});
    j["faults"] = f;
    nlohmann::json r = nlohmann::json::array();
    for (const auto& x : config.restarts) r.push_back({{"node", x.node}, {"t_s", x.t_s}, {"down_s", x.down_s}});
    j["restarts"] = r;
    j["relays"] = relay_summary;
  }
  nlohmann::json o = nlohmann::json::array();
  for (const PartOutcome& p : outcomes)
    o.push_back({{"part", p.part}, {"grasped", p.grasped}, {"grasp_error_mm", p.grasp_error_mm},
                 {"grasp_error_deg", p.grasp_error_deg}, {"t_grasp_s", p.t_grasp_s}, {"blind_s", p.blind_s}});
  j["outcomes"] = o;
  j["files"] = files;
  return j.dump(2);
}

std::vector<std::string> write_node_configs(const std::string& dir, const ConveyorDemoConfig& cfg,
                                            const nodes::TaughtCell& taught) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const auto path = [&](const std::string& name) { return fs::absolute(fs::path(dir) / name).string(); };
  const SimNodeConfig sc = demo_cell(cfg);
  const nodes::TrackerNodeConfig tc = demo_tracker_config(sc);
  const nodes::PlannerNodeConfig pc = demo_planner_config(cfg, taught, sc);
  save_camera_opencv(sc.rig.c1, path("camera1.yaml"));
  save_camera_opencv(sc.rig.c2, path("camera2.yaml"));
  nodes::save_taught_cell(taught, path("taught_cell.yaml"));
  const auto save = [&](const std::string& name, const YAML::Emitter& e) {
    std::ofstream f(path(name));
    f << e.c_str() << "\n";
    if (!f) throw std::runtime_error("cannot write " + path(name));
  };
  const auto seq = [](YAML::Emitter& e, const double* v, int n) {
    e << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < n; ++i) e << v[i];
    e << YAML::EndSeq;
  };
  YAML::Emitter he;
  he.SetDoublePrecision(17);
  he << YAML::BeginMap << YAML::Key << "method" << YAML::Value << "simulator (the rig's true frames)";
  for (const auto& [key, X] : {std::pair{"X_FC1", sc.rig.X_FC1}, std::pair{"X_FC2", sc.rig.X_FC2}}) {
    double m[16];
    transform_to_row_major(X, m);
    he << YAML::Key << key << YAML::Value;
    seq(he, m, 16);
  }
  he << YAML::EndMap;
  save("hand_eye.yaml", he);
  YAML::Emitter t;
  t.SetDoublePrecision(17);
  t << YAML::Comment("vgrip tracker --config tracker.yaml: the demo cell's tracker") << YAML::BeginMap;
  t << YAML::Key << "camera1" << YAML::Value << path("camera1.yaml") << YAML::Key << "camera2" << YAML::Value
    << path("camera2.yaml") << YAML::Key << "hand-eye" << YAML::Value << path("hand_eye.yaml");
  t << YAML::Key << "part-size" << YAML::Value;
  seq(t, kPartSize.data(), 3);
  t << YAML::Key << "tag-fill" << YAML::Value << sc.tag_fill << YAML::Key << "first-tag-id" << YAML::Value
    << tc.part.tags.front().id << YAML::Key << "quad-decimate" << YAML::Value << tc.detector.quad_decimate;
  if (!cfg.channel_prefix.empty()) t << YAML::Key << "channel-prefix" << YAML::Value << cfg.channel_prefix;
  t << YAML::EndMap;
  save("tracker.yaml", t);
  YAML::Emitter p;
  p.SetDoublePrecision(17);
  p << YAML::Comment("vgrip planner run --config planner.yaml: the demo cell's planner") << YAML::BeginMap;
  p << YAML::Key << "taught" << YAML::Value << path("taught_cell.yaml") << YAML::Key << "method" << YAML::Value
    << nodes::to_string(pc.method) << YAML::Key << "no-predict" << YAML::Value << !pc.predict;
  p << YAML::Key << "place-rad" << YAML::Value;
  seq(p, pc.q_place.data(), 6);
  const double box[6] = {pc.envelope.tcp_min.x(), pc.envelope.tcp_min.y(), pc.envelope.tcp_min.z(),
                         pc.envelope.tcp_max.x(), pc.envelope.tcp_max.y(), pc.envelope.tcp_max.z()};
  p << YAML::Key << "envelope-box" << YAML::Value;
  seq(p, box, 6);
  p << YAML::Key << "envelope-speed" << YAML::Value << pc.envelope.max_speed_mps;
  if (!cfg.channel_prefix.empty()) p << YAML::Key << "channel-prefix" << YAML::Value << cfg.channel_prefix;
  p << YAML::EndMap;
  save("planner.yaml", p);
  std::ofstream cao(path("part.cao"));
  cao << tc.part.cao();
  if (!cao) throw std::runtime_error("cannot write " + path("part.cao"));
  return {"taught_cell.yaml", "camera1.yaml", "camera2.yaml", "hand_eye.yaml", "tracker.yaml", "planner.yaml", "part.cao"};
}

ConveyorDemoReport run_conveyor_demo(const ConveyorDemoConfig& cfg_in) {
  const auto wall0 = Clock::now();
  ConveyorDemoConfig cfg = cfg_in;
  if (cfg.node == DemoNode::Sim) cfg.realtime = !cfg.lockstep;
  const auto say = [&](const std::string& s) {
    if (cfg.progress) cfg.progress(s);
  };
  ConveyorDemoReport rep;
  rep.config = cfg;
  namespace fs = std::filesystem;
  const bool write = !cfg.out.empty();
  if (write) fs::create_directories(cfg.out);
  const auto file = [&](const std::string& name) {
    rep.files.push_back(name);
    return (fs::path(cfg.out) / name).string();
  };

  say("teaching the grip on a part at rest under Look ...");
  const DemoTeaching teaching = teach_demo_grip(cfg);
  const nodes::TaughtCell& taught = teaching.cell;
  // The taught grip relative to the part's true pose (the planner only knows it relative to the measured one).
  const Transform X_WGa_true = teaching.X_RW_true.inverse() * taught.X_RGa;
  if (write)
    for (const std::string& f : write_node_configs(cfg.out, cfg, taught)) rep.files.push_back(f);

  SimNodeConfig sc = demo_cell(cfg);
  if (!cfg.command_key && cfg.node == DemoNode::All) cfg.command_key = msgs::CommandKey::random();
  if (!cfg.command_key && !cfg.insecure)
    throw std::invalid_argument("the simulator alone needs the cell's command key (or insecure, to take unsigned commands)");
  sc.command_guard.key = cfg.command_key;
  if ((!cfg.faults.empty() || !cfg.restarts.empty()) && cfg.node != DemoNode::All)
    throw std::invalid_argument("faults and restarts are injected into a one-process run (between processes: vgrip relay)");
  for (const auto& r : cfg.restarts)
    if ((r.node != "tracker" && r.node != "planner") || !(r.t_s >= 0) || !(r.down_s >= 0))
      throw std::invalid_argument("restart '" + r.node + "': tracker or planner, at a time >= 0, down >= 0 s");
  lcm::LCM lcm(cfg.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at '" + cfg.lcm_url + "'");
  // With faults every node has a bus of its own (the planner's is `lcm`), joined by relays on simulation time.
  DemoBuses buses(lcm, cfg.faults);
  lcm::LCM& tbus = buses.tracker();
  SimNode sim(buses.sim(), sc);
  buses.join(sc.channels, cfg.seed * 7919u, [&sim] { return sim.time(); });
  // In one process all three nodes; with node = Sim the tracker and planner are other processes.
  DemoNodes live(tbus, lcm, demo_tracker_config(sc), demo_planner_config(cfg, taught, sc));
  live.planner_cfg.command_key = cfg.command_key;
  if (cfg.node == DemoNode::All) {
    live.start("tracker");
    live.start("planner");
  }
  const std::unique_ptr<nodes::PlannerNode>& planner = live.planner;
  std::vector<bool> killed(cfg.restarts.size(), false), restarted(cfg.restarts.size(), false);
  double planner_killed_t = -1;
  std::unique_ptr<msgs::LogRecorder> recorder;
  if (!cfg.record.empty()) recorder = std::make_unique<msgs::LogRecorder>(lcm, cfg.record, std::vector<std::string>{".*"});
  std::unique_ptr<nodes::LockstepGate> gate;
  if (cfg.node == DemoNode::Sim && cfg.lockstep) {
    gate = std::make_unique<nodes::LockstepGate>(lcm, sc.channels, nodes::cell_lockstep_peers(sc.channels), cfg.lockstep_timeout_s);
    say("lockstep: waiting for vgrip tracker and vgrip planner run, started with --lockstep ...");
    if (!gate->wait_for_peers(60, cfg.should_stop)) throw std::runtime_error("lockstep: the tracker or planner is not there");
  }
  using Phase = nodes::PlannerNode::Phase;
  const auto phase = [&] { return planner ? planner->phase() : Phase::Search; };
  const auto planner_message = [&] { return planner ? planner->last_message() : std::string("(planner in another process)"); };
  const ArmModel model(sc.world.geometry, sc.world.limits);

  // What the pictures need: the newest images and features.
  nodes::Health rec_health("demo");
  nodes::MessageClock rec_clock;
  stereo_image_t last_images;
  features_t last_features;
  bool have_images = false;
  nodes::Inbox<stereo_image_t> in_img(tbus, sc.channels.stereo(), rec_health, rec_clock, [&](const stereo_image_t& m) {
    last_images = m;
    have_images = true;
  });
  nodes::Inbox<features_t> in_feat(lcm, sc.channels.features(), rec_health, rec_clock,
                                   [&](const features_t& m) { last_features = m; });

  // Ground truth next to the run, at the arm status rate: the flange and every part, long format.
  std::unique_ptr<TruthLog> truth;
  if (write) truth = std::make_unique<TruthLog>(file("truth.csv"));
  OverviewVideo video;
  if (write && cfg.video && !video.open(file("overview.mp4"))) {
    rep.files.pop_back();
    say("warning: no video writer for mp4 here; overview.mp4 is not written");
  }

  std::map<int, PartOutcome> outcome;
  std::vector<double> t_pred, e_pred, t_grip, e_grip;
  struct Sample {
    double t;
    Transform X_RG, X_RW;
  };
  std::vector<Sample> approach;  // TCP and the tracked part's truth since tracking began
  std::size_t closes_seen = 0;
  int tracked = -1, pictured_parts = 0;
  std::set<int> pictured;
  const double t_end = cfg.parts * cfg.spawn_period_s + 12.0;
  const double belt_top = sc.world.belt.centre.z();
  Phase last_phase = phase();
  double last_report_t = 0;

  const auto done = [&] {
    if (sim.world().part_count() < cfg.parts) return false;
    for (int i = 0; i < cfg.parts; ++i) {
      const bool lifted = outcome.count(i) && outcome[i].grasped;
      const Vec3 p = sim.world().part_pose(i).translation();
      const bool gone = p.z() < belt_top - 0.1 || p.y() > sc.world.belt.centre.y() + 0.5 * sc.world.belt.length;
      if (!lifted && !gone) return false;
    }
    return sim.world().held_part() < 0 && phase() == Phase::Search;
  };

  say("running: " + std::to_string(cfg.parts) + " parts at " + std::to_string(cfg.belt_speed).substr(0, 4) + " m/s, method " +
      nodes::to_string(cfg.method) + (cfg.predict ? "" : ", predictor off"));
  const auto loop_start = Clock::now();
  while (sim.time() < t_end && !done() && !(cfg.should_stop && cfg.should_stop())) {
    if (gate) {
      step_in_lockstep(sim, *gate, cfg.should_stop);
    } else {
      sim.step();
      buses.pump();
    }
    const double t = sim.time();
    for (std::size_t i = 0; i < cfg.restarts.size(); ++i) {
      const ConveyorDemoConfig::Restart& r = cfg.restarts[i];
      if (!killed[i] && t >= r.t_s) {
        killed[i] = true;
        live.kill(r.node);
        if (r.node == "planner") planner_killed_t = t;
        say("  t = " + std::to_string(t).substr(0, 6) + " s  " + r.node + " killed (" + std::to_string(r.down_s).substr(0, 4) + " s down)");
      }
      if (killed[i] && !restarted[i] && t >= r.t_s + r.down_s) {
        restarted[i] = true;
        live.start(r.node);
        say("  t = " + std::to_string(t).substr(0, 6) + " s  " + r.node + " started again");
      }
    }
    if (planner_killed_t >= 0 && sim.controller().status().mode == ArmMode::Hold && !sim.controller().status().moving) {
      rep.planner_kill_to_rest_s.push_back(t - planner_killed_t);
      planner_killed_t = -1;
    }
    if (cfg.realtime)  // other processes keep pace with the clock, not with this loop
      std::this_thread::sleep_until(loop_start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t)));
    const Phase ph = phase();
    const bool following = ph == Phase::Track || ph == Phase::Grip;
    const std::optional<Transform> pred = planner ? planner->predicted_X_RW(t) : std::nullopt;
    if (following && pred) {
      if (last_phase != ph && ph == Phase::Track && tracked < 0) approach.clear();
      tracked = sim.world().nearest_part(pred->translation());
      approach.push_back({t, sim.world().X_RF() * sc.world.X_FG, sim.world().part_pose(tracked)});
      if (sim.steps() % 10 == 0) {
        t_pred.push_back(t);
        e_pred.push_back(pos_err_mm(*pred, sim.world().part_pose(tracked)));
      }
      // The first camera frames of each part, with what the tracker and the predictor made of them.
      if (write && cfg.pictures && have_images && tracked >= 0 && !pictured.count(tracked) &&
          last_features.images_seq == last_images.seq && last_features.has_pose && pictured_parts < 3) {
        pictured.insert(tracked);
        ++pictured_parts;
        write_tracked_views(file("views_part" + std::to_string(tracked) + ".png"), sc, kPartSize, last_images, last_features,
                            planner->predicted_X_RW(last_images.utime * 1e-6 + 1.0 / sc.camera_hz));
      }
    }
    if (ph != last_phase) {
      char b[200];
      std::snprintf(b, sizeof b, "  t = %.2f s  %s -> %s: %s", t, nodes::to_string(last_phase), nodes::to_string(ph),
                    planner_message().c_str());
      say(b);
    }
    last_phase = ph;
    // Grasps: each closing of the jaws scored, and the approach before it against the same grip pose.
    while (sim.gripper_closes().size() > closes_seen) {
      const GripperClose& c = sim.gripper_closes()[closes_seen++];
      if (c.part < 0) continue;
      double best_turn = 0;
      const bool lifted = outcome[c.part].grasped;
      outcome[c.part] = score_close(c, taught, X_WGa_true, best_turn);
      outcome[c.part].grasped = lifted;
      if (!c.held) say("part " + std::to_string(c.part + 1) + ": the jaws closed on nothing");
      for (const Sample& a : approach) {
        t_grip.push_back(a.t);
        e_grip.push_back(pos_err_mm(a.X_RG, a.X_RW * make_transform(rotation_exp(Vec3(0, 0, best_turn)), Vec3::Zero()) * X_WGa_true));
      }
      approach.clear();
      tracked = -1;
    }
    for (auto& [k, o] : outcome)
      if (!o.grasped && sim.world().held_part() == k && sim.world().part_pose(k).translation().z() > belt_top + 0.08) {
        o.grasped = true;
        char b[200];
        std::snprintf(b, sizeof b, "part %d/%d: gripped at t = %.1f s, error %.2f mm %.2f deg (%.0f ms blind)", k + 1,
                      cfg.parts, o.t_grasp_s, o.grasp_error_mm, o.grasp_error_deg, o.blind_s * 1e3);
        say(b);
      }
    if (t - last_report_t >= 5.0) {
      last_report_t = t;
      const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
      char b[200];
      std::snprintf(b, sizeof b, "t = %.0f s (%.2fx real time), planner %s: %s", t, t / wall, nodes::to_string(phase()),
                    planner_message().c_str());
      say(b);
    }
    if (sim.steps() % 4 == 0) {
      const std::vector<GripperContact> touch = sim.world().gripper_contacts();
      if (truth) truth->write(sim.world(), touch);
      if (!touch.empty()) {
        if (rep.collision_samples == 0) {
          rep.first_collision = "t = " + std::to_string(t).substr(0, 6) + " s: the gripper touches " + touch.front().with + " (" +
                                std::to_string(touch.front().depth_m * 1e3).substr(0, 5) + " mm deep)";
          say("COLLISION " + rep.first_collision);
        }
        ++rep.collision_samples;
      }
    }
    if (video.due(t)) {
      int grasped = 0;
      for (auto& [k, o] : outcome) grasped += o.grasped;
      char b[160];
      std::snprintf(b, sizeof b, "t %.1f s  belt %.2f m/s  %s  gripped %d/%d", t, cfg.belt_speed, nodes::to_string(phase()), grasped,
                    cfg.parts);
      video.frame(t, sim.world(), sc, model, kPartSize, following && pred ? planner.get() : nullptr, b);
    }
  }
  video.close();

  rep.sim_time_s = sim.time();
  rep.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  rep.realtime_factor = rep.sim_time_s / rep.wall_s;
  rep.parts = cfg.parts;
  std::vector<double> emm, edeg, eall;
  for (int i = 0; i < cfg.parts; ++i) {
    PartOutcome o = outcome.count(i) ? outcome[i] : PartOutcome{};
    o.part = i;
    if (o.grasp_error_mm >= 0) eall.push_back(o.grasp_error_mm);
    if (o.grasped) {
      ++rep.grasped;
      emm.push_back(o.grasp_error_mm);
      edeg.push_back(o.grasp_error_deg);
    } else {
      say("part " + std::to_string(i + 1) + "/" + std::to_string(cfg.parts) + ": not gripped");
    }
    rep.outcomes.push_back(o);
  }
  rep.success_rate = cfg.parts > 0 ? static_cast<double>(rep.grasped) / cfg.parts : 0;
  rep.grasp_error_mm = Stats::of(emm);
  rep.grasp_error_deg = Stats::of(edeg);
  rep.close_error_mm = Stats::of(eall);
  rep.predictor_error_mm = Stats::of(e_pred);
  live.kill("tracker");
  live.kill("planner");
  rep.latency_ms = Stats::of(live.latencies);
  rep.refused = live.refused;
  rep.watchdog_holds = live.holds;
  rep.resent_commands = live.resent;
  rep.rejected_messages = sim.health().rejected_count() + live.rejected;
  rep.relay_summary = buses.summary();
  if (write && cfg.pictures && cfg.node == DemoNode::All) {
    draw::plot(file("grip_error.png"), "gripper TCP to the part's true grip pose Ga, from tracking to closing", "t [s]",
               "error [mm]", {{"|p_G - p_Ga| (truth)", cv::Scalar(200, 80, 0), t_grip, e_grip}});
    draw::plot(file("predictor_error.png"), "predictor: part position predicted for now vs truth", "t [s]", "error [mm]",
               {{cfg.predict ? "predicted (Kalman, SE(3))" : "newest measurement (predictor off)", cv::Scalar(0, 0, 200), t_pred,
                 e_pred, true}},
               std::min(20.0, 1.2 * Stats::of(e_pred).max + 0.1));
  }
  if (write) {
    rep.files.push_back("report.json");
    std::ofstream(fs::path(cfg.out) / "report.json") << rep.to_json() << "\n";
  }
  return rep;
}

}  // namespace vgrip::sim
