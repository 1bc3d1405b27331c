// Recorded images read one by one, as `vgrip track` (and later a camera node) takes them: a printf
// pattern (`DIR/image%04d.pgm`: frames numbered from --first on, up to --last or the first missing
// file), a folder (its image files, sorted), a glob (`DIR/*.png`, sorted) or a video file (OpenCV's
// VideoCapture). Each frame comes as an 8-bit grey image with its number: the one substituted into the
// pattern, else its 0-based index.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "vgrip/camera/image.hpp"

namespace vgrip {

/// One image file as an 8-bit grey image (colour converted, deeper images scaled down); std::runtime_error
/// naming the file when it cannot be read as an image.
GrayImage read_gray_image(const std::string& path);

struct SequenceFrame {
  int number = 0;
  std::string name;  ///< the file (or "VIDEO#index")
  GrayImage image;
};

class ImageSequence {
 public:
  /// std::runtime_error when the source names nothing readable (no file matching, a video that does not open).
  /// last < 0: to the end.
  explicit ImageSequence(const std::string& source, int first = 0, int last = -1);
  ~ImageSequence();
  /// The next frame; nullopt at the end. A file that is there but cannot be read as an image throws
  /// std::runtime_error naming it.
  std::optional<SequenceFrame> next();
  const std::string& kind() const;  ///< "pattern", "folder", "glob" or "video"

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vgrip
