// Model-based tracking of the box part in both cameras at once: ViSP's vpMbGenericTracker (moving
// edges, and KLT points on textured faces if asked; two cameras tied by the rig's X_C1C2), on images undistorted through vgrip's 5-coefficient
// lens model (ViSP's own is radial only). Started from a tag pose; at conveyor speeds the part moves
// farther in a frame than the edge search reaches, so each frame is seeded with a predicted pose. The
// track is declared lost on its projection error (ViSP's covariance under-reports), never silently kept.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vgrip/camera/image.hpp"
#include "vgrip/stereo/stereo.hpp"

namespace vgrip {

struct ModelTrackerConfig {
  int edge_range_px = 8;                  ///< how far each moving edge is searched along its normal
  int edge_step_px = 4;                   ///< between moving-edge sites along the model's edges
  double max_projection_error_deg = 30;  ///< above it (ViSP's measure, 0-90 deg) the track is lost
  bool klt = false;                       ///< also KLT points on the faces, where they carry texture
  /// A ViSP tracker settings file (mbt/cube.xml): its moving-edge, KLT, face-visibility and clipping
  /// settings replace vgrip's (edge_range_px, edge_step_px above); its <camera> is not used (the camera
  /// given to the tracker is).
  std::string visp_settings;
};

/// A model edge drawn at a pose: its two ends in the image (ideal pixels of the tracker's camera).
struct ModelLine {
  Vec2 a, b;
};

struct ModelTrack {
  Transform X_C1W;                  ///< the part in camera 1
  double projection_error_deg = 0;  ///< how well the model's edges sit on the image's (ViSP)
};

class ModelTracker {
 public:
  /// box_size: the part's edges along its x, y, z (W at the box's centre). Throws std::invalid_argument
  /// on a bad rig or size.
  ModelTracker(const StereoRig& rig, const Vec3& box_size, const ModelTrackerConfig& cfg = {});
  /// One camera and a model in ViSP's .cao format (points, faces from points, lines, in metres, W the
  /// model's own frame). std::runtime_error naming the file when ViSP cannot read the model or settings.
  ModelTracker(const PinholeCamera& cam, const std::string& cao_path, const ModelTrackerConfig& cfg = {});
  /// Both cameras of rig and a ViSP .cao model.
  ModelTracker(const StereoRig& rig, const std::string& cao_path, const ModelTrackerConfig& cfg = {});
  ~ModelTracker();
  ModelTracker(const ModelTracker&) = delete;
  ModelTracker& operator=(const ModelTracker&) = delete;

  /// (Re)starts the track at X_C1W (a tag pose) on this stereo pair (distorted, as the cameras give them).
  void init(const GrayImage& c1, const GrayImage& c2, const Transform& X_C1W);
  /// One stereo pair: the edges are searched around `seed` (the predicted pose) or, without one, around
  /// the last pose. nullopt, and not tracking any more, when the track is lost; last_error() says why.
  /// Images of another size than the rig's cameras throw std::invalid_argument.
  std::optional<ModelTrack> track(const GrayImage& c1, const GrayImage& c2, const std::optional<Transform>& seed);
  /// The same with one camera (the tracker made with one); std::logic_error on a stereo tracker.
  void init(const GrayImage& c1, const Transform& X_C1W);
  std::optional<ModelTrack> track(const GrayImage& c1, const std::optional<Transform>& seed);
  /// The model's visible edges at X_C1W in camera 1, for drawing.
  std::vector<ModelLine> model_lines(const Transform& X_C1W) const;
  /// Ends the track (the next one starts with init()).
  void stop();
  bool tracking() const;
  const std::string& last_error() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vgrip
