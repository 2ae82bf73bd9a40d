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

/** Checks K (fx, fy > 0, all finite), size > 0. */
std::string checkCameraInfo(const sensor_msgs::CameraInfo& msg);

/** Copies intrinsics and size from camera_info (K, not P: the pipeline expects a
 *  rectified image when distortion is non-zero, see README). Mounting is kept. */
void applyCameraInfo(const sensor_msgs::CameraInfo& msg, CameraModel* cam);

}  // namespace ros_conv
}  // namespace composite_nav
