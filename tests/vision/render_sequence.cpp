// A recorded sequence with ground truth, for `vgrip track` and (later) the camera node's tests: the
// cell's box part with its AprilTags, moving and turning in front of a stereo pair (the chapter's cameras,
// Plumb Bob distortion, noise), rendered by the simulator's cameras and written as image files with the
// files a user would have: both cameras (OpenCV YAML), the rig (calib.yaml), the part (.cao and its tags),
// the first pose (.pos), and the truth per frame. Frames in [--gap-from, --gap-to) show no part.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "vgrip/calib/calib_file.hpp"
#include "vgrip/camera/camera_io.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/sim/stereo_camera.hpp"
#include "vgrip/vision/pose_file.hpp"
#include "vgrip/vision/tag_layout.hpp"

namespace fs = std::filesystem;
using namespace vgrip;

namespace {

void write_png(const GrayImage& g, const fs::path& p) {
  const cv::Mat m(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(g.pixels.data()));
  if (!cv::imwrite(p.string(), m)) throw std::runtime_error("cannot write " + p.string());
}

// The part in camera 1 at time t: its top face (+z) towards the camera at `distance`, drifting a few
// centimetres and rocking by up to 20 deg about each axis (periods of a few seconds, none shared).
Transform X_C1W_at(double t, double distance) {
  const double w = 2 * M_PI;
  const Vec3 p(0.02 * std::sin(w * t / 4.0), 0.015 * std::sin(w * t / 3.0 + 1.0), distance + 0.04 * std::sin(w * t / 5.0));
  const Mat3 facing = rotation_from_euler_zyx({0.0, 0.0, M_PI});  // z_W towards the camera
  const Mat3 rock = rotation_from_euler_zyx({0.35 * std::sin(w * t / 6.0), 0.3 * std::sin(w * t / 4.5 + 0.5), 0.3 * std::sin(w * t / 3.5 + 2.0)});
  return make_transform(rock * facing, p);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Render a stereo sequence of the cell's part with its ground truth");
  std::string out;
  int frames = 150, gap_from = -1, gap_to = -1;
  unsigned seed = 7;
  double fps = 30, distance = 0.7;
  app.add_option("out", out, "output folder")->required();
  app.add_option("--frames", frames)->check(CLI::Range(1, 10000));
  app.add_option("--gap-from", gap_from, "first frame without the part");
  app.add_option("--gap-to", gap_to, "first frame with the part again");
  app.add_option("--seed", seed, "image noise");
  app.add_option("--fps", fps)->check(CLI::PositiveNumber);
  app.add_option("--distance", distance, "m, camera 1 to the part")->check(CLI::Range(0.3, 2.0));
  CLI11_PARSE(app, argc, argv);
  try {
    fs::create_directories(fs::path(out) / "c1");
    fs::create_directories(fs::path(out) / "c2");
    sim::StereoRigConfig rig = sim::StereoRigConfig::chapter(0.15, distance);
    const sim::StereoCamera cams(rig);
    BoxPartModel part = BoxPartModel::with_tags(kCellPartSize, 0, 0.5);
    part.face_grays = {120, 55, 40, 135, 85, 100};  // lit from one side: the edges between faces show
    save_camera_opencv(rig.c1, (fs::path(out) / "camera1.yaml").string());
    save_camera_opencv(rig.c2, (fs::path(out) / "camera2.yaml").string());
    RigCalibration calib;
    calib.method = "render_sequence (the rig's true frames)";
    calib.X_hand = {{"C1", rig.X_FC1}, {"C2", rig.X_FC2}};
    save_calib_file(calib, (fs::path(out) / "hand_eye.yaml").string(), false);
    {
      std::ofstream f(fs::path(out) / "part.cao");
      f << part.cao();
    }
    save_tag_layout(TagLayout{TagFamily::Tag36h11, part.tags}, (fs::path(out) / "part_tags.yaml").string());
    std::ofstream truth(fs::path(out) / "truth.csv");
    truth << "frame,visible,tx,ty,tz,tux,tuy,tuz\n";
    std::mt19937 rng(seed);
    const Transform X_RF = Transform::Identity();
    for (int i = 0; i < frames; ++i) {
      const Transform X_C1W = X_C1W_at(i / fps, distance);
      const bool visible = !(i >= gap_from && i < gap_to);
      std::vector<sim::SceneObject> scene;
      if (visible) scene.push_back({&part, X_RF * rig.X_FC1 * X_C1W});
      const auto [i1, i2] = cams.render(X_RF, scene, nullptr, rng);
      char name[32];
      std::snprintf(name, sizeof name, "image%04d.png", i);
      write_png(i1, fs::path(out) / "c1" / name);
      write_png(i2, fs::path(out) / "c2" / name);
      truth << i << "," << (visible ? 1 : 0) << "," << visp_pose_vector_csv(X_C1W, 17) << "\n";
      if (i == 0) {
        std::ofstream pos(fs::path(out) / "init.pos");
        const std::string v = visp_pose_vector_csv(X_C1W, 17);
        for (char c : v) pos << (c == ',' ? '\n' : c);
        pos << "\n";
      }
      if ((i + 1) % 50 == 0) std::fprintf(stderr, "render_sequence: %d of %d frames\n", i + 1, frames);
    }
    std::printf("render_sequence: %d stereo frames in %s\n", frames, out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "render_sequence: %s\n", e.what());
    return 1;
  }
}
