#include "vgrip/vision/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpPoint.h>
#include <visp3/robot/vpImageSimulator.h>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

namespace vgrip {

std::shared_ptr<const GrayImage> apriltag_36h11_texture(int id, int px_per_bit) {
  if (px_per_bit < 1) throw std::invalid_argument("apriltag texture: px_per_bit must be >= 1");
  apriltag_family_t* fam = tag36h11_create();
  if (id < 0 || id >= static_cast<int>(fam->ncodes)) {
    tag36h11_destroy(fam);
    throw std::invalid_argument("apriltag 36h11 has no tag " + std::to_string(id));
  }
  image_u8_t* im = apriltag_to_image(fam, id);
  auto tex = std::make_shared<GrayImage>(im->width * px_per_bit, im->height * px_per_bit);
  for (int y = 0; y < tex->height; ++y)
    for (int x = 0; x < tex->width; ++x) tex->at(x, y) = im->buf[(y / px_per_bit) * im->stride + x / px_per_bit];
  // Debian's libapriltag does not export image_u8_destroy: its buffer and struct are plain malloc'd memory.
  std::free(im->buf);
  std::free(im);
  tag36h11_destroy(fam);
  return tex;
}

double apriltag_36h11_black_fraction() { return 8.0 / 10.0; }

struct CameraRenderer::Impl {
  PinholeCamera cam;
  int iw = 0, ih = 0;
  double ox = 0, oy = 0;  // ideal canvas offset: ideal pixel = K0 xn + (ox, oy)
  std::vector<float> mx, my;
};

CameraRenderer::CameraRenderer(const PinholeCamera& cam) : impl_(std::make_unique<Impl>()) {
  cam.validate();
  Impl& m = *impl_;
  m.cam = cam;
  const std::size_t n = static_cast<std::size_t>(cam.width) * cam.height;
  m.mx.assign(n, NAN);
  m.my.assign(n, NAN);
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const auto xn = cam.undistort(Vec2(u, v));
      if (!xn) continue;
      const double x = cam.intr.fx * xn->x() + cam.intr.cx, y = cam.intr.fy * xn->y() + cam.intr.cy;
      const std::size_t k = static_cast<std::size_t>(v) * cam.width + u;
      m.mx[k] = static_cast<float>(x);
      m.my[k] = static_cast<float>(y);
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  if (!std::isfinite(x0)) throw std::invalid_argument("renderer: no pixel of the camera can be undistorted");
  m.ox = 2 - std::floor(x0);
  m.oy = 2 - std::floor(y0);
  m.iw = static_cast<int>(std::ceil(x1 + m.ox)) + 3;
  m.ih = static_cast<int>(std::ceil(y1 + m.oy)) + 3;
  if (m.iw > 4 * cam.width || m.ih > 4 * cam.height)
    throw std::invalid_argument("renderer: the distortion spreads the view beyond 4x the image");
  for (std::size_t k = 0; k < n; ++k) {
    m.mx[k] += static_cast<float>(m.ox);
    m.my[k] += static_cast<float>(m.oy);
  }
}

CameraRenderer::~CameraRenderer() = default;
CameraRenderer::CameraRenderer(CameraRenderer&&) noexcept = default;
const PinholeCamera& CameraRenderer::camera() const { return impl_->cam; }

GrayImage CameraRenderer::render(const std::vector<TexturedQuad>& quads, std::uint8_t background, double noise_sigma,
                                 std::mt19937& rng) const {
  const Impl& m = *impl_;
  vpImage<unsigned char> ideal(static_cast<unsigned>(m.ih), static_cast<unsigned>(m.iw), background);
  const vpCameraParameters K0(m.cam.intr.fx, m.cam.intr.fy, m.cam.intr.cx + m.ox, m.cam.intr.cy + m.oy);
  // Front faces entirely in front of the camera, far to near.
  std::vector<std::pair<double, const TexturedQuad*>> order;
  for (const TexturedQuad& q : quads) {
    if (!q.texture || q.texture->width < 2 || q.texture->height < 2) continue;
    bool front = true;
    Vec3 c = Vec3::Zero();
    for (const Vec3& p : q.corners_C) {
      front = front && p.z() > 0.01;
      c += 0.25 * p;
    }
    const Vec3 n = (q.corners_C[1] - q.corners_C[0]).cross(q.corners_C[3] - q.corners_C[0]);
    if (front && n.dot(c) > 0) order.emplace_back(c.norm(), &q);
  }
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [depth, q] : order) {
    const GrayImage& t = *q->texture;
    vpImage<unsigned char> tex(static_cast<unsigned>(t.height), static_cast<unsigned>(t.width));
    std::copy(t.pixels.begin(), t.pixels.end(), tex.bitmap);
    // vpImageSimulator pins the quad's corners to the centres of the corner texels: move them half a
    // texel inwards so the texture's edges land on the quad's edges.
    auto at = [&](double a, double b) {
      return (1 - a) * (1 - b) * q->corners_C[0] + a * (1 - b) * q->corners_C[1] + a * b * q->corners_C[2] +
             (1 - a) * b * q->corners_C[3];
    };
    const double ea = 0.5 / t.width, eb = 0.5 / t.height;
    const Vec3 inset[4] = {at(ea, eb), at(1 - ea, eb), at(1 - ea, 1 - eb), at(ea, 1 - eb)};
    std::vector<vpPoint> X;
    for (const Vec3& p : inset) X.emplace_back(p.x(), p.y(), p.z());
    vpImageSimulator sim(vpImageSimulator::GRAY_SCALED);
    sim.setInterpolationType(vpImageSimulator::BILINEAR_INTERPOLATION);
    sim.init(tex, X);
    sim.setCameraPosition(vpHomogeneousMatrix());
    sim.getImage(ideal, K0);
  }
  GrayImage out(m.cam.width, m.cam.height, background);
  std::normal_distribution<double> noise(0.0, noise_sigma > 0 ? noise_sigma : 1.0);
  for (int v = 0; v < out.height; ++v)
    for (int u = 0; u < out.width; ++u) {
      const std::size_t k = static_cast<std::size_t>(v) * out.width + u;
      double val = background;
      const float x = m.mx[k], y = m.my[k];
      if (std::isfinite(x)) {
        const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
        if (x0 >= 0 && y0 >= 0 && x0 + 1 < m.iw && y0 + 1 < m.ih) {
          const double fx = x - x0, fy = y - y0;
          val = (1 - fy) * ((1 - fx) * ideal[y0][x0] + fx * ideal[y0][x0 + 1]) +
                fy * ((1 - fx) * ideal[y0 + 1][x0] + fx * ideal[y0 + 1][x0 + 1]);
        }
      }
      if (noise_sigma > 0) val += noise(rng);
      out.pixels[k] = static_cast<std::uint8_t>(std::clamp(std::lround(val), 0L, 255L));
    }
  return out;
}

}  // namespace vgrip
