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

/// ViSP's camera model holds no skew and one radial coefficient each way: kud (ideal -> distorted,
/// u = u0 + px x (1 + kud r^2)) and kdu (distorted -> ideal). This fits both to a Plumb Bob camera
/// over a grid across the image and says what the fit leaves (px, in the image).
struct VispDistortionFit {
  double kud = 0, kdu = 0;
  double kud_rms_px = 0, kud_max_px = 0;  ///< ViSP's projection against the Plumb Bob one
  double kdu_rms_px = 0, kdu_max_px = 0;  ///< ViSP's undistortion against the Plumb Bob one (px of the ideal image)
};
VispDistortionFit fit_visp_distortion(const PinholeCamera& cam);

/// Writes ViSP's camera XML (vpXmlParserCamera): perspectiveProjWithoutDistortion when the camera has no
/// distortion, else perspectiveProjWithDistortion with the fitted kud/kdu. Refuses (std::runtime_error
/// with the reason, nothing written) a camera with skew, or one whose fit leaves more than max_fit_px.
VispDistortionFit save_camera_visp(const PinholeCamera& cam, const std::string& path, const std::string& camera_name = "Camera",
                                   double max_fit_px = 0.5);

/// Reads ViSP's camera XML (the camera named camera_name, or the first) or the <camera> block of a ViSP
/// tracker's settings (mbt/cube.xml): px, py, u0, v0 and, with distortion, kud as k1. Their image size
/// where the file has one, else 0 x 0 (the caller takes it from the images). std::runtime_error naming
/// the file and what is missing.
PinholeCamera load_camera_visp(const std::string& path, const std::string& camera_name = "");

/// Picks the reader by content: ROS files have "distortion_model", ViSP files a <camera> block,
/// OpenCV files "camera_matrix" with "!!opencv-matrix" or an XML root.
PinholeCamera load_camera(const std::string& path);

}  // namespace vgrip
