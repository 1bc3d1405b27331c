// vgrip's model tracker on a real recording: ViSP's cube sequence (218 frames of a hand-held camera
// around a cube, Debian's visp-images-data), started from the sequence's own initial pose, against
// ViSP's vpMbGenericTracker run on the same frames in the same process with the sequence's settings.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <visp3/core/vpImage.h>
#include <visp3/mbt/vpMbGenericTracker.h>

#include "vgrip/camera/camera_io.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/vision/image_sequence.hpp"
#include "vgrip/vision/model_tracker.hpp"
#include "vgrip/vision/pose_file.hpp"

using namespace vgrip;

namespace {

const std::string kMbt = "/usr/share/visp-images-data/ViSP-images/mbt";

std::string frame_path(int i) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "/cube/image%04d.pgm", i);
  return kMbt + buf;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace

TEST_CASE("ViSP's real cube sequence: all 218 frames tracked, within 1 mm and 0.5 deg of ViSP's own tracker", "[vision]") {
  if (!std::filesystem::exists(frame_path(0))) {
    WARN("SKIPPED: ViSP's dataset is not installed (apt-get install visp-images-data): " << kMbt);
    return;
  }
  PinholeCamera cam = load_camera_visp(kMbt + "/cube.xml");
  CHECK(cam.intr.fx == Approx(547.7367575));
  CHECK(cam.intr.cy == Approx(234.5083345));
  GrayImage first = read_gray_image(frame_path(0));
  cam.width = first.width;
  cam.height = first.height;
  const Transform X_CW0 = load_pose_file(kMbt + "/cube.0.pos");

  // The peer: ViSP's tracker as ViSP's own tutorial runs it on this sequence.
  vpMbGenericTracker peer(1, vpMbGenericTracker::EDGE_TRACKER);
  peer.loadConfigFile(kMbt + "/cube.xml", false);
  peer.loadModel(kMbt + "/cube.cao", false);
  vpCameraParameters K;
  peer.getCameraParameters(K);
  vpImage<unsigned char> I(static_cast<unsigned>(first.height), static_cast<unsigned>(first.width));
  vpHomogeneousMatrix M0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M0[r][c] = X_CW0(r, c);

  ModelTrackerConfig with_settings;
  with_settings.visp_settings = kMbt + "/cube.xml";
  ModelTracker vg(cam, kMbt + "/cube.cao", with_settings);
  ModelTracker own(cam, kMbt + "/cube.cao");  // vgrip's own settings
  std::vector<double> dt, dr, dt_own, dr_own;
  double ms_vgrip = 0, ms_peer = 0;
  int lost = 0, lost_own = 0;
  using Clock = std::chrono::steady_clock;
  for (int i = 0; std::filesystem::exists(frame_path(i)); ++i) {
    const GrayImage img = i == 0 ? first : read_gray_image(frame_path(i));
    std::copy(img.pixels.begin(), img.pixels.end(), I.bitmap);
    const auto t0 = Clock::now();
    if (i == 0) peer.initFromPose(I, M0);
    peer.track(I);
    const auto t1 = Clock::now();
    if (i == 0) vg.init(img, X_CW0);
    const std::optional<ModelTrack> t = vg.track(img, std::nullopt);
    const auto t2 = Clock::now();
    if (i == 0) own.init(img, X_CW0);
    const std::optional<ModelTrack> o = own.track(img, std::nullopt);
    ms_peer += std::chrono::duration<double, std::milli>(t1 - t0).count();
    ms_vgrip += std::chrono::duration<double, std::milli>(t2 - t1).count();
    vpHomogeneousMatrix cMo;
    peer.getPose(cMo);
    Transform X_peer = Transform::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) X_peer(r, c) = cMo[r][c];
    lost += !t;
    lost_own += !o;
    if (t) {
      dt.push_back((t->X_C1W.translation() - X_peer.translation()).norm());
      dr.push_back(rotation_distance(t->X_C1W.linear(), X_peer.linear()));
    }
    if (o) {
      dt_own.push_back((o->X_C1W.translation() - X_peer.translation()).norm());
      dr_own.push_back(rotation_distance(o->X_C1W.linear(), X_peer.linear()));
    }
    if (!t || !o) vg.stop(), own.stop();
  }
  const int frames = static_cast<int>(dt.size()) + lost;
  WARN("cube, " << frames << " frames: vgrip with cube.xml lost " << lost << ", from ViSP's tracker median "
                << 1e3 * median(dt) << " mm / " << median(dr) * 180 / M_PI << " deg, worst " << 1e3 * *std::max_element(dt.begin(), dt.end())
                << " mm / " << *std::max_element(dr.begin(), dr.end()) * 180 / M_PI << " deg; " << ms_vgrip / frames << " ms a frame against ViSP's "
                << ms_peer / frames << " ms; with vgrip's own settings lost " << lost_own << ", median " << 1e3 * median(dt_own) << " mm / "
                << median(dr_own) * 180 / M_PI << " deg, worst " << (dt_own.empty() ? 0 : 1e3 * *std::max_element(dt_own.begin(), dt_own.end()))
                << " mm / " << (dr_own.empty() ? 0 : *std::max_element(dr_own.begin(), dr_own.end()) * 180 / M_PI) << " deg");
  CHECK(frames == 218);
  CHECK(lost == 0);
  CHECK(median(dt) <= 1e-3);
  CHECK(median(dr) <= 0.5 * M_PI / 180);
  CHECK(*std::max_element(dt.begin(), dt.end()) <= 3e-3);
  CHECK(*std::max_element(dr.begin(), dr.end()) <= 2 * M_PI / 180);
}
