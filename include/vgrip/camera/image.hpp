// An 8-bit grayscale image, row-major, stride = width: what cameras deliver and the tracker reads.
#pragma once

#include <cstdint>
#include <vector>

namespace vgrip {

struct GrayImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  ///< width * height bytes

  GrayImage() = default;
  GrayImage(int w, int h, std::uint8_t value = 0)
      : width(w), height(h), pixels(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), value) {}
  std::uint8_t& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  std::uint8_t at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
  /// Bilinear sample at (x, y) in pixel coordinates (pixel centres at integers); `outside` beyond the image.
  double sample(double x, double y, double outside) const;
};

}  // namespace vgrip
