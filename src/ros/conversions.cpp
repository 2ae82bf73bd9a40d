#include "composite_nav/ros/conversions.h"

#include <sensor_msgs/image_encodings.h>

#include <cmath>
#include <sstream>

namespace composite_nav {
namespace ros_conv {

std::string checkImage(const sensor_msgs::Image& msg) {
  namespace enc = sensor_msgs::image_encodings;
  int channels = 0;
  if (msg.encoding == enc::BGR8 || msg.encoding == enc::RGB8)
    channels = 3;
  else if (msg.encoding == enc::MONO8)
    channels = 1;
  else if (msg.encoding == enc::BGRA8 || msg.encoding == enc::RGBA8)
    channels = 4;
  else
    return "unsupported image encoding '" + msg.encoding + "' (need bgr8, rgb8, mono8, bgra8 or rgba8)";
  std::ostringstream os;
  if (msg.width == 0 || msg.height == 0) {
    os << "image has zero size (" << msg.width << "x" << msg.height << ")";
    return os.str();
  }
  if (msg.step < msg.width * static_cast<uint32_t>(channels)) {
    os << "image step " << msg.step << " is smaller than width*channels = " << msg.width * channels;
    return os.str();
  }
  if (static_cast<size_t>(msg.step) * msg.height != msg.data.size()) {
    os << "image step*height = " << static_cast<size_t>(msg.step) * msg.height << " does not match data size "
       << msg.data.size();
    return os.str();
  }
  return "";
}

std::string checkCameraInfo(const sensor_msgs::CameraInfo& msg) {
  for (double k : msg.K)
    if (!std::isfinite(k)) return "camera_info K has a non-finite entry";
  if (!(msg.K[0] > 0) || !(msg.K[4] > 0)) return "camera_info K has fx or fy <= 0 (uncalibrated camera?)";
  if (msg.width == 0 || msg.height == 0) return "camera_info has zero width or height";
  for (double d : msg.D)
    if (!std::isfinite(d)) return "camera_info D has a non-finite entry";
  const auto model = parseDistortionModel(msg.distortion_model);
  if (!model)
    return "camera_info distortion_model '" + msg.distortion_model +
           "' is not supported (need plumb_bob, rational_polynomial, equidistant or empty)";
  std::ostringstream os;
  if (*model == DistortionModel::None) {
    // An empty model is how an uncalibrated lens is published; coefficients without a
    // model cannot be interpreted, so only zeros are accepted there.
    for (double d : msg.D)
      if (d != 0.0) return "camera_info D is non-zero but distortion_model is empty";
  } else if (msg.D.size() != distortionCoefficientCount(*model)) {
    os << "camera_info D has " << msg.D.size() << " coefficients, distortion_model " << msg.distortion_model
       << " needs " << distortionCoefficientCount(*model);
    return os.str();
  }
  return "";
}

void applyCameraInfo(const sensor_msgs::CameraInfo& msg, CameraModel* cam) {
  cam->fx = msg.K[0];
  cam->fy = msg.K[4];
  cam->cx = msg.K[2];
  cam->cy = msg.K[5];
  cam->width = static_cast<int>(msg.width);
  cam->height = static_cast<int>(msg.height);
  // An unknown model leaves the camera without distortion; checkCameraInfo rejects such
  // a message before it gets here.
  const DistortionModel model = parseDistortionModel(msg.distortion_model).value_or(DistortionModel::None);
  cam->distortion_model = model;
  if (model == DistortionModel::None)
    cam->D.clear();  // zeros (the only coefficients checkCameraInfo accepts here) mean none
  else
    cam->D.assign(msg.D.begin(), msg.D.end());
}

}  // namespace ros_conv
}  // namespace composite_nav
