// The vgrip command: one executable, one subcommand per job.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "calibrate_command.hpp"
#include "track_command.hpp"
#include "bus_key_args.hpp"
#include "demo_command.hpp"
#include "frame_command.hpp"
#include "planner_command.hpp"
#include "relay_command.hpp"
#include "view_command.hpp"
#include "rsi_command.hpp"
#include "sim_command.hpp"
#include "tracker_command.hpp"
#include "camera_command.hpp"
#include "verify_command.hpp"
#include "vgrip/bench/math_bench.hpp"
#include "yaml_config.hpp"

int main(int argc, char** argv) {
  // Every process moves images of 300 kB and more through the heap 60 times a second (render, LCM's
  // encode and receive buffers). glibc's defaults hand such blocks back to the kernel when they are
  // freed (mmap above 128 kB, heap trimming above 256 kB), and faulting the pages in again took a third of
  // the simulator's render time: keep them in the heap instead, as real-time processes do.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  CLI::App app{"vgrip: see, follow and grip moving parts with a stereo rig on a 6-DOF arm"};
  app.require_subcommand(1);
  int exit_code = 0;
  vgrip::apps::add_yaml_config(app);
  vgrip::apps::add_frame_command(app, exit_code);
  vgrip::apps::add_calibrate_command(app, exit_code);
  vgrip::apps::add_sim_command(app, exit_code);
  vgrip::apps::add_tracker_command(app, exit_code);
  vgrip::apps::add_camera_command(app, exit_code);
  vgrip::apps::add_track_command(app, exit_code);
  vgrip::apps::add_demo_command(app, exit_code);
  vgrip::apps::add_planner_command(app, exit_code);
  vgrip::apps::add_verify_command(app, exit_code);
  vgrip::apps::add_keygen_command(app, exit_code);
  vgrip::apps::add_relay_command(app, exit_code);
  vgrip::apps::add_view_command(app, exit_code);
  vgrip::apps::add_arm_command(app, exit_code);
  vgrip::bench::add_bench_command(app, exit_code);
  CLI11_PARSE(app, argc, argv);
  return exit_code;
}
