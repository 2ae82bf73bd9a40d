/**
 * @file conversions.h
 * @brief ROS <-> core conversions and input checks shared by the nodelets.
 *
 * Every check returns an InputProblem: empty when the input is fine, else a fixed cause
 * (which keys the per-cause log throttle and the diagnostics counters) and a detail with the
 * values. The stamp and clock helpers below keep one source's time state.
 */
#pragma once

#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <boost/any.hpp>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <string>

#include "composite_nav/camera_model.h"

namespace composite_nav {
namespace ros_conv {

/** The parts written one after the other into a string (for problem details). */
template <class... T>
std::string joined(const T&... parts) {
  std::ostringstream os;
  (os << ... << parts);
  return os.str();
}

/**
 * What is wrong with an input. `cause` is a fixed phrase without numbers (one log line per
 * cause per throttle period, one diagnostics counter per cause, so a hostile sender cannot
 * grow the counters with new values); `detail` carries the values. Both empty: accepted.
 */
struct InputProblem {
  std::string cause, detail;
  bool ok() const { return cause.empty(); }
  /** "cause: detail", or "" when accepted. */
  std::string text() const { return detail.empty() ? cause : cause + ": " + detail; }
  /** text(): callers that only need "empty when accepted, else what" keep a string. */
  operator std::string() const { return text(); }  // NOLINT(google-explicit-constructor)
};

/** Checks encoding (bgr8, rgb8, mono8, bgra8, rgba8), size, step and data length. */
InputProblem checkImage(const sensor_msgs::Image& msg);

/**
 * Checks K (all finite; fx, fy in (0, 100 x width]; cx in [-width, 2 x width], cy in
 * [-height, 2 x height]: beyond them no pixel of the image sees the floor sensibly), size > 0,
 * D finite, distortion_model one of plumb_bob, rational_polynomial, equidistant or empty
 * (empty: D all zero or absent), and D's length the model's (5, 8, 4). The text names
 * camera_info, the field and its value.
 */
InputProblem checkCameraInfo(const sensor_msgs::CameraInfo& msg);

/**
 * Copies intrinsics (K, not P), size, distortion_model and D from camera_info; the
 * mounting is kept. The vision pipeline then undistorts the raw image onto K when D is
 * non-zero (vision.h), so pair this with the raw image; pair an image_rect with a
 * camera_info whose D is zero. An empty distortion_model gives DistortionModel::None with
 * an empty D. Call checkCameraInfo first.
 */
void applyCameraInfo(const sensor_msgs::CameraInfo& msg, CameraModel* cam);

/** Stamps more than this ahead of ros::Time::now() are refused, s: clock skew between
 *  machines stays well below it; a bag replayed without --clock does not. */
constexpr double kFutureStampTolerance = 0.2;
/** ROS time earlier than the last time seen by more than this is a jump back (a bag loop,
 *  a simulator restart), s; less is taken as jitter of the clock's source. */
constexpr double kTimeJumpBack = 1.0;

/**
 * The stamp rules of one input source: a zero stamp, a stamp more than
 * kFutureStampTolerance ahead of now, and a stamp older than the last accepted one (with
 * `refuse_equal`, also the same stamp again: a duplicated message) are refused. Only
 * accept() moves the last stamp, so a refused message (one stamped 1e6 s ahead) cannot lock
 * the source out.
 */
class StampGate {
 public:
  explicit StampGate(bool refuse_equal = false) : refuse_equal_(refuse_equal) {}
  /** Empty when `stamp` may be used at ROS time `now` (s). */
  InputProblem check(const ros::Time& stamp, double now) const;
  void accept(const ros::Time& stamp) { last_ = stamp; }
  /** Forgets the last stamp (after a jump back of ROS time). */
  void reset() { last_ = ros::Time(); }
  const ros::Time& last() const { return last_; }

 private:
  bool refuse_equal_;
  ros::Time last_;
};

/**
 * Notices ROS time going back, as tf2's listener does: update() returns how far `now` lies
 * before the last time seen when that is more than kTimeJumpBack, else 0. Every call
 * remembers `now`, so one jump is reported once.
 */
class ClockWatch {
 public:
  double update(double now) {
    const double back = (last_ > 0 && now < last_ - kTimeJumpBack) ? last_ - now : 0.0;
    last_ = now;
    return back;
  }

 private:
  double last_ = 0;
};

/**
 * Counts refused inputs per cause and throttles their log lines per cause: distinct causes
 * are each logged, a repeated cause once per `period` s. At most kMaxCauses causes are kept
 * apart (a cause may carry a sender's text, e.g. an invalid observation's reason); later
 * ones count under kOtherCauses.
 */
class CauseCounter {
 public:
  static constexpr size_t kMaxCauses = 64;
  static constexpr const char* kOtherCauses = "(other causes)";
  struct Added {
    bool log;        ///< log this one: the cause's first, or `period` after its last line
    uint64_t count;  ///< of its cause, this one included
  };
  explicit CauseCounter(double period = 5.0) : period_(period) {}
  /** Counts one of `cause` at `now` (s, wall clock: the throttle must not stall when ROS
   *  time jumps back). */
  Added add(const std::string& cause, double now);
  uint64_t count(const std::string& cause) const;
  uint64_t total() const { return total_; }
  const std::map<std::string, uint64_t>& counts() const { return counts_; }

 private:
  double period_;
  uint64_t total_ = 0;
  std::map<std::string, uint64_t> counts_;
  std::map<std::string, double> last_log_;
};

/**
 * Every double of a generated dynamic_reconfigure config finite and within the range its
 * .cfg declares. The server clamps a value to that range before the callback but lets NaN
 * through (every comparison with NaN is false); this names the field instead of failing
 * later (ros::Duration(1 / NaN) throws without naming anything). Empty when all are fine.
 */
template <class Config>
InputProblem checkConfigDoubles(const Config& c) {
  const Config& lo = Config::__getMin__();
  const Config& hi = Config::__getMax__();
  for (const auto& d : Config::__getParamDescriptions__()) {
    if (d->type != "double") continue;
    boost::any v, a, b;
    d->getValue(c, v);
    d->getValue(lo, a);
    d->getValue(hi, b);
    const double x = boost::any_cast<double>(v), min = boost::any_cast<double>(a), max = boost::any_cast<double>(b);
    if (x >= min && x <= max) continue;
    std::ostringstream os;
    os << d->name << " = " << x << " must be a finite number in [" << min << ", " << max << "]";
    return {"parameter out of range", os.str()};
  }
  return {};
}

}  // namespace ros_conv
}  // namespace composite_nav
