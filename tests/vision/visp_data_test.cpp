// vgrip's AprilTag detection on ViSP's own data (Debian's visp-images-data): a real photo of twelve
// 36h11 tags with ViSP's ground-truth corners and poses, and a rendered image of each family with its
// corners and the tags' poses. ViSP's vpDetectorAprilTag is the peer on the families Debian's ViSP has.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <visp3/core/vpImage.h>
#include <visp3/detection/vpDetectorAprilTag.h>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/vision/image_sequence.hpp"
#include "vgrip/vision/tag_detector.hpp"

using namespace vgrip;

namespace {

const std::string kData = "/usr/share/visp-images-data/ViSP-images/AprilTag";

bool have_data() {
  if (std::filesystem::exists(kData + "/AprilTag.pgm")) return true;
  WARN("SKIPPED: ViSP's dataset is not installed (apt-get install visp-images-data): " << kData);
  return false;
}

PinholeCamera camera(int w, int h, double fx, double fy, double cx, double cy) {
  PinholeCamera c;
  c.width = w;
  c.height = h;
  c.intr = {fx, fy, 0.0, cx, cy};
  return c;
}

/// theta-u (ViSP's pose vector's rotation) of R.
Vec3 theta_u(const Mat3& R) { return rotation_log(R); }

}  // namespace

TEST_CASE("ViSP's AprilTag photo: the 12 tags with their ids, corners within 0.5 px and poses within ViSP's tolerance of its ground truth",
          "[vision]") {
  if (!have_data()) return;
  const GrayImage img = read_gray_image(kData + "/AprilTag.pgm");
  // The ground truth: per tag "36h11_id:_N", then 4 corners as "v u" (ViSP's convention), and its pose.
  std::map<int, std::array<Vec2, 4>> gt_corners;
  std::map<int, Eigen::Matrix<double, 6, 1>> gt_pose;
  {
    std::ifstream f(kData + "/ground_truth_detection.txt");
    std::string tag;
    while (f >> tag) {
      const int id = std::stoi(tag.substr(tag.rfind('_') + 1));
      for (Vec2& c : gt_corners[id]) f >> c.y() >> c.x();
    }
    std::ifstream g(kData + "/ground_truth_pose.txt");
    while (g >> tag) {
      const int id = std::stoi(tag.substr(tag.rfind('_') + 1));
      for (int k = 0; k < 6; ++k) g >> gt_pose[id][k];
    }
  }
  REQUIRE(gt_corners.size() == 12);
  REQUIRE(gt_pose.size() == 12);
  const PinholeCamera cam = camera(img.width, img.height, 615.1674805, 615.1675415, 312.1889954, 243.4373779);
  TagDetector det;
  const std::vector<TagDetection> d = det.detect(img);
  CHECK(d.size() == 12);
  double worst_px = 0, worst_t = 0, worst_r = 0;
  for (const TagDetection& t : d) {
    INFO("tag " << t.id);
    REQUIRE(gt_corners.count(t.id));
    const std::array<Vec2, 4> c = visp_corners(t);
    for (int k = 0; k < 4; ++k) worst_px = std::max(worst_px, (c[k] - gt_corners[t.id][k]).norm());
    const Transform X_CT = tag_pose_visp_frame(t, cam, 0.053);
    const Vec3 dt = X_CT.translation() - gt_pose[t.id].head<3>();
    const Vec3 dr = theta_u(X_CT.linear()) - gt_pose[t.id].tail<3>();
    INFO("t " << X_CT.translation().transpose() << " tu " << theta_u(X_CT.linear()).transpose() << " truth " << gt_pose[t.id].transpose());
    CHECK(dt.cwiseAbs().maxCoeff() < 0.005);
    CHECK(dr.cwiseAbs().maxCoeff() < 0.005);
    worst_t = std::max(worst_t, dt.cwiseAbs().maxCoeff());
    worst_r = std::max(worst_r, dr.cwiseAbs().maxCoeff());
  }
  // ViSP's own detector on the same image: the same tags, the same corners.
  vpImage<unsigned char> I(static_cast<unsigned>(img.height), static_cast<unsigned>(img.width));
  std::copy(img.pixels.begin(), img.pixels.end(), I.bitmap);
  vpDetectorAprilTag peer(vpDetectorAprilTag::TAG_36h11);
  peer.detect(I);
  REQUIRE(peer.getNbObjects() == d.size());
  double worst_peer = 0;
  for (std::size_t i = 0; i < peer.getNbObjects(); ++i) {
    const auto it = std::find_if(d.begin(), d.end(), [&](const TagDetection& t) { return t.id == peer.getTagsId()[i]; });
    REQUIRE(it != d.end());
    const std::array<Vec2, 4> c = visp_corners(*it);
    for (int k = 0; k < 4; ++k)
      worst_peer = std::max(worst_peer, (c[k] - Vec2(peer.getPolygon(i)[k].get_u(), peer.getPolygon(i)[k].get_v())).norm());
  }
  CHECK(worst_peer < 1e-6);
  WARN("AprilTag photo: worst corner " << worst_px << " px, pose component " << worst_t * 1e3 << " mm, " << worst_r << " rad");
  CHECK(worst_px < 0.5);
}

TEST_CASE("ViSP's rendered AprilTag benchmark: every family's five tags, corners within 0.5 px, poses against cMo", "[vision]") {
  if (!have_data()) return;
  const std::string dir = kData + "/benchmark/640x480/";
  const PinholeCamera cam = camera(640, 480, 700, 700, 320, 240);
  std::map<int, Transform> cMo;
  for (int id = 0; id < 5; ++id) {
    std::ifstream f(dir + "cMo_" + std::to_string(id) + ".txt");
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) f >> M(r, c);
    REQUIRE(f);
    cMo[id] = Transform(M);
  }
  const std::pair<const char*, TagFamily> families[] = {
      {"16_05", TagFamily::Tag16h5},       {"21_07", TagFamily::Circle21h7},    {"25_09", TagFamily::Tag25h9},
      {"36_11", TagFamily::Tag36h11},      {"41_12", TagFamily::Standard41h12}, {"48_12", TagFamily::Custom48h12},
      {"49_12", TagFamily::Circle49h12},   {"52_13", TagFamily::Standard52h13}};
  double worst_px = 0, worst_t = 0, worst_r = 0;
  for (const auto& [name, family] : families) {
    INFO("family " << to_string(family));
    const GrayImage img = read_gray_image(dir + "tag" + name + "_640x480.png");
    std::map<int, std::array<Vec2, 4>> gt;
    std::ifstream f(dir + "corners_tag" + name + ".txt");
    int id;
    while (f >> id)
      for (Vec2& c : gt[id]) f >> c.x() >> c.y();
    REQUIRE(gt.size() == 5);
    TagDetectorConfig cfg;
    cfg.family = family;
    TagDetector det(cfg);
    const std::vector<TagDetection> d = det.detect(img);
    CHECK(d.size() == 5);
    for (const TagDetection& t : d) {
      INFO("tag " << t.id);
      REQUIRE(gt.count(t.id));
      const std::array<Vec2, 4> c = visp_corners(t);
      for (int k = 0; k < 4; ++k) worst_px = std::max(worst_px, (c[k] - gt[t.id][k]).norm());
      // ViSP's test renders tags 0-2 25 cm wide and 3-4 12.5 cm, white border included.
      const double size = (t.id < 3 ? 0.25 : 0.125) * tag_border_fraction(family);
      const Transform X_CT = tag_pose_visp_frame(t, cam, size);
      const double dt = (X_CT.translation() - cMo[t.id].translation()).norm() / cMo[t.id].translation().norm();
      const double dr = rotation_distance(X_CT.linear(), cMo[t.id].linear());
      INFO("translation off by " << 100 * dt << " % of the distance, rotation by " << dr << " rad");
      // The families whose corners are those of an inner border come out 0.6-1.2 % farther than cMo says,
      // the same for each tag of a family (the rendering's inner border sits a little inside the nominal
      // one), 1.6-2.9 % of the distance with the lateral part; the classic ones within 1 %.
      const bool classic = family == TagFamily::Tag16h5 || family == TagFamily::Tag25h9 || family == TagFamily::Tag36h11;
      CHECK(dt < (classic ? 0.012 : 0.035));
      CHECK(dr < 0.02);
      worst_t = std::max(worst_t, dt);
      worst_r = std::max(worst_r, dr);
    }
  }
  WARN("AprilTag benchmark, 8 families x 5 tags: worst corner " << worst_px << " px, translation " << 100 * worst_t
                                                                 << " % of the distance, rotation " << worst_r << " rad");
  CHECK(worst_px < 0.5);
}
