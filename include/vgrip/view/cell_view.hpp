// What the viewer draws that the bus does not carry: the arm's geometry, the cameras and their hand-eye
// frames, the gripper's tool frame, the taught before- and after-grip poses on the part, the part's size
// and, where known, the belt. `vgrip view --cell DIR` fills it from a cell's files; the page gets it once
// per connection (cell_json) and draws every scene frame with it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "vgrip/camera/camera.hpp"
#include "vgrip/geometry/transform.hpp"
#include "vgrip/robot/arm_model.hpp"

namespace vgrip::view {

struct BeltView {
  Vec3 centre = Vec3::Zero();     ///< centre of the top surface, robot base
  Vec3 direction = Vec3::UnitY();  ///< forward, horizontal unit vector
  double length = 4.0, width = 0.6;
};

struct CameraView {
  PinholeCamera cam;
  Transform X_FC = Transform::Identity();
};

struct CellView {
  ArmGeometry arm;
  std::vector<CameraView> cameras;             ///< camera 1 first
  Transform X_FG = Transform::Identity();      ///< gripper TCP in the flange
  std::optional<Transform> X_WGb, X_WGa;       ///< taught before- and after-grip, in the part frame
  Vec3 part_size = Vec3(0.2, 0.15, 0.1);       ///< the part's box, m (W at its centre)
  std::optional<BeltView> belt;
};

/// A camera of the page's 3D view (a three.js PerspectiveCamera looking from eye at at, up as given).
struct ViewPreset {
  std::string name;
  Vec3 eye = Vec3::Zero(), at = Vec3::UnitX(), up = Vec3::UnitZ();
  double fov_y_deg = 45;
};

/// "overview" (the whole cell from across the belt, the overview video's viewpoint), "camera1" and
/// "gripper" (these two follow the flange; eye and at are in the flange frame).
std::vector<ViewPreset> view_presets(const CellView& cell);
/// Where a point of the robot base lands on a page of width x height pixels seen through a fixed preset
/// (the page's own projection; pixel (0,0) is the top-left corner). nullopt behind the eye.
std::optional<Vec2> project_preset(const ViewPreset& v, int width, int height, const Vec3& p_R);

/// The cell as JSON for the page ({"type":"cell", ...}).
std::string cell_json(const CellView& cell);

}  // namespace vgrip::view
