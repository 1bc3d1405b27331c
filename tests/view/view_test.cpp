// The viewer's scene, log player, preset projection and server: against the arm model's forward kinematics,
// OpenCV's projection, a scene rebuilt by seeking vs one played there, and a real WebSocket client.
#define ASIO_STANDALONE
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <random>
#include <thread>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include "support/sample_messages.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/cell.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/view/log_player.hpp"
#include "vgrip/view/plot_history.hpp"
#include "vgrip/view/server.hpp"

using namespace vgrip;
using Catch::Matchers::WithinAbs;
namespace fs = std::filesystem;

namespace {

const msgs::Channels kCh;

template <class T>
std::vector<std::uint8_t> sealed(const msgs::BusAuth& auth, const std::string& channel, const T& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return auth.seal(channel, std::move(b));
}

view::CellView demo_like_cell() {
  view::CellView c;
  PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.intr = {600, 600, 0, 320, 240};
  Transform X_FC1 = Transform::Identity();
  X_FC1.translation() = Vec3(0.1, 0.0, 0.05);
  c.cameras.push_back({cam, X_FC1});
  c.X_FG.translation() = Vec3(0, 0, 0.2);
  return c;
}

arm_status_t arm_at(const Joints& q, std::int64_t utime, std::int64_t seq, bool holding = false) {
  arm_status_t m = samples::arm_status();
  m.utime = utime;
  m.seq = seq;
  for (int i = 0; i < 6; ++i) m.q[i] = q[i], m.qd[i] = 0;
  msgs::to_lcm(ArmModel().forward(q), m.X_RF);
  m.holding_part = holding;
  return m;
}

nlohmann::json without_viewer(const std::string& frame) {
  nlohmann::json j = nlohmann::json::parse(frame);
  j.erase("viewer");
  return j;
}

}  // namespace

TEST_CASE("view: the arm is drawn where the arm model's forward kinematics puts its joints", "[view]") {
  const msgs::BusAuth auth({msgs::CellKey::random()});
  const view::CellView cell = demo_like_cell();
  view::Scene s(cell, auth, kCh);
  CHECK_FALSE(s.has_arm());
  CHECK(s.arm_points().empty());
  const Joints q = (Joints() << 0.3, -1.2, 1.4, 0.5, -0.7, 1.1).finished();
  const auto b = sealed(auth, kCh.arm_status(), arm_at(q, 1000, 1));
  REQUIRE(s.take(kCh.arm_status(), b.data(), static_cast<int>(b.size()), 1000));
  const std::vector<Vec3> p = s.arm_points();
  REQUIRE(p.size() == 9);
  const ArmModel model;
  const std::array<Transform, 7> f = model.link_frames(q);
  CHECK(p[0].norm() == 0.0);
  for (int i = 0; i < 7; ++i) CHECK((p[i + 1] - f[i].translation()).norm() < 1e-12);
  CHECK((p[7] - model.forward(q).translation()).norm() < 1e-12);
  CHECK((p[8] - (model.forward(q) * cell.X_FG).translation()).norm() < 1e-12);
  const nlohmann::json j = nlohmann::json::parse(s.frame_json(1.5));
  CHECK(j["type"] == "scene");
  CHECK(j["t"].get<double>() == 1.5);
  CHECK(j["arm"]["points"].size() == 9);
  CHECK(j["cameras"].size() == 1);
}

TEST_CASE("view: the tracked part is put in R through the exposure's flange and camera 1's hand-eye frame", "[view]") {
  const msgs::BusAuth auth({msgs::CellKey::random()});
  const view::CellView cell = demo_like_cell();
  view::Scene s(cell, auth, kCh);
  features_t f = samples::features(4);
  Transform X_RF = Transform::Identity(), X_C1W = Transform::Identity();
  X_RF.linear() = rotation_from_euler_zyx({0.3, 0.2, -0.1});
  X_RF.translation() = Vec3(1.2, 0.1, 1.0);
  X_C1W.linear() = rotation_from_euler_zyx({-0.5, 0.1, 0.2});
  X_C1W.translation() = Vec3(0.02, -0.03, 0.6);
  msgs::to_lcm(X_RF, f.X_RF);
  msgs::to_lcm(X_C1W, f.X_C1W);
  f.has_pose = true;
  f.status = features_t::STATUS_OK;
  for (int i = 0; i < 36; ++i) f.cov_X_C1W[i] = (i % 7 == 0) ? 1e-6 : 0.0;
  const auto b = sealed(auth, kCh.features(), f);
  REQUIRE(s.take(kCh.features(), b.data(), static_cast<int>(b.size()), 5));
  REQUIRE(s.tracked_X_RW());
  CHECK((s.tracked_X_RW()->matrix() - (X_RF * cell.cameras[0].X_FC * X_C1W).matrix()).norm() < 1e-12);
  // 3 sigma of an isotropic 1 mm position: axes 3 mm long.
  const nlohmann::json j = nlohmann::json::parse(s.frame_json(0));
  for (const auto& a : j["tracked"]["sigma3_axes"]) CHECK_THAT(Vec3(a[0], a[1], a[2]).norm(), WithinAbs(3e-3, 1e-9));
}

TEST_CASE("view: the planner's cell_t replaces the files' description while the scene holds one, and is forgotten like any message",
          "[view]") {
  const msgs::BusAuth auth({msgs::CellKey::random()});
  const view::CellView files = demo_like_cell();
  view::Scene s(files, auth, kCh);
  CHECK_FALSE(s.cell_from_bus());
  const std::int64_t r0 = s.cell_revision();
  view::CellView bus = files;
  bus.arm.d1 = 1.0;                                      // a taller arm
  bus.cameras[0].X_FC.translation() = Vec3(-0.1, 0.02, 0.07);  // camera 1 elsewhere
  bus.belt = view::BeltView{Vec3(1.1, 0.4, 0.45), Vec3::UnitY(), 3, 0.5};
  const auto c = sealed(auth, kCh.cell(), msgs::to_lcm(bus, 5, 1));
  REQUIRE(s.take(kCh.cell(), c.data(), static_cast<int>(c.size()), 5000000));
  CHECK(s.cell_from_bus());
  CHECK(s.cell() == bus);
  CHECK(s.cell_revision() == r0 + 1);
  REQUIRE(s.take(kCh.cell(), c.data(), static_cast<int>(c.size()), 5500000));  // the same again: no change
  CHECK(s.cell_revision() == r0 + 1);
  // The arm and the tracked part are drawn with the bus's arm and camera 1.
  const Joints q = ArmModel::home();
  const auto a = sealed(auth, kCh.arm_status(), arm_at(q, 10, 1));
  REQUIRE(s.take(kCh.arm_status(), a.data(), static_cast<int>(a.size()), 5600000));
  CHECK((s.arm_points()[7] - ArmModel(bus.arm).forward(q).translation()).norm() < 1e-12);
  features_t f = samples::features(4);
  const Transform X_RF = ArmModel().forward(q);
  msgs::to_lcm(X_RF, f.X_RF);
  f.has_pose = true;
  f.status = features_t::STATUS_OK;
  const auto fb = sealed(auth, kCh.features(), f);
  REQUIRE(s.take(kCh.features(), fb.data(), static_cast<int>(fb.size()), 5600000));
  REQUIRE(s.tracked_X_RW());
  CHECK((s.tracked_X_RW()->translation() - (X_RF * bus.cameras[0].X_FC * msgs::from_lcm(f.X_C1W, "")).translation()).norm() < 1e-12);
  CHECK(nlohmann::json::parse(view::cell_json(s.cell())).contains("belt"));
  s.forget_before(5400000);  // the cell_t taken at 5.5 s stays
  CHECK(s.cell_from_bus());
  s.forget_before(6000000);
  CHECK_FALSE(s.cell_from_bus());
  CHECK(s.cell() == files);
  CHECK(s.cell_revision() == r0 + 2);
  // A forged description is refused and changes nothing.
  const auto forged = sealed(msgs::BusAuth({msgs::CellKey::random()}), kCh.cell(), msgs::to_lcm(bus, 5, 1));
  CHECK_FALSE(s.take(kCh.cell(), forged.data(), static_cast<int>(forged.size()), 7000000));
  CHECK(s.cell() == files);
}

TEST_CASE("view: closings of the jaws are scored against the taught grip on the true part, and the tracker, the predictor and the "
          "commands against the truth at their own times",
          "[view]") {
  const msgs::BusAuth auth({msgs::CellKey::random()});
  view::CellView cell = demo_like_cell();
  const Transform X_WGa = make_transform(rotation_exp(Vec3(0, 0, 0.1)), Vec3(0.01, 0.0, 0.03));
  cell.X_WGb = X_WGa;
  cell.X_WGa = X_WGa;
  cell.symmetry = 2;
  const Joints q = (Joints() << 0.2, -1.0, 1.3, 0.1, -0.6, 0.4).finished();
  const Transform X_RG = ArmModel().forward(q) * cell.X_FG;
  // The part, turned by half a turn (the grip's twin), slides at 0.5 m/s; at the closing (1.004 s, between
  // two truths) the TCP is 0.4, -0.3, 0.2 mm and 0.3 deg off the twin's after-grip.
  const Transform offset = make_transform(rotation_exp(Vec3(0.3, -0.2, 0.1).normalized() * (0.3 * M_PI / 180)), Vec3(0.4e-3, -0.3e-3, 0.2e-3));
  const std::int64_t u_close = 1004000;
  const Vec3 v(0, 0.5, 0);
  const Transform X_RW_close = X_RG * offset.inverse() * X_WGa.inverse() * make_transform(rotation_exp(Vec3(0, 0, M_PI)), Vec3::Zero()).inverse();
  const auto X_RW_at = [&](std::int64_t u) { return Eigen::Translation3d(v * 1e-6 * static_cast<double>(u - u_close)) * X_RW_close; };
  const auto truth_at = [&](std::int64_t u) {
    sim_truth_t t = samples::sim_truth();
    t.utime = u;
    t.part_ids = {3, 7};
    t.X_RW.assign(2, std::vector<double>(16));
    msgs::to_lcm(make_transform(Mat3::Identity(), Vec3(2.0, -1.0, 0.4)), t.X_RW[0].data());  // another part, far off
    msgs::to_lcm(X_RW_at(u), t.X_RW[1].data());
    t.num_parts = 2;
    return sealed(auth, kCh.sim_truth(), t);
  };
  view::Scene s(cell, auth, kCh);
  // Arm samples every 4 ms, truths every 33.333 ms; each truth arrives 20 ms after its exposure (the render).
  std::int64_t next_truth = 0;
  for (std::int64_t u = 0; u <= 1300000; u += 4000) {
    while (next_truth + 20000 <= u) {
      const auto t = truth_at(next_truth);
      REQUIRE(s.take(kCh.sim_truth(), t.data(), static_cast<int>(t.size()), next_truth + 20000));
      next_truth += 33333;
    }
    arm_status_t m = arm_at(q, u, u / 4000, u >= u_close + 8000);
    m.gripper_closed = u >= u_close;
    const auto b = sealed(auth, kCh.arm_status(), m);
    REQUIRE(s.take(kCh.arm_status(), b.data(), static_cast<int>(b.size()), u));
    if (u == 1200000) {
      // The tracker's pose of an exposure on a truth (0.7 mm off), the predictor's of now (1.5 mm off), a
      // command 41 ms after its exposure.
      const std::int64_t u_f = 33333 * 35;
      features_t f = samples::features(4);
      f.utime = u_f;
      const Transform X_RF = ArmModel().forward(q);
      msgs::to_lcm(X_RF, f.X_RF);
      msgs::to_lcm((X_RF * cell.cameras[0].X_FC).inverse() * Eigen::Translation3d(0, 0, 0.7e-3) * X_RW_at(u_f), f.X_C1W);
      const auto fb = sealed(auth, kCh.features(), f);
      REQUIRE(s.take(kCh.features(), fb.data(), static_cast<int>(fb.size()), u));
      grip_status_t g = samples::grip_status();
      g.utime = u;
      g.phase = grip_status_t::PHASE_GRIP;
      msgs::to_lcm(Eigen::Translation3d(1.5e-3, 0, 0) * X_RW_at(u), g.X_RW_pred);
      g.path_p_R = {{1.0, 0.1, 0.2}, {1.0, 0.15, 0.2}, {1.0, 0.2, 0.2}};
      g.num_path = 3;
      const auto gb = sealed(auth, kCh.grip_status(), g);
      REQUIRE(s.take(kCh.grip_status(), gb.data(), static_cast<int>(gb.size()), u));
      // The first command of a measurement gives its latency; the next ones from it (older by then) do not.
      for (int k = 0; k < 3; ++k) {
        arm_command_t c = samples::arm_command();
        c.utime = u + 4000 * k;
        c.seq = k;
        c.features_seq = 90;
        c.features_utime = u - 41000;
        const auto cb = sealed(auth, kCh.arm_command(), c);
        REQUIRE(s.take(kCh.arm_command(), cb.data(), static_cast<int>(cb.size()), u));
      }
    }
  }
  REQUIRE(s.grasps().size() == 1);
  const view::GraspScore& g = s.grasps()[0];
  CHECK(g.part == 7);
  CHECK(g.held);
  CHECK(g.utime == u_close);
  CHECK_THAT(g.error_mm, WithinAbs(offset.translation().norm() * 1e3, 1e-6));
  CHECK_THAT(g.error_deg, WithinAbs(0.3, 1e-6));
  const nlohmann::json j = nlohmann::json::parse(s.frame_json(1.3));
  REQUIRE(j["grasps"].size() == 1);
  CHECK(j["grasps"][0]["part"] == 7);
  CHECK_THAT(j["grasps"][0]["mm"].get<double>(), WithinAbs(g.error_mm, 1e-9));
  CHECK_THAT(j["tracked"]["truth_error_mm"].get<double>(), WithinAbs(0.7, 1e-6));
  CHECK_THAT(j["grip"]["truth_error_mm"].get<double>(), WithinAbs(1.5, 1e-6));
  CHECK(j["grip"]["path"].size() == 3);
  CHECK_THAT(j["grip"]["path"][2][1].get<double>(), WithinAbs(0.2, 1e-12));
  CHECK_THAT(j["command"]["latency_ms"].get<double>(), WithinAbs(41.0, 1e-9));
  CHECK(j["command"]["latency_features_seq"] == 90);
  CHECK_THAT(j["command"]["features_age_ms"].get<double>(), WithinAbs(49.0, 1e-9));
  // The scores stay while the messages are forgotten; a seek's clear() forgets them too.
  s.forget_before(5000000);
  CHECK(s.grasps().size() == 1);
  CHECK_FALSE(nlohmann::json::parse(s.frame_json(5)).contains("command"));
  s.clear();
  CHECK(s.grasps().empty());

  // Without the truth a closing is counted, its error unknown (once 0.5 s of arm time have passed).
  view::Scene blind(cell, auth, kCh);
  for (std::int64_t u = 0; u <= 1600000; u += 4000) {
    arm_status_t m = arm_at(q, u, u / 4000);
    m.gripper_closed = u >= u_close;
    const auto b = sealed(auth, kCh.arm_status(), m);
    REQUIRE(blind.take(kCh.arm_status(), b.data(), static_cast<int>(b.size()), u));
  }
  REQUIRE(blind.grasps().size() == 1);
  CHECK(blind.grasps()[0].part == -1);
  CHECK(blind.grasps()[0].error_mm < 0);
  CHECK_FALSE(blind.grasps()[0].held);
  CHECK_FALSE(nlohmann::json::parse(blind.frame_json(2))["grasps"][0].contains("mm"));

  // A log's grasps, scored once: shown up to the newest message taken, however the play head got there.
  view::Scene played(cell, auth, kCh);
  std::vector<view::GraspScore> history(2);
  history[0].stamp = 1000000, history[0].error_mm = 0.2;
  history[1].stamp = 3000000, history[1].error_mm = 0.3;
  played.set_grasp_history(history);
  const auto at = [&](std::int64_t stamp) {
    const auto b = sealed(auth, kCh.arm_status(), arm_at(q, stamp, stamp));
    REQUIRE(played.take(kCh.arm_status(), b.data(), static_cast<int>(b.size()), stamp));
    return nlohmann::json::parse(played.frame_json(0))["grasps"].size();
  };
  CHECK(at(2000000) == 1);
  CHECK(at(3500000) == 2);
  played.clear();
  CHECK(at(2500000) == 1);  // seeked back
}

TEST_CASE("view: a log's plot history keeps the last sample of each 0.1 s, a latency once per measurement, and gives the "
          "window before the play head",
          "[view]") {
  view::PlotHistory h;
  view::PlotSample a;
  a.tracked_mm = 0.3;
  a.target_mm = 5;
  a.latency_ms = 12;
  a.latency_features_seq = 7;
  h.add(0.02, a);
  a.tracked_mm = 0.4;  // the same bucket: the last wins
  h.add(0.07, a);
  view::PlotSample b;  // nothing known, then the predictor only (the same measurement's latency again: not kept)
  h.add(0.15, b);
  b.predicted_mm = 1.5;
  b.latency_ms = 15;
  b.latency_features_seq = 7;
  h.add(40.05, b);
  CHECK(h.buckets() == 401);
  h.add(0.5, a);  // older than what is kept: ignored
  CHECK(h.buckets() == 401);
  const nlohmann::json all = nlohmann::json::parse(h.json(40.05, 60));
  CHECK(all["type"] == "history");
  REQUIRE(all["tracked"].size() == 1);
  CHECK_THAT(all["tracked"][0][0].get<double>(), WithinAbs(0.1, 1e-12));  // at the bucket's end
  CHECK_THAT(all["tracked"][0][1].get<double>(), WithinAbs(0.4, 1e-6));
  CHECK(all["target"].size() == 1);
  CHECK(all["latency"].size() == 1);
  REQUIRE(all["predicted"].size() == 1);
  CHECK_THAT(all["predicted"][0][0].get<double>(), WithinAbs(40.1, 1e-9));
  const nlohmann::json late = nlohmann::json::parse(h.json(40.05, 30));  // the last 30 s only
  CHECK(late["tracked"].empty());
  CHECK(late["predicted"].size() == 1);
  const nlohmann::json early = nlohmann::json::parse(h.json(0.05, 30));  // nothing after the play head
  CHECK(early["tracked"].size() == 1);
  CHECK(early["predicted"].empty());
}

TEST_CASE("view: the cameras' pictures: the first pair of each 0.1 s, shrunk by a box filter, at most 10 a second", "[view]") {
  const msgs::BusAuth auth({msgs::CellKey::random()});
  view::Scene s(demo_like_cell(), auth, kCh);
  std::mt19937 rng(3);
  const auto pair = [&](std::int64_t utime, int w, int h) {
    stereo_image_t m = samples::stereo();
    m.utime = utime;
    for (image_t* im : {&m.c1, &m.c2}) {
      im->width = w, im->height = h, im->stride = w, im->size = w * h;
      im->data.resize(static_cast<std::size_t>(w) * h);
      for (auto& b : im->data) b = static_cast<std::uint8_t>(rng());
      im->utime = utime;
    }
    return m;
  };
  const stereo_image_t a = pair(100, 640, 480), b = pair(200, 640, 480), c = pair(300, 640, 480);
  const auto ea = sealed(auth, kCh.stereo(), a), eb = sealed(auth, kCh.stereo(), b), ec = sealed(auth, kCh.stereo(), c);
  const std::int64_t r0 = s.picture_revision();
  REQUIRE(s.take(kCh.stereo(), ea.data(), static_cast<int>(ea.size()), 1000000));
  CHECK_FALSE(s.take(kCh.stereo(), eb.data(), static_cast<int>(eb.size()), 1050000));  // the same 0.1 s
  CHECK(s.picture_revision() == r0 + 1);
  std::vector<std::string> p = s.pictures_json();
  REQUIRE(p.size() == 2);
  nlohmann::json j = nlohmann::json::parse(p[1]);
  CHECK(j["camera"] == 1);
  CHECK(j["width"] == 160);
  CHECK(j["height"] == 120);
  CHECK(j["utime"] == 100);
  // Decode the base64 and compare one shrunk pixel with the 4x4 mean of camera 2's image.
  const std::string b64 = j["gray_b64"];
  std::vector<int> bytes;
  const std::string k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  for (std::size_t i = 0; i + 3 < b64.size(); i += 4) {
    std::uint32_t v = 0;
    int pad = 0;
    for (int q = 0; q < 4; ++q) {
      const char ch = b64[i + q];
      v = (v << 6) | (ch == '=' ? (++pad, 0u) : static_cast<std::uint32_t>(k.find(ch)));
    }
    for (int q = 0; q < 3 - pad; ++q) bytes.push_back((v >> (16 - 8 * q)) & 255);
  }
  REQUIRE(bytes.size() == 160u * 120u);
  for (const auto& [x, y] : {std::pair{0, 0}, std::pair{17, 93}, std::pair{159, 119}}) {
    int sum = 0;
    for (int dy = 0; dy < 4; ++dy)
      for (int dx = 0; dx < 4; ++dx) sum += a.c2.data[static_cast<std::size_t>(y * 4 + dy) * 640 + x * 4 + dx];
    CHECK(bytes[static_cast<std::size_t>(y) * 160 + x] == sum / 16);
  }
  REQUIRE(s.take(kCh.stereo(), ec.data(), static_cast<int>(ec.size()), 1100000));  // the next 0.1 s
  CHECK(nlohmann::json::parse(s.pictures_json()[0])["utime"] == 300);
  s.forget_before(1200000);
  CHECK(s.pictures_json().empty());
}

TEST_CASE("view: messages that are unsigned, forged, malformed or on other channels are refused and counted", "[view]") {
  const msgs::BusAuth auth({msgs::CellKey::random()}), other({msgs::CellKey::random()});
  view::Scene s(demo_like_cell(), auth, kCh);
  const Joints q = ArmModel::home();
  const auto good = sealed(auth, kCh.arm_status(), arm_at(q, 10, 1));
  const auto forged = sealed(other, kCh.arm_status(), arm_at(q, 10, 1));
  const auto unsigned_ = sealed(msgs::BusAuth::insecure(), kCh.arm_status(), arm_at(q, 10, 1));
  CHECK_FALSE(s.take(kCh.arm_status(), forged.data(), static_cast<int>(forged.size()), 1));
  CHECK_FALSE(s.take(kCh.arm_status(), unsigned_.data(), static_cast<int>(unsigned_.size()), 1));
  // A seal that verifies on another channel is refused on this one.
  CHECK_FALSE(s.take(kCh.grip_status(), good.data(), static_cast<int>(good.size()), 1));
  std::mt19937 rng(7);
  std::vector<std::uint8_t> junk(300);
  for (auto& x : junk) x = static_cast<std::uint8_t>(rng());
  CHECK_FALSE(s.take(kCh.features(), junk.data(), static_cast<int>(junk.size()), 1));
  CHECK_FALSE(s.take(kCh.health(), nullptr, 0, 1));
  arm_status_t nan = arm_at(q, 10, 1);
  nan.q[2] = std::nan("");
  const auto bad = sealed(auth, kCh.arm_status(), nan);
  CHECK_FALSE(s.take(kCh.arm_status(), bad.data(), static_cast<int>(bad.size()), 1));
  CHECK_FALSE(s.take(kCh.stereo(), good.data(), static_cast<int>(good.size()), 1));  // another type's bytes
  CHECK_FALSE(s.has_arm());
  std::int64_t refused = 0;
  for (const auto& [why, n] : s.refused()) refused += n;
  CHECK(refused == 7);
  CHECK(s.taken() == 0);
  REQUIRE(s.take(kCh.arm_status(), good.data(), static_cast<int>(good.size()), 1));
  CHECK(s.has_arm());
}

TEST_CASE("view: the page's projection of a preset agrees with OpenCV's pinhole projection", "[view]") {
  const view::CellView cell = demo_like_cell();
  const std::vector<view::ViewPreset> presets = view::view_presets(cell);
  REQUIRE(presets.size() == 3);
  CHECK(presets[0].name == "overview");
  const int W = 940, H = 676;
  for (const view::ViewPreset& v : {presets[0], view::ViewPreset{"tilted", Vec3(-1, 2, 3), Vec3(0.5, 0.2, 0.4), Vec3(0.2, 0, 1).normalized(), 60}}) {
    // OpenCV's camera: z forward, y down; its x, y, z in R are the page camera's x, -y, -z.
    const Vec3 z = (v.at - v.eye).normalized(), x = z.cross(v.up).normalized(), y = z.cross(x);
    Eigen::Matrix3d R_CR;
    R_CR.row(0) = x;
    R_CR.row(1) = y;
    R_CR.row(2) = z;
    const Vec3 t = -R_CR * v.eye;
    cv::Mat rvec, R(3, 3, CV_64F), tvec = (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R.at<double>(r, c) = R_CR(r, c);
    cv::Rodrigues(R, rvec);
    const double f = 0.5 * H / std::tan(0.5 * v.fov_y_deg * M_PI / 180);
    const cv::Mat K = (cv::Mat_<double>(3, 3) << f, 0, 0.5 * W, 0, f, 0.5 * H, 0, 0, 1);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    std::vector<cv::Point3d> pts;
    for (int i = 0; i < 50; ++i) pts.emplace_back(v.at.x() + u(rng), v.at.y() + u(rng), v.at.z() + u(rng));
    std::vector<cv::Point2d> px;
    cv::projectPoints(pts, rvec, tvec, K, cv::noArray(), px);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const auto p = view::project_preset(v, W, H, Vec3(pts[i].x, pts[i].y, pts[i].z));
      REQUIRE(p);
      CHECK_THAT(p->x(), WithinAbs(px[i].x, 1e-6));
      CHECK_THAT(p->y(), WithinAbs(px[i].y, 1e-6));
    }
    CHECK_FALSE(view::project_preset(v, W, H, v.eye + (v.eye - v.at)));  // behind the eye
  }
}

TEST_CASE("view: a log's scene at a time is the same seeked to, played to, or seeked back to", "[view]") {
  const fs::path dir = fs::temp_directory_path() / ("vgrip_view_log_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "run.lcm").string();
  const msgs::BusAuth auth({msgs::CellKey::random()});
  {
    lcm::LogFile log(path, "w");
    REQUIRE(log.good());
    const std::int64_t t0 = 1700000000000000;
    std::int64_t seq = 0;
    const auto put = [&](const std::string& ch, std::int64_t t, const std::vector<std::uint8_t>& b) {
      lcm::LogEvent ev;
      ev.eventnum = seq++;
      ev.timestamp = t;
      ev.channel = ch;
      ev.datalen = static_cast<int32_t>(b.size());
      ev.data = const_cast<std::uint8_t*>(b.data());
      REQUIRE(log.writeEvent(&ev) == 0);
    };
    for (int k = 0; k < 2500; ++k) {  // 10 s at 250 Hz
      const std::int64_t t = t0 + k * 4000;
      Joints q = ArmModel::home();
      q[0] = 0.1 * std::sin(0.001 * k);
      q[4] = 0.2 * std::cos(0.002 * k);
      put(kCh.arm_status(), t, sealed(auth, kCh.arm_status(), arm_at(q, t, k, k > 1000 && k < 1500)));
      if (k % 25 == 0) {
        grip_status_t g = samples::grip_status();
        g.utime = t;
        g.seq = k;
        g.pos_err_m = 1e-4 * k;
        put(kCh.grip_status(), t, sealed(auth, kCh.grip_status(), g));
      }
      // Health from one node for the first 5 s only: later frames must not show it, however reached.
      if (k % 250 == 0 && k < 1250) {
        health_t h = samples::health();
        h.utime = t;
        h.seq = k;
        h.received = k;
        put(kCh.health(), t, sealed(auth, kCh.health(), h));
      }
    }
  }
  std::vector<double> progress;
  int arm_events = 0;
  view::LogPlayer player(path, [&](double f) { progress.push_back(f); }, [](const std::string& c) { return c == kCh.arm_status(); },
                         [&](const view::LogEvent& e) { arm_events += e.data.empty() ? 0 : 1; });
  CHECK(arm_events == 2500);
  CHECK_FALSE(player.truncated());
  CHECK(player.events() == 2500 + 100 + 5);
  CHECK_THAT(player.duration_s(), WithinAbs(9.996, 1e-9));
  CHECK(player.index_entries() == 40);
  REQUIRE_FALSE(progress.empty());
  CHECK(progress.back() == 1.0);

  const view::CellView cell = demo_like_cell();
  for (const double T : {0.0, 1.234, 4.9, 6.5, 7.77, 9.996}) {
    view::Scene seeked(cell, auth, kCh), played(cell, auth, kCh);
    player.seek(T, seeked);
    const std::string a = seeked.frame_json(T);
    player.seek(0, played);
    for (double t = 0; t < T; t += 1.0 / 30) player.advance(t, played);
    player.advance(T, played);
    INFO("T = " << T);
    CHECK(without_viewer(played.frame_json(T)) == without_viewer(a));
    player.seek(9.9, played);
    player.advance(3.0, played);  // backwards: a seek
    player.advance(T, played);
    CHECK(without_viewer(played.frame_json(T)) == without_viewer(a));
    const nlohmann::json j = nlohmann::json::parse(a);
    CHECK(j.contains("arm"));
    CHECK(j["health"].empty() == (T >= 6.5));
    if (T > 0) CHECK(j["arm"]["holding"] == (T > 4.0 && T < 6.0));
  }
  fs::remove_all(dir);
}

TEST_CASE("view: a damaged or empty log is read to its last whole event, or refused", "[view]") {
  const fs::path dir = fs::temp_directory_path() / ("vgrip_view_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "cut.lcm").string();
  const msgs::BusAuth auth = msgs::BusAuth::insecure();
  {
    lcm::LogFile log(path, "w");
    for (int k = 0; k < 100; ++k) {
      const auto b = sealed(auth, kCh.arm_status(), arm_at(ArmModel::home(), 1000 + k * 4000, k));
      lcm::LogEvent ev{k, 1000 + k * 4000, kCh.arm_status(), static_cast<int32_t>(b.size()), const_cast<std::uint8_t*>(b.data())};
      log.writeEvent(&ev);
    }
  }
  fs::resize_file(path, fs::file_size(path) - 20);  // the last event cut short
  view::LogPlayer p(path);
  CHECK(p.truncated());
  CHECK(p.events() == 99);
  view::Scene s(demo_like_cell(), auth, kCh);
  p.seek(1e9, s);  // clamped to the end
  CHECK(s.has_arm());
  p.seek(std::nan(""), s);
  CHECK(p.position_s() >= 0);
  std::ofstream(dir / "junk.lcm") << "this is not an LCM log";
  CHECK_THROWS_AS(view::LogPlayer((dir / "junk.lcm").string()), std::runtime_error);
  CHECK_THROWS_AS(view::LogPlayer((dir / "missing.lcm").string()), std::runtime_error);
  fs::remove_all(dir);
}

TEST_CASE("view: only the viewer's own control messages are taken from a page", "[view]") {
  using Op = view::Control::Op;
  const auto c = [](const char* s) { return view::parse_control(s); };
  REQUIRE(c(R"({"type":"control","op":"play"})"));
  CHECK(c(R"({"type":"control","op":"pause"})")->op == Op::Pause);
  CHECK(c(R"({"type":"control","op":"seek","value":12.5})")->value == 12.5);
  CHECK(c(R"({"type":"control","op":"speed","value":4})")->op == Op::Speed);
  for (const char* bad : {"", "{}", "null", "[1,2]", "not json", R"({"type":"control"})", R"({"type":"control","op":"fly"})",
                          R"({"type":"control","op":"seek"})", R"({"type":"control","op":"seek","value":-1})",
                          R"({"type":"control","op":"speed","value":0})", R"({"type":"control","op":"speed","value":1000})",
                          R"({"type":"control","op":"seek","value":"3"})", R"({"type":"arm_command","op":"play"})",
                          R"({"type":"control","op":"play","value":1,"extra":2})"})
    CHECK_FALSE(c(bad));
  CHECK_FALSE(view::parse_control(std::string(300, ' ') + R"({"type":"control","op":"play"})"));
}

namespace {

using Client = websocketpp::client<websocketpp::config::asio_client>;

// A WebSocket page stand-in: counts text frames, remembers the first and the last.
struct Page {
  Client c;
  std::thread io;
  std::atomic<int> frames{0}, scenes{0};
  std::atomic<bool> open{false}, closed{false};
  std::mutex m;
  std::string first, last;
  websocketpp::connection_hdl hdl;
  explicit Page(int port) {
    c.clear_access_channels(websocketpp::log::alevel::all);
    c.clear_error_channels(websocketpp::log::elevel::all);
    c.init_asio();
    c.set_open_handler([this](websocketpp::connection_hdl) { open = true; });
    c.set_close_handler([this](websocketpp::connection_hdl) { closed = true; });
    c.set_fail_handler([this](websocketpp::connection_hdl) { closed = true; });
    c.set_message_handler([this](websocketpp::connection_hdl, Client::message_ptr msg) {
      std::lock_guard<std::mutex> l(m);
      if (frames++ == 0) first = msg->get_payload();
      if (msg->get_payload().find("\"scene\"") != std::string::npos) ++scenes;
      last = msg->get_payload();
    });
    websocketpp::lib::error_code ec;
    Client::connection_ptr con = c.get_connection("ws://127.0.0.1:" + std::to_string(port) + "/ws", ec);
    REQUIRE_FALSE(ec);
    hdl = con->get_handle();
    c.connect(con);
    io = std::thread([this] { c.run(); });
  }
  void send(const std::string& s, websocketpp::frame::opcode::value op = websocketpp::frame::opcode::text) {
    websocketpp::lib::error_code ec;
    c.send(hdl, s, op, ec);
  }
  ~Page() {
    websocketpp::lib::error_code ec;
    if (open && !closed) c.close(hdl, websocketpp::close::status::normal, "", ec);
    c.stop();
    io.join();
  }
};

template <class F>
bool eventually(F f, double s = 5) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(s);
  while (std::chrono::steady_clock::now() < until) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return f();
}

std::string http_get(int port, const std::string& path, const std::string& raw = "", int timeout_ms = 2000) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return "";
  }
  const std::string req = raw.empty() ? "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n" : raw;
  (void)!::send(fd, req.data(), req.size(), MSG_NOSIGNAL);
  timeval tv{timeout_ms / 1000, (timeout_ms % 1000) * 1000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::string out;
  char buf[65536];
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  return out;
}

}  // namespace

TEST_CASE("view: the server serves the page and three.js, sends the cell then frames, and takes only control messages", "[view]") {
  if (!fs::exists("/usr/share/javascript/three/build/three.min.js")) FAIL("libjs-three is not installed (scripts/install-deps.sh)");
  std::vector<view::Control> got;
  std::mutex gm;
  view::ServerConfig cfg;
  cfg.port = 0;
  cfg.max_connections = 3;
  view::ViewServer server(cfg, [&](const view::Control& c) {
    std::lock_guard<std::mutex> l(gm);
    got.push_back(c);
  });
  const int port = server.port();
  REQUIRE(port > 0);
  server.set_cell(R"({"type":"cell","n":1})");
  server.set_info(R"({"duration_s":3})");
  const std::string page = http_get(port, "/");
  CHECK(page.find("200 OK") != std::string::npos);
  CHECK(page.find("viewer.js") != std::string::npos);
  CHECK(http_get(port, "/three.min.js").find("REVISION") != std::string::npos);
  CHECK(http_get(port, "/OrbitControls.js").find("OrbitControls") != std::string::npos);
  CHECK(http_get(port, "/info.json").find("duration_s") != std::string::npos);
  CHECK(http_get(port, "/../../etc/passwd").find("404") != std::string::npos);
  CHECK(http_get(port, "/nothing").find("404") != std::string::npos);
  {
    Page p(port);
    REQUIRE(eventually([&] { return p.open.load(); }));
    REQUIRE(eventually([&] { return p.frames.load() == 1; }));
    {
      std::lock_guard<std::mutex> l(p.m);
      CHECK(p.first == R"({"type":"cell","n":1})");
    }
    for (int i = 0; i < 20; ++i) server.broadcast(R"({"type":"scene","i":)" + std::to_string(i) + "}");
    REQUIRE(eventually([&] { return p.scenes.load() == 20; }));
    p.send(R"({"type":"control","op":"seek","value":2.5})");
    p.send(R"({"type":"arm_command","mode":"PTP"})");
    p.send(std::string("\x00\x01\xff\xfe", 4), websocketpp::frame::opcode::binary);
    p.send("garbage");
    REQUIRE(eventually([&] { return server.stats().dropped == 3; }));
    std::lock_guard<std::mutex> l(gm);
    REQUIRE(got.size() == 1);
    CHECK(got[0].op == view::Control::Op::Seek);
    CHECK(got[0].value == 2.5);
  }
  REQUIRE(eventually([&] { return server.stats().open == 0; }));
  // The connection limit: a fourth page at once is refused, the others keep their frames.
  {
    std::vector<std::unique_ptr<Page>> pages;
    for (int i = 0; i < 4; ++i) {
      pages.push_back(std::make_unique<Page>(port));
      if (i < 3) REQUIRE(eventually([&] { return pages.back()->open.load(); }));
    }
    REQUIRE(eventually([&] { return pages[3]->closed.load(); }));
    CHECK_FALSE(pages[3]->open);
    CHECK(server.stats().refused >= 1);
    server.broadcast(R"({"type":"scene"})");
    for (int i = 0; i < 3; ++i) REQUIRE(eventually([&] { return pages[i]->scenes.load() == 1; }));
  }
  REQUIRE(eventually([&] { return server.stats().open == 0; }));
}

TEST_CASE("view: junk on the server's port (garbage, huge frames, a thousand connections) leaves it serving", "[view][scenario]") {
  view::ServerConfig cfg;
  cfg.port = 0;
  view::ViewServer server(cfg, {});
  const int port = server.port();
  std::mt19937 rng(5);
  std::string garbage(4096, '\0');
  for (char& ch : garbage) ch = static_cast<char>(rng());
  http_get(port, "", garbage, 300);
  http_get(port, "", "GET /ws HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\n\r\n", 300);
  http_get(port, "", std::string(1 << 20, 'A'), 300);
  {
    Page p(port);
    REQUIRE(eventually([&] { return p.open.load(); }));
    p.send(std::string(1 << 20, 'x'));  // over the 1 kB limit: that page is closed
    REQUIRE(eventually([&] { return p.closed.load(); }));
  }
  for (int i = 0; i < 1000; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 && i % 10 == 0) (void)!::send(fd, garbage.data(), 100, MSG_NOSIGNAL);
    ::close(fd);
  }
  for (int i = 0; i < 20; ++i) {  // WebSocket pages that open and go at once
    Page p(port);
    REQUIRE(eventually([&] { return p.open.load(); }));
  }
  REQUIRE(eventually([&] { return server.stats().open == 0; }, 10));
  CHECK(http_get(port, "/").find("200 OK") != std::string::npos);
  Page p(port);
  REQUIRE(eventually([&] { return p.open.load(); }));
  server.broadcast(R"({"type":"scene"})");
  CHECK(eventually([&] { return p.scenes.load() == 1; }));
}
