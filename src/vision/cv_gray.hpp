// An OpenCV image as vgrip's 8-bit grey image (colour converted, deeper images scaled down): shared by
// the image sequences and the camera sources.
#pragma once

#include <opencv2/core.hpp>

#include "vgrip/camera/image.hpp"

namespace vgrip {

GrayImage gray_from_mat(const cv::Mat& m);

}  // namespace vgrip
