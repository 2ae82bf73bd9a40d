/**
 * @file plan_feeder.h
 * @brief The nav_core-free half of composite_nav/CompositeLocalPlanner in its default mode:
 *        within an aisle it hands the inner local planner (TEB) a local plan along the fused
 *        navigation line instead of the global plan, so the inner planner follows the line
 *        the package measures, keeping its own obstacle avoidance and kinematic limits.
 *
 * One control cycle (PlanFeeder::computeVelocityCommands), from the latest FusionState:
 *  - fresh (|now - stamp| <= timeout) and Dwelling at a monitoring point: zero command,
 *    success (a stop is a stop: move_base is not told of a failure, no recovery runs);
 *  - fresh, valid, on an aisle leg and Following, with more than one spacing left: the
 *    fused line (fusedLinePlan: from the robot's projection to the leg's end, at most
 *    max_length), expressed in the inner planner's frame by `to_global` at the fusion stamp,
 *    is set as the inner planner's plan;
 *  - otherwise (transits, turns, no or stale fusion, a failed transform): the global plan
 *    move_base gave, restored once when coming back from the fused line.
 * isGoalReached() is false while the fused line is fed or the robot dwells (the inner planner
 * would take the aisle's end for the goal), else the inner planner's.
 * Thread-safe: update() may run on a subscriber thread while the cycle runs in move_base.
 */
#pragma once

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/Twist.h>

#include <cmath>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "composite_nav/navigation.h"

namespace composite_nav {

/** What one FusionState says that the plugin uses. */
struct FusionSnapshot {
  bool have = false;
  double stamp = 0;  ///< s (ROS time)
  bool valid = false;
  NavPhase phase = NavPhase::Idle;
  bool on_aisle = false;
  double lateral = 0;        ///< m, fused, + robot left of the line
  double heading_error = 0;  ///< rad, robot heading relative to the line
  double remaining = 0;      ///< m to the leg's end
};

struct PlanFeederParams {
  double timeout = 0.5;     ///< s: an older (or future-stamped) FusionState is not used
  double spacing = 0.1;     ///< m between plan poses
  double max_length = 4.0;  ///< m: the fused plan's length at most
  void validate() const {
    if (!(timeout > 0) || !std::isfinite(timeout)) throw std::invalid_argument("fusion_timeout must be > 0");
    if (!(spacing > 0) || !std::isfinite(spacing)) throw std::invalid_argument("plan_spacing must be > 0");
    if (!(max_length >= spacing) || !std::isfinite(max_length))
      throw std::invalid_argument("plan_max_length must be >= plan_spacing");
  }
};

/** What to do in one cycle (see the file comment). */
struct CycleDecision {
  enum class Kind { Dwell, FusedPlan, GlobalPlan } kind = Kind::GlobalPlan;
  std::vector<PlanPose> plan;  ///< FusedPlan: in base_link at `stamp`
  double stamp = 0;
  std::string why;
};

inline CycleDecision decideCycle(const FusionSnapshot& s, double now, const PlanFeederParams& p) {
  CycleDecision d;
  const bool fresh = s.have && std::abs(now - s.stamp) <= p.timeout;
  if (!fresh) {
    d.why = s.have ? "fusion stale" : "no fusion yet";
    return d;
  }
  if (s.phase == NavPhase::Dwelling) {
    d.kind = CycleDecision::Kind::Dwell;
    d.why = "dwelling at a monitoring point";
    return d;
  }
  if (s.valid && s.on_aisle && s.phase == NavPhase::Following && s.remaining > p.spacing) {
    d.kind = CycleDecision::Kind::FusedPlan;
    d.plan = fusedLinePlan(s.heading_error, s.lateral, std::min(s.remaining, p.max_length), p.spacing);
    d.stamp = s.stamp;
    d.why = "following the fused navigation line";
    return d;
  }
  d.why = !s.on_aisle ? "transit: global plan" : (!s.valid ? "no fused value" : "not following (turning or done)");
  return d;
}

/** Latest FusionState, shared between the subscriber and the planner thread. */
class FusionLatest {
 public:
  void update(const FusionSnapshot& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    s_ = s;
    s_.have = std::isfinite(s.stamp) && std::isfinite(s.lateral) && std::isfinite(s.heading_error) &&
              std::isfinite(s.remaining);
  }
  FusionSnapshot get() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return s_;
  }

 private:
  mutable std::mutex mutex_;
  FusionSnapshot s_;
};

/**
 * Plans in base_link at a stamp -> poses in the inner planner's frame; false when the
 * transform is not available (the cycle then falls back to the global plan).
 */
using PlanTransform =
    std::function<bool(const std::vector<PlanPose>&, double stamp, std::vector<geometry_msgs::PoseStamped>*)>;

template <class Inner>
class PlanFeeder {
 public:
  PlanFeeder(Inner* inner, const FusionLatest* fusion, PlanFeederParams p, PlanTransform to_global)
      : inner_(inner), fusion_(fusion), p_(p), to_global_(std::move(to_global)) {
    p_.validate();
  }

  /** move_base's global plan; passed on unless the fused line is being fed. */
  bool setPlan(const std::vector<geometry_msgs::PoseStamped>& plan) {
    global_ = plan;
    if (feeding_) return true;  // restored when the fused line ends
    return inner_->setPlan(plan);
  }

  bool computeVelocityCommands(geometry_msgs::Twist& cmd, double now) {
    last_ = decideCycle(fusion_->get(), now, p_);
    dwelling_ = last_.kind == CycleDecision::Kind::Dwell;
    if (dwelling_) {
      cmd = geometry_msgs::Twist();
      return true;
    }
    if (last_.kind == CycleDecision::Kind::FusedPlan) {
      std::vector<geometry_msgs::PoseStamped> poses;
      if (to_global_ && to_global_(last_.plan, last_.stamp, &poses) && !poses.empty() && inner_->setPlan(poses)) {
        feeding_ = true;
      } else {
        last_.kind = CycleDecision::Kind::GlobalPlan;
        last_.why = "fused line not transformable: global plan";
      }
    }
    if (last_.kind == CycleDecision::Kind::GlobalPlan && feeding_) {
      feeding_ = false;
      if (!global_.empty()) inner_->setPlan(global_);
    }
    return inner_->computeVelocityCommands(cmd);
  }

  bool isGoalReached() { return !feeding_ && !dwelling_ && inner_->isGoalReached(); }

  bool feeding() const { return feeding_; }
  const CycleDecision& lastDecision() const { return last_; }

 private:
  Inner* inner_;
  const FusionLatest* fusion_;
  PlanFeederParams p_;
  PlanTransform to_global_;
  std::vector<geometry_msgs::PoseStamped> global_;
  bool feeding_ = false, dwelling_ = false;
  CycleDecision last_;
};

}  // namespace composite_nav
