// vgrip's ViSP camera XML read back by ViSP itself (vpXmlParserCamera) and projected by ViSP.
#include <catch2/catch.hpp>
#include <filesystem>
#include <random>
#include <visp3/core/vpMeterPixelConversion.h>
#include <visp3/core/vpPixelMeterConversion.h>
#include <visp3/core/vpXmlParserCamera.h>

#include "vgrip/camera/camera_io.hpp"

using namespace vgrip;

namespace {
std::string tmp(const std::string& name) { return (std::filesystem::temp_directory_path() / ("vgrip_visp_" + name)).string(); }
PinholeCamera lens(double k1, double k2) {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.intr = {600.0, 600.0, 0.0, 323.1, 240.2};
  c.dist = {k1, k2, 0.0, 0.0, 0.0};
  return c;
}
}  // namespace

TEST_CASE("ViSP camera XML: ViSP reads what vgrip writes, and projects as the Plumb Bob camera within the stated fit",
          "[vision]") {
  const PinholeCamera cam = lens(-0.05, 0.0);  // one radial term: ViSP's model holds it to a fraction of a pixel
  const std::string path = tmp("mild.xml");
  const VispDistortionFit fit = save_camera_visp(cam, path, "vgrip");
  INFO("kud " << fit.kud << " (max " << fit.kud_max_px << " px), kdu " << fit.kdu << " (max " << fit.kdu_max_px << " px)");
  CHECK(fit.kud == Approx(-0.05).epsilon(0.2));
  CHECK(fit.kdu > 0);
  CHECK(fit.kud_max_px < 0.5);
  vpXmlParserCamera parser;
  vpCameraParameters vc;
  REQUIRE(parser.parse(vc, path, "vgrip", vpCameraParameters::perspectiveProjWithDistortion, 640, 480) == vpXmlParserCamera::SEQUENCE_OK);
  CHECK(vc.get_px() == Approx(cam.intr.fx));
  CHECK(vc.get_v0() == Approx(cam.intr.cy));
  CHECK(vc.get_kud() == Approx(fit.kud));
  CHECK(vc.get_kdu() == Approx(fit.kdu));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5), w(-0.38, 0.38);
  double worst = 0, worst_back = 0;
  for (int i = 0; i < 500; ++i) {
    const Vec3 p(u(rng), w(rng), 1.0);
    const auto ours = cam.project(p);
    REQUIRE(ours);
    double uu, vv;
    vpMeterPixelConversion::convertPointWithDistortion(vc, p.x(), p.y(), uu, vv);
    worst = std::max(worst, (Vec2(uu, vv) - *ours).norm());
    double x, y;
    vpPixelMeterConversion::convertPointWithDistortion(vc, ours->x(), ours->y(), x, y);
    worst_back = std::max(worst_back, 600.0 * (Vec2(x, y) - p.head<2>()).norm());
  }
  INFO("ViSP's projection off by up to " << worst << " px, its undistortion by " << worst_back << " px");
  CHECK(worst <= fit.kud_max_px + 0.05);
  CHECK(worst_back <= fit.kdu_max_px + 0.05);

  // Without distortion: the model without, exactly.
  const std::string plain = tmp("plain.xml");
  save_camera_visp(lens(0, 0), plain, "vgrip");
  vpCameraParameters vp;
  REQUIRE(parser.parse(vp, plain, "vgrip", vpCameraParameters::perspectiveProjWithoutDistortion, 640, 480) ==
          vpXmlParserCamera::SEQUENCE_OK);
  CHECK(vp.get_u0() == Approx(323.1));
  std::remove(path.c_str());
  std::remove(plain.c_str());
}

TEST_CASE("ViSP camera XML refuses a lens its one coefficient cannot hold, and skew, writing nothing", "[vision]") {
  const std::string path = tmp("refused.xml");
  std::remove(path.c_str());
  CHECK_THROWS_WITH(save_camera_visp(lens(-0.21, 0.15), path), Catch::Contains("leaves up to") && Catch::Contains("write it as opencv or ros"));
  PinholeCamera skewed = lens(0, 0);
  skewed.intr.skew = 0.8;
  CHECK_THROWS_WITH(save_camera_visp(skewed, path), Catch::Contains("no skew"));
  CHECK_FALSE(std::filesystem::exists(path));
}
