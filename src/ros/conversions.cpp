#include "composite_nav/ros/conversions.h"

#include <sensor_msgs/image_encodings.h>

#include <cmath>
#include <sstream>

namespace composite_nav {
namespace ros_conv {

InputProblem checkImage(const sensor_msgs::Image& msg) {
  namespace enc = sensor_msgs::image_encodings;
  int channels = 0;
  if (msg.encoding == enc::BGR8 || msg.encoding == enc::RGB8)
    channels = 3;
  else if (msg.encoding == enc::MONO8)
    channels = 1;
  else if (msg.encoding == enc::BGRA8 || msg.encoding == enc::RGBA8)
    channels = 4;
  else
    return {"unsupported encoding", "'" + msg.encoding + "' (need bgr8, rgb8, mono8, bgra8 or rgba8)"};
  if (msg.width == 0 || msg.height == 0) return {"zero size", joined(msg.width, "x", msg.height)};
  if (msg.step < msg.width * static_cast<uint32_t>(channels))
    return {"step smaller than width x channels", joined("step ", msg.step, ", width*channels ", msg.width * channels)};
  if (static_cast<size_t>(msg.step) * msg.height != msg.data.size())
    return {"data size not step x height",
            joined("step*height = ", static_cast<size_t>(msg.step) * msg.height, ", data size ", msg.data.size())};
  return {};
}

InputProblem checkCameraInfo(const sensor_msgs::CameraInfo& msg) {
  // Causes are fixed phrases; the detail names camera_info, the field and the value.
  for (int i = 0; i < 9; ++i)
    if (!std::isfinite(msg.K[i])) return {"K has a non-finite entry", joined("camera_info K[", i, "] = ", msg.K[i])};
  if (!(msg.K[0] > 0) || !(msg.K[4] > 0))
    return {"fx or fy <= 0", joined("camera_info fx = ", msg.K[0], ", fy = ", msg.K[4], " (uncalibrated camera?)")};
  if (msg.width == 0 || msg.height == 0)
    return {"zero width or height", joined("camera_info ", msg.width, "x", msg.height)};
  // Beyond these no pixel of the frame images the floor at a usable angle, and the
  // homography built from them loses its precision (fx = 1e300 passed every other check and
  // made every later frame invalid).
  const double w = msg.width, h = msg.height;
  const struct {
    const char* name;
    double value, lo, hi;
    bool open_lo;
    const char* cause;
  } bounds[] = {
      {"fx", msg.K[0], 0.0, 100.0 * w, true, "fx outside (0, 100 x width]"},
      {"fy", msg.K[4], 0.0, 100.0 * w, true, "fy outside (0, 100 x width]"},
      {"cx", msg.K[2], -w, 2.0 * w, false, "cx outside [-width, 2 x width]"},
      {"cy", msg.K[5], -h, 2.0 * h, false, "cy outside [-height, 2 x height]"},
  };
  for (const auto& b : bounds)
    if (!(b.value <= b.hi && (b.open_lo ? b.value > b.lo : b.value >= b.lo)))
      return {b.cause, joined("camera_info ", b.name, " = ", b.value, " (", msg.width, "x", msg.height, " image: allowed ",
                           b.open_lo ? "(" : "[", b.lo, ", ", b.hi, "])")};
  for (size_t i = 0; i < msg.D.size(); ++i)
    if (!std::isfinite(msg.D[i])) return {"D has a non-finite entry", joined("camera_info D[", i, "] = ", msg.D[i])};
  const auto model = parseDistortionModel(msg.distortion_model);
  if (!model)
    return {"distortion_model not supported", "camera_info distortion_model '" + msg.distortion_model +
                                                  "' (need plumb_bob, rational_polynomial, equidistant or empty)"};
  if (*model == DistortionModel::None) {
    // An empty model is how an uncalibrated lens is published; coefficients without a
    // model cannot be interpreted, so only zeros are accepted there.
    for (double d : msg.D)
      if (d != 0.0) return {"D non-zero without distortion_model", "camera_info D is non-zero, distortion_model empty"};
  } else if (msg.D.size() != distortionCoefficientCount(*model)) {
    return {"D length does not fit distortion_model", joined("camera_info D has ", msg.D.size(), " coefficients, ",
                                                          msg.distortion_model, " needs ",
                                                          distortionCoefficientCount(*model))};
  }
  return {};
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

InputProblem StampGate::check(const ros::Time& stamp, double now) const {
  if (stamp.isZero()) return {"zero stamp", "(an unstamped driver?)"};
  if (stamp.toSec() > now + kFutureStampTolerance)
    return {"stamp in the future", joined(std::fixed, "stamp ", stamp.toSec(), ", now ", now)};
  if (!last_.isZero() && stamp < last_)
    return {"stamp older than the last", joined(std::fixed, "stamp ", stamp.toSec(), ", last ", last_.toSec())};
  if (refuse_equal_ && !last_.isZero() && stamp == last_)
    return {"stamp equal to the last", joined(std::fixed, "stamp ", stamp.toSec(), " (a duplicated message)")};
  return {};
}

CauseCounter::Added CauseCounter::add(const std::string& cause, double now) {
  const std::string key = (counts_.count(cause) || counts_.size() < kMaxCauses) ? cause : std::string(kOtherCauses);
  const uint64_t n = ++counts_[key];
  ++total_;
  auto it = last_log_.find(key);
  // A clock that went back counts as the period having passed.
  if (it != last_log_.end() && now >= it->second && now - it->second < period_) return {false, n};
  last_log_[key] = now;
  return {true, n};
}

uint64_t CauseCounter::count(const std::string& cause) const {
  const auto it = counts_.find(cause);
  return it == counts_.end() ? 0 : it->second;
}

}  // namespace ros_conv
}  // namespace composite_nav
