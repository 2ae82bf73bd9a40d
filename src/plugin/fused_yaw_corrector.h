/**
 * @file fused_yaw_corrector.h
 * @brief The nav_core-free half of composite_nav/CompositeLocalPlanner: keeps the latest
 *        fused yaw (from composite_nav/FusionState) and applies correctCommand() to an
 *        inner local planner's command.
 *
 * `CorrectedPlanner<Inner>` needs of Inner only `bool computeVelocityCommands(
 * geometry_msgs::Twist&)`, so it is tested against an interface double of
 * nav_core::BaseLocalPlanner (test/nav_core_double) where the navigation stack is absent.
 *
 * Contract:
 *  - inner planner fails (returns false) -> false, command left as the inner planner set it;
 *  - no fused yaw yet, fused yaw invalid, or older than `timeout` (s, by the FusionState
 *    stamp vs `now`), or stamped more than `timeout` in the future -> the inner command
 *    passes through unchanged (returns true);
 *  - otherwise linear.x unchanged, angular.z = correctCommand(...) (limited to max_vel_theta).
 * Thread-safe: update() may run on a subscriber thread while correct() runs in move_base.
 */
#pragma once

#include <geometry_msgs/Twist.h>

#include <cmath>
#include <mutex>
#include <stdexcept>

#include "composite_nav/navigation.h"

namespace composite_nav {

class FusedYawCorrector {
 public:
  /** Uses steer_gain, lookahead, max_vel_theta of `p` (validated). `timeout` > 0, s. */
  void setParams(const NavigationParams& p, double timeout) {
    p.validate();
    if (!(timeout > 0)) throw std::invalid_argument("fusion_timeout must be > 0");
    std::lock_guard<std::mutex> lock(mutex_);
    params_ = p;
    timeout_ = timeout;
  }

  /** The latest fusion output: yaw (rad), its validity, its stamp (s). Non-finite -> invalid. */
  void update(double yaw_fused, bool valid, double stamp) {
    std::lock_guard<std::mutex> lock(mutex_);
    yaw_ = yaw_fused;
    valid_ = valid && std::isfinite(yaw_fused) && std::isfinite(stamp);
    stamp_ = stamp;
    have_ = true;
  }

  /** True when a fused yaw usable at `now` is held. */
  bool usable(double now) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return usableLocked(now);
  }

  /** Applies the correction to `cmd` in place; returns whether a correction was applied. */
  bool correct(double now, geometry_msgs::Twist* cmd) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!usableLocked(now)) return false;
    double v, w;
    correctCommand(cmd->linear.x, cmd->angular.z, yaw_, true, params_, &v, &w);
    cmd->linear.x = v;
    cmd->angular.z = w;
    return true;
  }

 private:
  bool usableLocked(double now) const {
    return have_ && valid_ && now - stamp_ <= timeout_ && stamp_ - now <= timeout_;
  }
  mutable std::mutex mutex_;
  NavigationParams params_;
  double timeout_ = 0.5;
  bool have_ = false, valid_ = false;
  double yaw_ = 0, stamp_ = 0;
};

/** An inner planner's command with the fused-yaw correction applied. */
template <class Inner>
class CorrectedPlanner {
 public:
  CorrectedPlanner(Inner* inner, const FusedYawCorrector* corrector) : inner_(inner), corrector_(corrector) {}

  /** See the file comment. `corrected` (optional) says whether the correction was applied. */
  bool computeVelocityCommands(geometry_msgs::Twist& cmd, double now, bool* corrected = nullptr) {
    if (corrected) *corrected = false;
    if (!inner_ || !inner_->computeVelocityCommands(cmd)) return false;
    const bool c = corrector_->correct(now, &cmd);
    if (corrected) *corrected = c;
    return true;
  }

 private:
  Inner* inner_;
  const FusedYawCorrector* corrector_;
};

}  // namespace composite_nav
