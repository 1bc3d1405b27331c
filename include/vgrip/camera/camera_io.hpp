// Camera files: OpenCV FileStorage YAML (camera_matrix, distortion_coefficients, image_width,
// image_height) and ROS camera_info YAML (plumb_bob), read and written.
#pragma once

#include <string>

#include "vgrip/camera/camera.hpp"

namespace vgrip {

/// Reads an OpenCV FileStorage YAML/XML camera file. Throws std::runtime_error naming the file
/// and the missing or malformed key.
PinholeCamera load_camera_opencv(const std::string& path);
void save_camera_opencv(const PinholeCamera& cam, const std::string& path);

/// Reads a ROS camera_info YAML (camera_matrix, distortion_model plumb_bob, distortion_coefficients).
PinholeCamera load_camera_ros(const std::string& path);
void save_camera_ros(const PinholeCamera& cam, const std::string& path, const std::string& camera_name = "camera");

/// Picks the reader by content: ROS files have "distortion_model", OpenCV files "camera_matrix" with
/// "!!opencv-matrix" or an XML root.
PinholeCamera load_camera(const std::string& path);

}  // namespace vgrip
