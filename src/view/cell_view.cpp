#include "vgrip/view/cell_view.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "page_json.hpp"

namespace vgrip::view {

namespace {
using nlohmann::json;
}  // namespace

std::vector<ViewPreset> view_presets(const CellView& cell) {
  // overview: the overview video's viewpoint (demo_drawing.cpp), from across the belt, in front of the robot
  // and to its right; its vertical field of view is the video camera's (f = 0.9 width at 4:3).
  const double fov_y = 2 * std::atan(0.5 * 480 / (0.9 * 640)) * 180 / M_PI;
  std::vector<ViewPreset> v{{"overview", Vec3(3.6, -2.4, 2.4), Vec3(0.8, 0.2, 0.6), Vec3::UnitZ(), fov_y}};
  if (!cell.cameras.empty()) {
    const CameraView& c = cell.cameras[0];
    const double f = c.cam.height > 0 ? 2 * std::atan(0.5 * c.cam.height / c.cam.intr.fy) * 180 / M_PI : 50;
    v.push_back({"camera1", c.X_FC.translation(), c.X_FC * Vec3(0, 0, 1), c.X_FC.linear() * Vec3(0, -1, 0), f});
  }
  // Beside the gripper, looking at its TCP from 0.6 m back along the flange's -z and 0.4 m aside.
  v.push_back({"gripper", cell.X_FG * Vec3(0.4, 0.3, -0.6), cell.X_FG.translation(), cell.X_FG.linear() * Vec3(0, 0, -1), 50});
  return v;
}

std::optional<Vec2> project_preset(const ViewPreset& v, int width, int height, const Vec3& p_R) {
  // three.js: the camera looks down its -z, y up (Object3D.lookAt with camera.up).
  const Vec3 back = (v.eye - v.at).normalized();
  const Vec3 x = v.up.cross(back).normalized();
  const Vec3 y = back.cross(x);
  const Vec3 d = p_R - v.eye;
  const double xc = x.dot(d), yc = y.dot(d), zc = back.dot(d);
  if (zc >= -1e-6) return std::nullopt;
  const double t = std::tan(0.5 * v.fov_y_deg * M_PI / 180);
  const double aspect = static_cast<double>(width) / height;
  const double ndc_x = xc / (-zc * t * aspect), ndc_y = yc / (-zc * t);
  return Vec2(0.5 * (ndc_x + 1) * width, 0.5 * (1 - ndc_y) * height);
}

std::string cell_json(const CellView& cell) {
  json cams = json::array();
  for (const CameraView& c : cell.cameras)
    cams.push_back({{"width", c.cam.width}, {"height", c.cam.height}, {"fx", c.cam.intr.fx}, {"fy", c.cam.intr.fy},
                    {"cx", c.cam.intr.cx}, {"cy", c.cam.intr.cy}, {"X_FC", mat16(c.X_FC)}});
  json presets = json::array();
  for (const ViewPreset& p : view_presets(cell))
    presets.push_back({{"name", p.name}, {"eye", vec3(p.eye)}, {"at", vec3(p.at)}, {"up", vec3(p.up)}, {"fov_y_deg", p.fov_y_deg},
                       {"follows", p.name == "overview" ? "" : "flange"}});
  json j = {{"type", "cell"}, {"cameras", cams}, {"X_FG", mat16(cell.X_FG)}, {"part_size", vec3(cell.part_size)},
            {"presets", presets}};
  if (cell.X_WGb) j["X_WGb"] = mat16(*cell.X_WGb);
  if (cell.X_WGa) j["X_WGa"] = mat16(*cell.X_WGa);
  if (cell.belt)
    j["belt"] = {{"centre", vec3(cell.belt->centre)}, {"direction", vec3(cell.belt->direction)}, {"length", cell.belt->length},
                 {"width", cell.belt->width}};
  return j.dump();
}

}  // namespace vgrip::view
