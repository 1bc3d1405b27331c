#include "vgrip/vision/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpMatrix.h>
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

namespace {
// Paints a planar quad through the homography from ideal pixels to texture coordinates (nearest texel).
void fill_plane(vpImage<unsigned char>& I, const vpCameraParameters& K, const TexturedQuad& q) {
  const GrayImage& t = *q.texture;
  // Plane point P(a, b) = c0 + a (c1 - c0) + b (c3 - c0), a, b in [0, 1] (a parallelogram).
  const Vec3 c0 = q.corners_C[0], ea = q.corners_C[1] - c0, eb = q.corners_C[3] - c0;
  Mat3 M;  // ray direction (x, y, 1) ~ M (a, b, 1)
  M.col(0) = ea;
  M.col(1) = eb;
  M.col(2) = c0;
  const Mat3 Minv = M.inverse();
  double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
  for (const Vec3& p : q.corners_C) {
    const double u = K.get_px() * p.x() / p.z() + K.get_u0(), v = K.get_py() * p.y() / p.z() + K.get_v0();
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(u0))), x1 = std::min<int>(I.getWidth() - 1, static_cast<int>(std::ceil(u1)));
  const int y0 = std::max(0, static_cast<int>(std::floor(v0))), y1 = std::min<int>(I.getHeight() - 1, static_cast<int>(std::ceil(v1)));
  const Vec3 step = Minv.col(0) / K.get_px();  // (a, b, w) is affine in x along a row
  for (int y = y0; y <= y1; ++y) {
    Vec3 abw = Minv * Vec3((x0 - K.get_u0()) / K.get_px(), (y - K.get_v0()) / K.get_py(), 1.0);
    unsigned char* row = I[y];
    for (int x = x0; x <= x1; ++x, abw += step) {
      if (abw.z() <= 0) continue;
      const double iw = 1.0 / abw.z(), a = abw.x() * iw, b = abw.y() * iw;
      if (a < 0 || a >= 1 || b < 0 || b >= 1) continue;
      row[x] = t.pixels[static_cast<std::size_t>(static_cast<int>(b * t.height) * t.width + static_cast<int>(a * t.width))];
    }
  }
}
}  // namespace

struct CameraRenderer::Impl {
  PinholeCamera cam;
  int iw = 0, ih = 0;
  double ox = 0, oy = 0;  // ideal canvas offset: ideal pixel = K0 xn + (ox, oy)
  std::vector<float> mx, my;
  // The warp, ready to apply: top-left ideal pixel index (-1: outside) and bilinear weights in 1/256.
  std::vector<std::int32_t> idx;
  std::vector<std::uint8_t> wx, wy;
  // Gaussian noise of unit sigma in units of 1/1024, drawn once; each frame reads it from a random offset.
  std::vector<std::int16_t> noise;
  mutable vpImage<unsigned char> ideal;  // reused between frames (render is not reentrant per renderer)
  mutable vpMatrix zbuffer;               // depth of what is painted in `ideal`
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
  m.idx.assign(n, -1);
  m.wx.assign(n, 0);
  m.wy.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    m.mx[k] += static_cast<float>(m.ox);
    m.my[k] += static_cast<float>(m.oy);
    if (!std::isfinite(m.mx[k])) continue;
    const int x0 = static_cast<int>(m.mx[k]), y0 = static_cast<int>(m.my[k]);
    if (x0 < 0 || y0 < 0 || x0 + 1 >= m.iw || y0 + 1 >= m.ih) continue;
    m.idx[k] = y0 * m.iw + x0;
    m.wx[k] = static_cast<std::uint8_t>(std::lround((m.mx[k] - x0) * 255));
    m.wy[k] = static_cast<std::uint8_t>(std::lround((m.my[k] - y0) * 255));
  }
  std::mt19937 rng(12345);
  std::normal_distribution<double> g(0.0, 1024.0);
  m.noise.resize(1 << 20);
  for (auto& v : m.noise) v = static_cast<std::int16_t>(std::clamp(std::lround(g(rng)), -32000L, 32000L));
}

CameraRenderer::~CameraRenderer() = default;
CameraRenderer::CameraRenderer(CameraRenderer&&) noexcept = default;
const PinholeCamera& CameraRenderer::camera() const { return impl_->cam; }

GrayImage CameraRenderer::render(const std::vector<TexturedQuad>& quads, std::uint8_t background, double noise_sigma,
                                 std::mt19937& rng) const {
  const Impl& m = *impl_;
  vpImage<unsigned char>& ideal = m.ideal;
  if (ideal.getHeight() != static_cast<unsigned>(m.ih) || ideal.getWidth() != static_cast<unsigned>(m.iw))
    ideal.resize(static_cast<unsigned>(m.ih), static_cast<unsigned>(m.iw));
  std::fill(ideal.bitmap, ideal.bitmap + ideal.getSize(), background);
  // Faces meet at edges, where a painter's order by centroid fails: vpImageSimulator's z-buffer decides.
  if (m.zbuffer.getRows() != static_cast<unsigned>(m.ih) || m.zbuffer.getCols() != static_cast<unsigned>(m.iw))
    m.zbuffer.resize(static_cast<unsigned>(m.ih), static_cast<unsigned>(m.iw), false);
  std::fill(m.zbuffer.data, m.zbuffer.data + m.zbuffer.size(), 1e9);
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
    if (!front || n.dot(c) <= 0) continue;
    // Off-canvas quads cost vpImageSimulator a full set-up each: skip them on their projected bounds.
    double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
    for (const Vec3& p : q.corners_C) {
      const double u = m.cam.intr.fx * p.x() / p.z() + m.cam.intr.cx + m.ox, v = m.cam.intr.fy * p.y() / p.z() + m.cam.intr.cy + m.oy;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    if (u1 < 0 || v1 < 0 || u0 > m.iw || v0 > m.ih) continue;
    order.emplace_back(c.norm(), &q);
  }
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [depth, q] : order) {
    const GrayImage& t = *q->texture;
    if (q->background) {
      fill_plane(ideal, K0, *q);
      continue;
    }
    vpImage<unsigned char> tex(static_cast<unsigned>(t.height), static_cast<unsigned>(t.width));
    std::copy(t.pixels.begin(), t.pixels.end(), tex.bitmap);
    // vpImageSimulator pins the quad's corners to the centres of the corner texels and paints only
    // inside them: move them half a texel inwards so the texture's content lands where it belongs (a
    // tag's black square). A uniform texture (a face's paint) has no content to place: it keeps the
    // quad's own corners, or a 4x4 paint would cover only 3/4 of its face.
    auto at = [&](double a, double b) {
      return (1 - a) * (1 - b) * q->corners_C[0] + a * (1 - b) * q->corners_C[1] + a * b * q->corners_C[2] +
             (1 - a) * b * q->corners_C[3];
    };
    const bool uniform = std::all_of(t.pixels.begin(), t.pixels.end(), [&](std::uint8_t p) { return p == t.pixels.front(); });
    const double ea = uniform ? 0.0 : 0.5 / t.width, eb = uniform ? 0.0 : 0.5 / t.height;
    const Vec3 inset[4] = {at(ea, eb), at(1 - ea, eb), at(1 - ea, 1 - eb), at(ea, 1 - eb)};
    std::vector<vpPoint> X;
    for (const Vec3& p : inset) X.emplace_back(p.x(), p.y(), p.z());
    vpImageSimulator sim(vpImageSimulator::GRAY_SCALED);
    sim.setInterpolationType(vpImageSimulator::BILINEAR_INTERPOLATION);
    sim.init(tex, X);
    sim.setCameraPosition(vpHomogeneousMatrix());
    sim.getImage(ideal, K0, m.zbuffer);
  }
  GrayImage out(m.cam.width, m.cam.height, background);
  const unsigned char* src = ideal.bitmap;
  const std::size_t n = out.pixels.size();
  const std::size_t offset = std::uniform_int_distribution<std::size_t>(0, m.noise.size() - n - 1)(rng);
  const int sigma256 = static_cast<int>(std::lround(noise_sigma * 256));  // sigma in 1/256 grey levels
  for (std::size_t k = 0; k < n; ++k) {
    int val = background * 256;  // 1/256 grey levels
    if (m.idx[k] >= 0) {
      const unsigned char* p = src + m.idx[k];
      const int ax = m.wx[k], ay = m.wy[k];
      const int top = (255 - ax) * p[0] + ax * p[1], bottom = (255 - ax) * p[m.iw] + ax * p[m.iw + 1];
      val = ((255 - ay) * top + ay * bottom) / 254;  // (255 * 255) / 256, rounded to 1/256 grey levels
    }
    if (sigma256 > 0) val += (m.noise[offset + k] * sigma256) >> 10;
    out.pixels[k] = static_cast<std::uint8_t>(std::clamp((val + 128) >> 8, 0, 255));
  }
  return out;
}

}  // namespace vgrip
