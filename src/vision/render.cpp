#include "vgrip/vision/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpImage.h>

#include "vgrip/vision/tag_detector.hpp"

namespace vgrip {


std::shared_ptr<const GrayImage> chessboard_texture(int cols, int rows, int px_per_square) {
  if (cols < 2 || rows < 2 || px_per_square < 1) throw std::invalid_argument("chessboard texture: >= 2 x 2 corners, >= 1 px per square");
  auto tex = std::make_shared<GrayImage>((cols + 3) * px_per_square, (rows + 3) * px_per_square, 255);
  for (int y = 0; y < tex->height; ++y)
    for (int x = 0; x < tex->width; ++x) {
      const int i = x / px_per_square - 1, j = y / px_per_square - 1;  // board squares 0..cols, 0..rows
      if (i >= 0 && i <= cols && j >= 0 && j <= rows && (i + j) % 2 == 0) tex->at(x, y) = 20;
    }
  return tex;
}

TexturedQuad chessboard_quad(int cols, int rows, double square, const Transform& X_CT, std::shared_ptr<const GrayImage> texture) {
  // The texture's edges lie two squares before corner 0 and two beyond the last corner.
  const double lo = -2 * square, hx = (cols + 1) * square, hy = (rows + 1) * square;
  TexturedQuad q;
  q.corners_C = {X_CT * Vec3(lo, lo, 0), X_CT * Vec3(hx, lo, 0), X_CT * Vec3(hx, hy, 0), X_CT * Vec3(lo, hy, 0)};
  q.texture = std::move(texture);
  return q;
}

namespace {
// The x interval [lo, hi] of a row where g0 + x gs >= 0 (lo > hi: none).
void clip_linear(double g0, double gs, double& lo, double& hi) {
  if (gs > 0) lo = std::max(lo, -g0 / gs);
  else if (gs < 0) hi = std::min(hi, -g0 / gs);
  else if (g0 < 0) hi = lo - 1;
}

// A quad's parallelogram P(a, b) = c0 + a (c1 - c0) + b (c3 - c0), a, b in [0, 1], seen through K: the
// ray of pixel (x, y) meets its plane where (a w, b w, w) = M^-1 (x, y, 1) in normalised coordinates,
// w = 1 / depth, affine in x along a row. Rows and columns to visit: the projected corners' bounds, or
// the whole image for a plane reaching behind the camera (each row is clipped at the camera plane).
struct QuadRows {
  Mat3 Minv;
  Vec3 step;  // (a w, b w, w) per pixel along a row
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  const vpCameraParameters* K = nullptr;

  QuadRows(const TexturedQuad& q, const vpCameraParameters& k, int width, int height) : K(&k) {
    const Vec3 c0 = q.corners_C[0];
    Mat3 M;
    M.col(0) = q.corners_C[1] - c0;
    M.col(1) = q.corners_C[3] - c0;
    M.col(2) = c0;
    Minv = M.inverse();
    step = Minv.col(0) / K->get_px();
    x0 = 0, x1 = width - 1, y0 = 0, y1 = height - 1;
    if (std::all_of(q.corners_C.begin(), q.corners_C.end(), [](const Vec3& p) { return p.z() > 1e-6; })) {
      double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
      for (const Vec3& p : q.corners_C) {
        const double u = K->get_px() * p.x() / p.z() + K->get_u0(), v = K->get_py() * p.y() / p.z() + K->get_v0();
        u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
      }
      x0 = std::max(x0, static_cast<int>(std::floor(u0))), x1 = std::min(x1, static_cast<int>(std::ceil(u1)));
      y0 = std::max(y0, static_cast<int>(std::floor(v0))), y1 = std::min(y1, static_cast<int>(std::ceil(v1)));
    }
  }
  /// Row y: (a w, b w, w) at x = 0 and the columns [xs, xe] whose pixel centres the quad covers (inside:
  /// w > 0, 0 <= a w <= w, 0 <= b w <= w); false: none.
  bool row(int y, Vec3& abw0, int& xs, int& xe) const {
    abw0 = Minv * Vec3(-K->get_u0() / K->get_px(), (y - K->get_v0()) / K->get_py(), 1.0);
    double lo = x0, hi = x1;
    clip_linear(abw0.z(), step.z(), lo, hi);
    clip_linear(abw0.x(), step.x(), lo, hi);
    clip_linear(abw0.z() - abw0.x(), step.z() - step.x(), lo, hi);
    clip_linear(abw0.y(), step.y(), lo, hi);
    clip_linear(abw0.z() - abw0.y(), step.z() - step.y(), lo, hi);
    if (!(lo <= hi)) return false;  // (before converting: an empty row's bounds may be far outside int)
    xs = static_cast<int>(std::ceil(lo)), xe = static_cast<int>(std::floor(hi));
    return xs <= xe;
  }
};

// Paints a planar quad through the homography from ideal pixels to texture coordinates (nearest texel).
// Each row is clipped to the quad exactly (the four edge conditions are linear in x along a row), and
// the texture coordinates are exact every kSpan pixels and linear in between (16.16 fixed point): over
// 32 pixels the perspective bends them by a few thousandths of a texel at 30 deg of tilt.
void fill_plane(vpImage<unsigned char>& I, const vpCameraParameters& K, const TexturedQuad& q) {
  constexpr int kSpan = 32;
  const GrayImage& t = *q.texture;
  const QuadRows rows(q, K, static_cast<int>(I.getWidth()), static_cast<int>(I.getHeight()));
  const Vec3& step = rows.step;
  const int tw = t.width, th = t.height, mx = tw - 1, my = th - 1;
  const double sa = static_cast<double>(tw) * q.repeat_x, sb = static_cast<double>(th) * q.repeat_y;  // texels across
  const std::uint8_t* __restrict tex = t.pixels.data();
  for (int y = rows.y0; y <= rows.y1; ++y) {
    Vec3 abw0;
    int xs = 0, xe = 0;
    if (!rows.row(y, abw0, xs, xe)) continue;
    // Texel coordinates at x in 1/65536 texel, inside the quad (so all between two of them are too); the
    // power-of-two texture repeats by masking.
    const auto texel = [&](int x) {
      const Vec3 abw = abw0 + x * step;
      const double fa = std::clamp(abw.x() / abw.z() * sa, 0.0, sa - 1e-6), fb = std::clamp(abw.y() / abw.z() * sb, 0.0, sb - 1e-6);
      return std::pair<std::int32_t, std::int32_t>(static_cast<std::int32_t>(fa * 65536), static_cast<std::int32_t>(fb * 65536));
    };
    unsigned char* __restrict row = I[y];
    auto [ta, tb] = texel(xs);
    for (int x = xs; x <= xe; x += kSpan) {
      const int n = std::min(kSpan, xe - x + 1);
      const auto [ua, ub] = texel(x + n - 1);
      const std::int32_t da = n > 1 ? (ua - ta) / (n - 1) : 0, db = n > 1 ? (ub - tb) / (n - 1) : 0;
      std::int32_t fa = ta, fb = tb;
      for (int i = 0; i < n; ++i, fa += da, fb += db) row[x + i] = tex[((fb >> 16) & my) * tw + ((fa >> 16) & mx)];
      if (x + n <= xe) std::tie(ta, tb) = texel(x + n);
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
  // Gaussian noise of unit sigma in units of 1/1024, drawn once; each frame reads it from a random offset,
  // scaled to the frame's sigma in 1/256 grey levels (kept for the last sigma asked for).
  std::vector<std::int16_t> noise;
  mutable std::vector<std::int16_t> noise_scaled;
  mutable double noise_scaled_sigma = -1;
  mutable std::vector<std::uint16_t> top, bottom;  // each pixel's 2x2 source neighbourhood (render's scratch)
  mutable vpImage<unsigned char> ideal;  // reused between frames (render is not reentrant per renderer)
  mutable std::vector<float> wbuf;        // 1 / depth of what is painted in `ideal` (0: nothing)

  /// The quads to draw, far to near (background planes first), culled; `bounds` gets the canvas box
  /// (u0, u1, v0, v1) of the parts' quads.
  std::vector<std::pair<double, const TexturedQuad*>> draw_order(const std::vector<TexturedQuad>& quads, double bounds[4]) const;
  /// A part's face into `ideal` through the z-buffer: each pixel whose centre the quad covers and where
  /// nothing nearer is painted gets the texture's bilinear value where its ray meets the quad (as
  /// vpImageSimulator paints it, at a fraction of its cost).
  void draw_face(const TexturedQuad& q, const vpCameraParameters& K0) const;
  /// The ideal canvas warped through the lens (bilinear) with the frame's noise.
  GrayImage warp(std::uint8_t background, double noise_sigma, std::mt19937& rng) const;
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
    // Weights in 1/256 (the far pixel's; the near one gets 256 minus it), so no division per pixel.
    m.wx[k] = static_cast<std::uint8_t>(std::min(255L, std::lround((m.mx[k] - x0) * 256)));
    m.wy[k] = static_cast<std::uint8_t>(std::min(255L, std::lround((m.my[k] - y0) * 256)));
  }
  std::mt19937 rng(12345);
  std::normal_distribution<double> g(0.0, 1024.0);
  m.noise.resize(1 << 20);
  for (auto& v : m.noise) v = static_cast<std::int16_t>(std::clamp(std::lround(g(rng)), -32000L, 32000L));
}

CameraRenderer::~CameraRenderer() = default;
CameraRenderer::CameraRenderer(CameraRenderer&&) noexcept = default;
const PinholeCamera& CameraRenderer::camera() const { return impl_->cam; }

std::vector<std::pair<double, const TexturedQuad*>> CameraRenderer::Impl::draw_order(const std::vector<TexturedQuad>& quads,
                                                                                    double bounds[4]) const {
  const Impl& m = *this;
  // Background planes first, then front faces entirely in front of the camera, far to near.
  std::vector<std::pair<double, const TexturedQuad*>> order;
  double zu0 = INFINITY, zu1 = -INFINITY, zv0 = INFINITY, zv1 = -INFINITY;  // canvas bounds of the parts' quads
  for (const TexturedQuad& q : quads) {
    if (!q.texture || q.texture->width < 2 || q.texture->height < 2) continue;
    if (q.background) {
      const auto pow2 = [](int v) { return (v & (v - 1)) == 0; };
      if (q.repeat_x < 1 || q.repeat_y < 1 || ((q.repeat_x > 1 || q.repeat_y > 1) && !(pow2(q.texture->width) && pow2(q.texture->height))) ||
          static_cast<double>(q.texture->width) * q.repeat_x >= 32768 || static_cast<double>(q.texture->height) * q.repeat_y >= 32768)
        throw std::invalid_argument("renderer: a repeated background texture needs power-of-two sides and under 32768 texels across");
    }
    int in_front = 0;
    Vec3 c = Vec3::Zero();
    for (const Vec3& p : q.corners_C) {
      in_front += p.z() > 0.01;
      c += 0.25 * p;
    }
    const Vec3 n = (q.corners_C[1] - q.corners_C[0]).cross(q.corners_C[3] - q.corners_C[0]);
    if (n.dot(c) <= 0 || in_front == 0 || (in_front < 4 && !q.background)) continue;
    // Off-canvas quads: skipped on their projected bounds.
    double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
    for (const Vec3& p : q.corners_C) {
      const double u = m.cam.intr.fx * p.x() / p.z() + m.cam.intr.cx + m.ox, v = m.cam.intr.fy * p.y() / p.z() + m.cam.intr.cy + m.oy;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    if (in_front == 4 && (u1 < 0 || v1 < 0 || u0 > m.iw || v0 > m.ih)) continue;
    order.emplace_back(q.background ? INFINITY : c.norm(), &q);
    if (!q.background) zu0 = std::min(zu0, u0), zu1 = std::max(zu1, u1), zv0 = std::min(zv0, v0), zv1 = std::max(zv1, v1);
  }
  bounds[0] = zu0, bounds[1] = zu1, bounds[2] = zv0, bounds[3] = zv1;
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  return order;
}

void CameraRenderer::Impl::draw_face(const TexturedQuad& q, const vpCameraParameters& K0) const {
  const Impl& m = *this;
  const GrayImage& t = *q.texture;
  // draw_order keeps only front faces wholly in front of the camera: M is regular, w > 0 on the quad.
  const QuadRows rows(q, K0, m.iw, m.ih);
  const Vec3& step = rows.step;
  const int tw = t.width, th = t.height;
  const double sa = tw, sb = th;
  const std::uint8_t* __restrict tex = t.pixels.data();
  for (int y = rows.y0; y <= rows.y1; ++y) {
    Vec3 abw0;
    int xs = 0, xe = 0;
    if (!rows.row(y, abw0, xs, xe)) continue;
    unsigned char* __restrict row = ideal[y];
    float* __restrict depth = m.wbuf.data() + static_cast<std::size_t>(y) * m.iw;
    for (int x = xs; x <= xe; ++x) {
      const Vec3 abw = abw0 + x * step;
      const float w = static_cast<float>(abw.z());
      if (!(w > depth[x])) continue;  // something nearer is already there
      depth[x] = w;
      // Texel centres at half-integers, bilinear between them, the edge texels held out to the quad's edge.
      const double fa = std::clamp(abw.x() / abw.z() * sa - 0.5, 0.0, sa - 1.0), fb = std::clamp(abw.y() / abw.z() * sb - 0.5, 0.0, sb - 1.0);
      const int ia = std::min(static_cast<int>(fa), tw - 2), ib = std::min(static_cast<int>(fb), th - 2);
      const int ka = static_cast<int>((fa - ia) * 256 + 0.5), kb = static_cast<int>((fb - ib) * 256 + 0.5);
      const std::uint8_t* p = tex + static_cast<std::size_t>(ib) * tw + ia;
      const int top = (p[0] << 8) + ka * (p[1] - p[0]), bottom = (p[tw] << 8) + ka * (p[tw + 1] - p[tw]);
      row[x] = static_cast<std::uint8_t>((((top << 8) + kb * (bottom - top)) + (1 << 15)) >> 16);
    }
  }
}

GrayImage CameraRenderer::Impl::warp(std::uint8_t background, double noise_sigma, std::mt19937& rng) const {
  const Impl& m = *this;
  GrayImage out(m.cam.width, m.cam.height, background);
  const int n = static_cast<int>(out.pixels.size());
  const std::size_t offset = std::uniform_int_distribution<std::size_t>(0, m.noise.size() - out.pixels.size() - 1)(rng);
  if (noise_sigma != m.noise_scaled_sigma) {
    // In 1/256 grey levels, clamped to +-128 grey levels (int16; the image is 0..255 anyway).
    const double scale = noise_sigma * 256.0 / 1024.0;
    m.noise_scaled.resize(m.noise.size());
    for (std::size_t k = 0; k < m.noise.size(); ++k)
      m.noise_scaled[k] = static_cast<std::int16_t>(std::clamp(std::lround(m.noise[k] * scale), -32767L, 32767L));
    m.noise_scaled_sigma = noise_sigma;
  }
  // Two passes: the 2x2 neighbourhood of every pixel's source point as two byte pairs, then the bilinear
  // blend and noise over contiguous arrays; measured twice as fast as one pass doing both. Plain pointers,
  // since uint8_t output may alias anything and would make the compiler reload every vector's data
  // pointer on each pixel.
  m.top.resize(out.pixels.size());
  m.bottom.resize(out.pixels.size());
  const unsigned char* __restrict src = ideal.bitmap;
  const std::int32_t* __restrict idx = m.idx.data();
  std::uint16_t* __restrict top = m.top.data();
  std::uint16_t* __restrict bottom = m.bottom.data();
  const int iw = m.iw;
  static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "a pair's low byte must be its left pixel");
  const std::uint16_t bg2 = static_cast<std::uint16_t>(background * 257);
  for (int k = 0; k < n; ++k) {
    if (idx[k] >= 0) {
      std::memcpy(top + k, src + idx[k], 2);
      std::memcpy(bottom + k, src + idx[k] + iw, 2);
    } else {
      top[k] = bottom[k] = bg2;
    }
  }
  const std::uint8_t* __restrict wx = m.wx.data();
  const std::uint8_t* __restrict wy = m.wy.data();
  const std::int16_t* __restrict noise = m.noise_scaled.data() + offset;
  std::uint8_t* __restrict dst = out.pixels.data();
  for (int k = 0; k < n; ++k) {
    const int p0 = top[k] & 255, p1 = top[k] >> 8, p2 = bottom[k] & 255, p3 = bottom[k] >> 8;
    const int ax = wx[k], ay = wy[k];
    // (256 - ax) p0 + ax p1 = 256 p0 + ax (p1 - p0), in 1/256 grey levels.
    const int t = (p0 << 8) + ax * (p1 - p0), b = (p2 << 8) + ax * (p3 - p2);
    const int val = ((((t << 8) + ay * (b - t)) >> 8) + 128 + noise[k]) >> 8;
    dst[k] = static_cast<std::uint8_t>(val < 0 ? 0 : val > 255 ? 255 : val);
  }
  return out;
}

GrayImage CameraRenderer::render(const std::vector<TexturedQuad>& quads, std::uint8_t background, double noise_sigma,
                                 std::mt19937& rng) const {
  const Impl& m = *impl_;
  vpImage<unsigned char>& ideal = m.ideal;
  if (ideal.getHeight() != static_cast<unsigned>(m.ih) || ideal.getWidth() != static_cast<unsigned>(m.iw))
    ideal.resize(static_cast<unsigned>(m.ih), static_cast<unsigned>(m.iw));
  std::fill(ideal.bitmap, ideal.bitmap + ideal.getSize(), background);
  // Faces meet at edges, where a painter's order by centroid fails: a z-buffer decides.
  m.wbuf.resize(static_cast<std::size_t>(m.ih) * m.iw);
  const vpCameraParameters K0(m.cam.intr.fx, m.cam.intr.fy, m.cam.intr.cx + m.ox, m.cam.intr.cy + m.oy);
  double bounds[4];
  const auto order = m.draw_order(quads, bounds);
  const double zu0 = bounds[0], zu1 = bounds[1], zv0 = bounds[2], zv1 = bounds[3];
  // The z-buffer matters only where the parts are drawn (not the belt): reset it there.
  if (zu0 <= zu1) {
    const int c0 = std::max(0, static_cast<int>(std::floor(zu0)) - 2), c1 = std::min(m.iw - 1, static_cast<int>(std::ceil(zu1)) + 2);
    const int r0 = std::max(0, static_cast<int>(std::floor(zv0)) - 2), r1 = std::min(m.ih - 1, static_cast<int>(std::ceil(zv1)) + 2);
    for (int r = r0; r <= r1; ++r) std::fill(m.wbuf.begin() + static_cast<std::ptrdiff_t>(r) * m.iw + c0, m.wbuf.begin() + static_cast<std::ptrdiff_t>(r) * m.iw + c1 + 1, 0.0f);
  }
  for (const auto& [depth, q] : order) {
    if (q->background) {
      fill_plane(ideal, K0, *q);
      continue;
    }
    m.draw_face(*q, K0);
  }
  return m.warp(background, noise_sigma, rng);
}

}  // namespace vgrip
