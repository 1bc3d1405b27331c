// Image synthesis for the simulated cameras: textured planar quads (AprilTags, part faces, the belt)
// drawn by ViSP's vpImageSimulator in an ideal pinhole image, then warped through vgrip's full camera
// model (Plumb Bob distortion, skew) and given Gaussian noise. Faces are culled here and drawn one at a
// time through ViSP's z-buffer, since ViSP 3.5's list renderer crashes on back-facing planes.
#pragma once

#include <array>
#include <memory>
#include <random>
#include <vector>

#include "vgrip/camera/camera.hpp"
#include "vgrip/camera/image.hpp"

namespace vgrip {

/// A planar textured rectangle. corners_C[0..3] are the 3D points (camera frame) of the texture's
/// top-left, top-right, bottom-right and bottom-left *edges* (not texel centres).
struct TexturedQuad {
  std::array<Vec3, 4> corners_C;
  std::shared_ptr<const GrayImage> texture;
  /// Draw with vgrip's own homography fill instead of vpImageSimulator: for large background planes
  /// (the belt), where ViSP's per-pixel triangle tests would dominate the frame time. Background quads are
  /// drawn before all others, and may reach behind the camera (clipped exactly at its plane).
  bool background = false;
  /// Background quads: the texture repeats this many times along its width and height over the quad
  /// (its sides must then be powers of two).
  int repeat_x = 1, repeat_y = 1;
};


/// Texture of a chessboard of cols x rows inner corners with a white margin of one square all round:
/// (cols + 3) x (rows + 3) squares of px_per_square pixels; the square diagonally before corner 0 is dark.
std::shared_ptr<const GrayImage> chessboard_texture(int cols, int rows, int px_per_square = 16);
/// That texture on the board seen from camera C (X_CT): inner corner i at (i % cols, i / cols) * square in
/// the board's frame T, as calibration datasets number them; drawn when seen from its front, T's -z side
/// (T's z points into the board, as for tags).
TexturedQuad chessboard_quad(int cols, int rows, double square, const Transform& X_CT, std::shared_ptr<const GrayImage> texture);

class CameraRenderer {
 public:
  /// Precomputes the distortion warp of this camera (one undistortion per output pixel). One renderer
  /// draws one frame at a time (it reuses its canvas); give each thread its own.
  explicit CameraRenderer(const PinholeCamera& cam);
  ~CameraRenderer();
  CameraRenderer(CameraRenderer&&) noexcept;
  /// Renders the quads over a uniform background, then adds N(0, noise_sigma) per pixel (rounded, clamped;
  /// the noise is read from a 1 Mi-sample Gaussian table at a random offset per frame, which is what makes
  /// rendering fast enough to run the cell ten times faster than real time).
  GrayImage render(const std::vector<TexturedQuad>& quads, std::uint8_t background, double noise_sigma,
                   std::mt19937& rng) const;
  const PinholeCamera& camera() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vgrip
