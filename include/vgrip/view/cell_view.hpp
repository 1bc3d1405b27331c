// The page's view of the cell's description (what the bus carries only in cell_t: the arm's geometry, the
// cameras and their hand-eye frames, the tool frame, the taught grip on the part, the part's size, the belt):
// its JSON, which every page gets when it connects and when it changes, and the fixed views of the page.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "vgrip/geometry/transform.hpp"
#include "vgrip/msgs/cell.hpp"

namespace vgrip::view {

/// The cell's description (msgs/cell.hpp): from the bus's cell_t, or from a cell's files.
using CellView = msgs::CellDescription;
using CameraView = msgs::CellCamera;
using BeltView = msgs::CellBelt;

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
