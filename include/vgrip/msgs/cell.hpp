// The cell's description for a viewer (cell_t on VGRIP_CELL): what the bus carries nowhere else. The
// planner publishes it once a second; `vgrip view` draws with it (or with the same read from a cell's files).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "vgrip/camera/camera.hpp"
#include "vgrip/geometry/transform.hpp"
#include "vgrip/robot/arm_model.hpp"

namespace vgrip {
struct cell_t;
}

namespace vgrip::msgs {

struct CellBelt {
  Vec3 centre = Vec3::Zero();      ///< centre of the top surface, robot base
  Vec3 direction = Vec3::UnitY();  ///< forward, horizontal unit vector
  double length = 4.0, width = 0.6;
};

struct CellCamera {
  PinholeCamera cam;  ///< its size and intrinsics (a viewer draws no distortion)
  Transform X_FC = Transform::Identity();
};

struct CellDescription {
  ArmGeometry arm;
  std::vector<CellCamera> cameras;          ///< camera 1 first
  Transform X_FG = Transform::Identity();   ///< gripper TCP in the flange
  std::optional<Transform> X_WGb, X_WGa;    ///< taught before- and after-grip, in the part frame
  int symmetry = 1;                         ///< the grip is the same turned by 1/symmetry of a turn about the part's z
  Vec3 part_size = Vec3(0.2, 0.15, 0.1);    ///< the part's box, m (W at its centre)
  std::optional<CellBelt> belt;
  bool operator==(const CellDescription& o) const;
  bool operator!=(const CellDescription& o) const { return !(*this == o); }
};

/// At most this many cameras in a cell_t.
constexpr int kMaxCellCameras = 8;

cell_t to_lcm(const CellDescription& c, std::int64_t utime, std::int64_t seq);
/// The description of a cell_t that validate() passed.
CellDescription from_lcm(const cell_t& m);

}  // namespace vgrip::msgs
