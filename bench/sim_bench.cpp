#include "vgrip/bench/sim_bench.hpp"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/robot/arm_controller.hpp"
#include "vgrip/sim/stereo_camera.hpp"

namespace vgrip::bench {

void run_sim_bench(const SimBenchOptions& opt) {
  using Clock = std::chrono::steady_clock;
  sim::WorldConfig wc;
  sim::World world(wc);
  const ArmModel model(wc.geometry, wc.limits);
  ArmController ctl(model, wc.X_FG, wc.dt);
  std::vector<BoxPartModel> models;
  for (int i = 0; i < opt.parts; ++i) models.push_back(BoxPartModel::with_tags(kCellPartSize, 6 * i));
  for (int i = 0; i < opt.parts; ++i)
    world.add_part({models[i].size, 1.0, 0.8},
                   Transform(Eigen::Translation3d(wc.belt.centre + Vec3(0.05 * (i % 3 - 1), -0.6 + 0.35 * i, 0.031))));
  const sim::StereoCamera cams(sim::StereoRigConfig::chapter());
  std::mt19937 rng(1);
  // The arm follows a point above the belt at belt speed, cameras looking down on the parts.
  Transform X_RG0 = Transform::Identity();
  X_RG0.linear() = rotation_from_euler_zyx({0, M_PI, 0});
  X_RG0.translation() = wc.belt.centre + Vec3(0, -0.6, 0.45);
  ArmCommand ptp;
  ptp.mode = ArmMode::Ptp;
  ptp.X_RG = X_RG0;
  if (!ctl.command(ptp, world.joint_positions())) {
    std::cerr << "bench sim: " << ctl.status().message << "\n";
    return;
  }
  const int steps = static_cast<int>(opt.seconds / wc.dt);
  const int render_every = static_cast<int>(std::lround(1.0 / (opt.camera_hz * wc.dt)));
  double physics_s = 0, render_s = 0;
  int renders = 0;
  std::size_t checksum = 0;
  const auto t0 = Clock::now();
  for (int k = 0; k < steps; ++k) {
    if (k == steps / 4) {  // then track along the belt
      ArmCommand tr;
      tr.mode = ArmMode::Track;
      ctl.command(tr, world.joint_positions());
    }
    if (k > steps / 4 && k % 4 == 0) {
      ArmCommand tr;
      tr.mode = ArmMode::Track;
      tr.X_RG = X_RG0;
      tr.X_RG.translation() += wc.belt.direction.normalized() * wc.belt.speed * (k - steps / 4) * wc.dt;
      ctl.command(tr, world.joint_positions());
    }
    const auto a = Clock::now();
    const JointSample s = ctl.step();
    world.set_joint_targets(s.q, s.qd);
    world.step();
    physics_s += std::chrono::duration<double>(Clock::now() - a).count();
    if (k % render_every == 0) {
      std::vector<sim::SceneObject> objs;
      for (int i = 0; i < opt.parts; ++i) objs.push_back({&models[i], world.part_pose(i)});
      const auto b = Clock::now();
      const auto imgs = cams.render(world.X_RF(), objs, &wc.belt, rng);
      render_s += std::chrono::duration<double>(Clock::now() - b).count();
      checksum += imgs.first.pixels[imgs.first.pixels.size() / 2];
      ++renders;
    }
    if (opt.progress && k % (steps / 5) == 0) std::fprintf(stderr, "bench sim: %.1f / %.1f s simulated\n", k * wc.dt, opt.seconds);
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("simulated %.1f s (1 kHz physics, %d parts, stereo 640x480 at %.0f Hz) in %.2f s wall\n", opt.seconds,
              opt.parts, opt.camera_hz, wall);
  std::printf("real-time factor          %8.2f x\n", opt.seconds / wall);
  std::printf("physics + control step    %8.1f us\n", physics_s / steps * 1e6);
  std::printf("stereo render (2 images)  %8.2f ms\n", render_s / renders * 1e3);
  std::printf("(checksum %zu)\n", checksum);
}

void add_sim_bench(CLI::App& bench, int& exit_code) {
  auto opt = std::make_shared<SimBenchOptions>();
  CLI::App* c = bench.add_subcommand("sim", "Real-time factor of the simulated cell with stereo rendering");
  c->add_option("--seconds", opt->seconds, "simulated time")->check(CLI::PositiveNumber);
  c->add_option("--parts", opt->parts, "parts on the belt")->check(CLI::Range(0, 20));
  c->add_option("--camera-hz", opt->camera_hz, "stereo frame rate")->check(CLI::PositiveNumber);
  c->callback([opt, &exit_code] {
    run_sim_bench(*opt);
    exit_code = 0;
  });
}

}  // namespace vgrip::bench
