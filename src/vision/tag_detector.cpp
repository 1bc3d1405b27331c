#include "vgrip/vision/tag_detector.hpp"

#include <visp3/core/vpImage.h>
#include <visp3/detection/vpDetectorAprilTag.h>

namespace vgrip {

struct TagDetector::Impl {
  vpDetectorAprilTag det{vpDetectorAprilTag::TAG_36h11};
  vpImage<unsigned char> I;
};

TagDetector::TagDetector(const TagDetectorConfig& cfg) : impl_(std::make_unique<Impl>()), cfg_(cfg) {
  impl_->det.setAprilTagQuadDecimate(cfg.quad_decimate);
  impl_->det.setAprilTagNbThreads(cfg.threads);
  impl_->det.setAprilTagRefineEdges(cfg.refine_edges);
  impl_->det.setAprilTagDecodeSharpening(cfg.decode_sharpening);
}

TagDetector::~TagDetector() = default;

std::vector<TagDetection> TagDetector::detect(const GrayImage& img) {
  std::vector<TagDetection> out;
  if (img.width <= 0 || img.height <= 0 || img.pixels.size() != static_cast<std::size_t>(img.width) * img.height)
    return out;
  vpImage<unsigned char>& I = impl_->I;
  if (I.getWidth() != static_cast<unsigned>(img.width) || I.getHeight() != static_cast<unsigned>(img.height))
    I.resize(static_cast<unsigned>(img.height), static_cast<unsigned>(img.width));
  std::copy(img.pixels.begin(), img.pixels.end(), I.bitmap);
  impl_->det.detect(I);
  const std::vector<int> ids = impl_->det.getTagsId();
  for (std::size_t i = 0; i < impl_->det.getNbObjects(); ++i) {
    const std::vector<vpImagePoint> p = impl_->det.getPolygon(i);
    if (p.size() != 4) continue;
    TagDetection d;
    d.id = ids[i];
    // ViSP gives the corners counter-clockwise from the printed face's bottom-left; vgrip's order is
    // top-left, top-right, bottom-right, bottom-left. The detector's +0.5 px offset is removed.
    static const int kOrder[4] = {3, 2, 1, 0};
    double side = INFINITY;
    for (int k = 0; k < 4; ++k) {
      const vpImagePoint& q = p[static_cast<std::size_t>(kOrder[k])];
      d.corners[static_cast<std::size_t>(k)] = Vec2(q.get_u() - 0.5, q.get_v() - 0.5);
    }
    bool inside = true;
    for (int k = 0; k < 4; ++k) {
      side = std::min(side, (d.corners[k] - d.corners[(k + 1) % 4]).norm());
      const Vec2& c = d.corners[k];
      inside = inside && c.x() >= cfg_.border_margin_px && c.y() >= cfg_.border_margin_px &&
               c.x() <= img.width - 1 - cfg_.border_margin_px && c.y() <= img.height - 1 - cfg_.border_margin_px;
    }
    // The detector extrapolates the corners of a tag cut by the image edge: such detections are wrong.
    if (side < cfg_.min_side_px || !inside) continue;
    out.push_back(d);
  }
  return out;
}

}  // namespace vgrip
