// KUKA frame text {X 1200.5, Y -30, Z 850, A 90, B 0, C 180}: millimetres and degrees at the
// vendor edge, converted to a Transform in metres and radians inside.
#pragma once

#include <string>

#include "vgrip/geometry/rotation.hpp"

namespace vgrip {

/// A KUKA FRAME as the pendant shows it: x, y, z in mm, A, B, C in deg (R = Rz(A) Ry(B) Rx(C)).
struct KukaFrame {
  double x_mm = 0, y_mm = 0, z_mm = 0, a_deg = 0, b_deg = 0, c_deg = 0;
};

/// Parses "{X 1200.5, Y -30, Z 850, A 90, B 0, C 180}". Keys may come in any order, case-insensitive,
/// each of X Y Z A B C exactly once; an optional type prefix ("FRAME", "E6POS:" ...) and the E6POS
/// extras S, T, E1..E6 are accepted and ignored. Throws std::invalid_argument naming the problem.
KukaFrame parse_kuka_frame(const std::string& text);

/// Formats as "{X 1200.5, Y -30, Z 850, A 90, B 0, C 180}" with up to `decimals` decimals.
std::string format_kuka_frame(const KukaFrame& f, int decimals = 4);

/// SI transform of a KUKA frame.
Transform transform_from_kuka(const KukaFrame& f);

/// KUKA frame of a transform, with the |B| <= 90 deg solution (EulerSolutions::solutions[0]).
KukaFrame kuka_from_transform(const Transform& X, bool* gimbal_lock = nullptr);

}  // namespace vgrip
