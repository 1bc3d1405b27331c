#include <catch2/catch.hpp>
#include <cmath>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpPoint.h>
#include <visp3/detection/vpDetectorAprilTag.h>
#include <visp3/robot/vpImageSimulator.h>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/vision/render.hpp"
#include "vgrip/vision/tag_detector.hpp"

using namespace vgrip;

namespace {

PinholeCamera chapter_camera(bool distortion) {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.intr = {2160, 2158, 0.0, 321.3, 242.1};
  if (distortion) c.dist = {-0.21, 0.15, 1e-3, -5e-4, 0.02};
  return c;
}

// A tag whose black square has side `size`, at X_CT (tag frame: x right, y down on the printed face, z into it).
TexturedQuad tag_quad(int id, double size, const Transform& X_CT, std::array<Vec3, 4>* black_corners) {
  const double h = 0.5 * size / tag_border_fraction(TagFamily::Tag36h11);  // the texture includes the white border
  const double b = 0.5 * size;
  TexturedQuad q;
  q.texture = apriltag_texture(TagFamily::Tag36h11, id, 10);
  const Vec3 c[4] = {Vec3(-h, -h, 0), Vec3(h, -h, 0), Vec3(h, h, 0), Vec3(-h, h, 0)};
  const Vec3 k[4] = {Vec3(-b, -b, 0), Vec3(b, -b, 0), Vec3(b, b, 0), Vec3(-b, b, 0)};
  for (int i = 0; i < 4; ++i) {
    q.corners_C[i] = X_CT * c[i];
    (*black_corners)[i] = X_CT * k[i];
  }
  return q;
}

}  // namespace

TEST_CASE("a rendered AprilTag's corners are detected where the camera model projects them", "[vision]") {
  for (bool distortion : {false, true}) {
    const PinholeCamera cam = chapter_camera(distortion);
    const CameraRenderer r(cam);
    std::mt19937 rng(1);
    vpDetectorAprilTag det(vpDetectorAprilTag::TAG_36h11);
    det.setAprilTagQuadDecimate(1);
    double worst = 0, mean_dx = 0, mean_dy = 0;
    int n = 0;
    for (int trial = 0; trial < 6; ++trial) {
      const Transform X_CT = make_transform(rotation_from_euler_zyx({0.3 * trial, 0.2 - 0.05 * trial, 0.1 * trial - 0.2}),
                                            Vec3(0.01 * (trial - 3), 0.006 * (trial - 2), 0.42 + 0.02 * trial));
      std::array<Vec3, 4> k;
      const GrayImage img = r.render({tag_quad(trial + 1, 0.04, X_CT, &k)}, 128, 0.0, rng);
      vpImage<unsigned char> I(static_cast<unsigned>(img.height), static_cast<unsigned>(img.width));
      std::copy(img.pixels.begin(), img.pixels.end(), I.bitmap);
      REQUIRE(det.detect(I));
      REQUIRE(det.getNbObjects() == 1);
      CHECK(det.getTagsId()[0] == trial + 1);
      for (const vpImagePoint& p : det.getPolygon(0)) {
        // The AprilTag detector reports corners half a pixel down-right of the pixel-centre convention
        // (STACK-NOTES); undo it before comparing.
        const Vec2 d_px(p.get_u() - 0.5, p.get_v() - 0.5);
        double best = INFINITY;
        Vec2 off;
        for (const Vec3& c : k) {
          const Vec2 u = *cam.project(c);
          const double d = (d_px - u).norm();
          if (d < best) best = d, off = d_px - u;
        }
        worst = std::max(worst, best);
        mean_dx += off.x();
        mean_dy += off.y();
        ++n;
      }
    }
    INFO("distortion " << distortion << ": worst corner error " << worst << " px, mean offset (" << mean_dx / n << ", "
                       << mean_dy / n << ") px");
    CHECK(worst <= 0.5);
    CHECK(std::abs(mean_dx / n) < 0.1);
    CHECK(std::abs(mean_dy / n) < 0.1);
  }
}

TEST_CASE("a tag is painted as ViSP's vpImageSimulator paints it: bilinear texture on the pixel centres the quad covers",
          "[vision]") {
  // No distortion and no noise: the renderer's image is its ideal canvas, which the oracle paints with
  // vpImageSimulator, the quad's corners pinned to the corner texels' centres (half a texel inside).
  const PinholeCamera cam = chapter_camera(false);
  const CameraRenderer r(cam);
  std::mt19937 rng(4);
  for (int trial = 0; trial < 3; ++trial) {
    const Transform X_CT = make_transform(rotation_from_euler_zyx({0.4 * trial + 0.1, 0.35 - 0.2 * trial, 0.25}),
                                          Vec3(0.004 * trial, -0.003, 0.38 + 0.03 * trial));
    std::array<Vec3, 4> k;
    const TexturedQuad q = tag_quad(trial + 2, 0.04, X_CT, &k);
    // Each drawn twice, on a background of 100 and of 200: a pixel the same in both is painted.
    const GrayImage mine = r.render({q}, 100, 0.0, rng), mine2 = r.render({q}, 200, 0.0, rng);
    const GrayImage& t = *q.texture;
    vpImage<unsigned char> tex(static_cast<unsigned>(t.height), static_cast<unsigned>(t.width));
    std::copy(t.pixels.begin(), t.pixels.end(), tex.bitmap);
    const auto at = [&](double a, double b) {
      return (1 - a) * (1 - b) * q.corners_C[0] + a * (1 - b) * q.corners_C[1] + a * b * q.corners_C[2] + (1 - a) * b * q.corners_C[3];
    };
    const double ea = 0.5 / t.width, eb = 0.5 / t.height;
    std::vector<vpPoint> X;
    const std::array<Vec3, 4> inset = {at(ea, eb), at(1 - ea, eb), at(1 - ea, 1 - eb), at(ea, 1 - eb)};
    for (const Vec3& p : inset) X.emplace_back(p.x(), p.y(), p.z());
    vpImageSimulator sim(vpImageSimulator::GRAY_SCALED);
    sim.setInterpolationType(vpImageSimulator::BILINEAR_INTERPOLATION);
    sim.init(tex, X);
    sim.setCameraPosition(vpHomogeneousMatrix());
    vpImage<unsigned char> I(static_cast<unsigned>(cam.height), static_cast<unsigned>(cam.width), 100);
    vpImage<unsigned char> I2(static_cast<unsigned>(cam.height), static_cast<unsigned>(cam.width), 200);
    const vpCameraParameters K(cam.intr.fx, cam.intr.fy, cam.intr.cx, cam.intr.cy);
    sim.getImage(I, K);
    sim.getImage(I2, K);
    // Where a pixel's ray meets the quad's plane, in texels from the nearest edge.
    Mat3 M;
    M.col(0) = q.corners_C[1] - q.corners_C[0];
    M.col(1) = q.corners_C[3] - q.corners_C[0];
    M.col(2) = q.corners_C[0];
    const Mat3 Minv = M.inverse();
    const auto texels_from_edge = [&](int u, int v) {
      const Vec3 abw = Minv * Vec3((u - cam.intr.cx) / cam.intr.fx, (v - cam.intr.cy) / cam.intr.fy, 1.0);
      const double a = abw.x() / abw.z(), b = abw.y() / abw.z();
      return std::min(std::min(a, 1 - a) * t.width, std::min(b, 1 - b) * t.height);
    };
    int both = 0, off = 0, rim = 0;
    double sum = 0, deepest = 0;
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const int a = mine.at(u, v), b = I[v][u];
        if (b == I2[v][u]) {  // ViSP painted it
          ++both;
          sum += std::abs(a - b);
          off += std::abs(a - b) > 8;
        } else if (a == mine2.at(u, v)) {  // the renderer alone: the half texel outside the corner texels' centres
          ++rim;
          deepest = std::max(deepest, texels_from_edge(u, v));
        }
      }
    INFO("trial " << trial << ": " << both << " pixels painted by ViSP, mean difference " << sum / both << ", " << off
                  << " by more than 8 grey levels; " << rim << " painted by the renderer alone, the deepest " << deepest << " texels inside the edge");
    CHECK(both > 20000);
    CHECK(sum / both < 0.5);
    CHECK(off < 0.005 * both);  // along the outline, a pixel either way
    // ViSP's own outline is a pixel ragged (its two triangles' inside test), so a few of these lie just
    // inside the corner texels' centres: none deeper than a texel.
    CHECK(rim > 0);
    CHECK(deepest < 1.0);
  }
}

TEST_CASE("back faces, quads behind the camera and the painter's order", "[vision]") {
  const PinholeCamera cam = chapter_camera(false);
  const CameraRenderer r(cam);
  std::mt19937 rng(2);
  auto flat = [](std::uint8_t v) {
    auto t = std::make_shared<GrayImage>(4, 4, v);
    return std::shared_ptr<const GrayImage>(t);
  };
  auto quad = [&](double z, double s, std::uint8_t v, bool flip) {
    TexturedQuad q;
    q.texture = flat(v);
    q.corners_C = {Vec3(-s, -s, z), Vec3(s, -s, z), Vec3(s, s, z), Vec3(-s, s, z)};
    if (flip) std::swap(q.corners_C[1], q.corners_C[3]);
    return q;
  };
  // Near small dark square over a far large bright one: the centre is dark, the rim bright.
  const GrayImage a = r.render({quad(0.4, 0.01, 20, false), quad(0.8, 0.05, 230, false)}, 128, 0.0, rng);
  CHECK(a.at(321, 242) == 20);
  CHECK(a.at(321 + 60, 242) == 230);
  CHECK(a.at(2, 2) == 128);
  // A back-facing quad is not drawn; one behind the camera neither (and neither crashes).
  const GrayImage b = r.render({quad(0.4, 0.01, 20, true), quad(-0.4, 0.01, 20, false)}, 128, 0.0, rng);
  CHECK(b.at(321, 242) == 128);
  // Noise has the asked standard deviation.
  const GrayImage c = r.render({}, 128, 2.0, rng);
  double s = 0, ss = 0;
  for (auto p : c.pixels) s += p, ss += double(p) * p;
  const double mean = s / c.pixels.size(), sd = std::sqrt(ss / c.pixels.size() - mean * mean);
  CHECK(mean == Approx(128).margin(0.05));
  CHECK(sd == Approx(2.0).epsilon(0.05));
}

TEST_CASE("a repeated background plane reaching behind the camera is drawn exactly up to its horizon", "[vision]") {
  const PinholeCamera cam = chapter_camera(false);
  const CameraRenderer r(cam);
  std::mt19937 rng(3);
  // A 2x2 checker, repeated 4 x 2 times over a floor 0.1 m below the camera, from 1 m behind it to 5 m ahead.
  auto checker = std::make_shared<GrayImage>(2, 2);
  checker->at(0, 0) = checker->at(1, 1) = 30;
  checker->at(1, 0) = checker->at(0, 1) = 220;
  TexturedQuad floor;
  floor.texture = checker;
  floor.background = true;
  floor.repeat_x = 4;
  floor.repeat_y = 2;
  floor.corners_C = {Vec3(-1, 0.1, 5), Vec3(1, 0.1, 5), Vec3(1, 0.1, -1), Vec3(-1, 0.1, -1)};
  const GrayImage img = r.render({floor}, 128, 0.0, rng);
  // The texel each pixel's ray meets, 1000 column + row (-1 above the horizon), by closed form.
  const auto texel = [&](double u, double v) {
    const double x = (u - cam.intr.cx) / cam.intr.fx, y = (v - cam.intr.cy) / cam.intr.fy;
    if (y <= 0) return -1;
    const double s = 0.1 / y, a = (s * x + 1) / 2, b = (5 - s) / 6;
    if (a < 0 || a >= 1 || b < 0 || b >= 1) return -1;
    return 1000 * static_cast<int>(std::floor(a * 8)) + static_cast<int>(std::floor(b * 4));
  };
  int checked = 0, floor_px = 0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      // Away from texel edges and the horizon: the same texel a pixel and a half around.
      const int t = texel(u, v);
      if (texel(u - 1.5, v) != t || texel(u + 1.5, v) != t || texel(u, v - 1.5) != t || texel(u, v + 1.5) != t) continue;
      ++checked;
      floor_px += t >= 0;
      const int expect = t < 0 ? 128 : (t / 1000 + t % 1000) % 2 == 0 ? 30 : 220;
      if (img.at(u, v) != expect) FAIL("pixel (" << u << ", " << v << "): " << int(img.at(u, v)) << ", not " << expect);
    }
  CHECK(checked > 250000);
  CHECK(floor_px > 100000);  // the floor fills the lower half: it was not culled for reaching behind the camera
  // A repeated texture must have power-of-two sides.
  floor.texture = std::make_shared<GrayImage>(3, 2, 50);
  CHECK_THROWS_AS(r.render({floor}, 128, 0.0, rng), std::invalid_argument);
}
