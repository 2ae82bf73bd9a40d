/**
 * @file conversions.h
 * @brief ROS <-> core conversions and input checks shared by the nodelets.
 *
 * Every check returns an empty string when the input is fine, else a one-line
 * description of the problem suitable for a throttled error.
 */
#pragma once

#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <string>

#include "composite_nav/camera_model.h"

namespace composite_nav {
namespace ros_conv {

/** Checks encoding (bgr8, rgb8, mono8, bgra8, rgba8), size, step and data length. */
std::string checkImage(const sensor_msgs::Image& msg);

/** Checks K (fx, fy > 0, all finite), size > 0, D finite, distortion_model one of
 *  plumb_bob, rational_polynomial, equidistant or empty (empty: D all zero or absent),
 *  and D's length the model's (5, 8, 4). */
std::string checkCameraInfo(const sensor_msgs::CameraInfo& msg);

/**
 * Copies intrinsics (K, not P), size, distortion_model and D from camera_info; the
 * mounting is kept. The vision pipeline then undistorts the raw image onto K when D is
 * non-zero (vision.h), so pair this with the raw image; pair an image_rect with a
 * camera_info whose D is zero. An empty distortion_model gives DistortionModel::None with
 * an empty D. Call checkCameraInfo first.
 */
void applyCameraInfo(const sensor_msgs::CameraInfo& msg, CameraModel* cam);

}  // namespace ros_conv
}  // namespace composite_nav
