/**
 * @file navigation.h
 * @brief Fusion + line-following control for inspection routes (paper Sec. III-C, Fig. 2):
 *        the fused yaw of eq. 13 (with the paper's variant and an improved one: staleness,
 *        gating, odometry-predicted smoothing), a pure-pursuit line follower with TEB-style
 *        kinematic limits, routes of aisles with monitoring points, aisle transits on the
 *        laser alone, and a safe ramp-down when no source is usable.
 *
 * ROS-free; time is double seconds. Poses in `map` (m, rad); yaw errors and lateral
 * offsets per doc/CONVENTIONS.md (positive yaw: the robot points left of its target;
 * positive lateral: the robot is left of the line). Commands in base_link (m/s, rad/s).
 * Not thread-safe: callers serialise all calls.
 */
#pragma once

#include <array>
#include <string>
#include <vector>

#include "composite_nav/fusion.h"
#include "composite_nav/laser_yaw.h"
#include "composite_nav/vision.h"

namespace composite_nav {

/** One leg of an inspection route. */
struct RouteLeg {
  enum class Kind { Aisle = 0, Transit = 1 };
  Kind kind = Kind::Aisle;
  double x0 = 0, y0 = 0, x1 = 10, y1 = 0;  ///< aisle centre line (Aisle) or the path (Transit), map
  double width = 1.2;                      ///< aisle width, m (Aisle only)
  NavLine line = NavLine::Left;            ///< which navigation line to follow (Aisle only)
  /** Monitoring points: distance along the leg (m) and dwell time (s). */
  std::vector<std::pair<double, double>> stops;
};

/** The path the robot follows on a leg: the navigation line of an aisle, or the transit path. */
PathSegment legPath(const RouteLeg& leg, double nav_fraction);

/** Fusion and control tunables (cfg/Fusion.cfg mirrors these names). */
struct NavigationParams {
  FusionMode mode = FusionMode::Fusion;
  /// Paper: eq. 13 on the paper's reliabilities, no gating, no smoothing. Improved: the
  /// improved reliabilities, gating and smoothing below.
  VisionReliabilityModel reliability_model = VisionReliabilityModel::Improved;
  double stale_timeout = 0.5;      ///< s
  double min_reliability = 0.02;   ///< total weight below which nothing is fused
  bool gating = true;              ///< reject a source far from the prediction and the other source
  double gate_yaw = 0.17;          ///< rad (~10 deg)
  /// s; history gate (fusion mode, with `gating`): a fused yaw more than gate_yaw from the
  /// odometry-predicted state is replaced by the prediction for at most this long, then
  /// accepted (no lock-out). Catches the single-source outlier that the pairwise gate cannot
  /// (no second source to disagree with). 0 disables it.
  double gate_max_coast = 0.3;
  double smoothing_tau = 0.15;     ///< s; 0 disables the odometry-predicted smoothing
  double nav_fraction = 1.0 / 3.0;
  double lookahead = 1.5;          ///< m, look-ahead distance of the laser target (eq. 5)
  // Controller (names of teb_local_planner's limits).
  double max_vel_x = 0.4;          ///< m/s cruise speed
  double max_vel_theta = 1.0;      ///< rad/s
  double acc_lim_x = 0.5;          ///< m/s^2
  double acc_lim_theta = 2.0;      ///< rad/s^2
  double steer_gain = 1.0;         ///< 1 = pure pursuit w = -2 v sin(yaw) / lookahead
  double turn_in_place_yaw = 0.8;  ///< rad; beyond this the robot stops and turns
  /// rad; a turn in place goes on until the fused yaw is below this (hysteresis): leaving
  /// it at turn_in_place_yaw, pure pursuit drove the rest of a corner as an arc of radius
  /// lookahead / (2 sin yaw) and entered the next aisle ~0.25 m off its line.
  double turn_in_place_exit_yaw = 0.1;
  double goal_tolerance = 0.15;    ///< m along the leg
  double aisle_end_zone = 1.0;     ///< m: the last part of an aisle leg is driven on the laser alone (if usable)
  /// In the aisle-end zone with no usable source (the vision ends there by design, the
  /// laser may be lost): drive straight to the aisle's end on odometry instead of stopping.
  bool end_zone_dead_reckoning = true;
  // Improved laser reliability: cross-track standard deviation and match score bounds.
  double laser_ct_std_min = 0.02;  ///< m, at or below: R = 1
  double laser_ct_std_max = 0.15;  ///< m, at or above: R = 0
  double laser_match_min = 0.3;    ///< match score at or below: R = 0
  double laser_match_good = 0.7;   ///< match score at or above: no penalty
  /// Improved model: mix the two yaws by reliability x precision (inverse variance of the
  /// lateral position) instead of reliability alone. Laser: 1/max(cross-track std,
  /// laser_ct_std_min)^2 from its covariance; vision: 1/vision_lateral_std^2.
  bool precision_weighting = true;
  double vision_lateral_std = 0.005;  ///< m, lateral std of a fully reliable vision (open loop: 1.6-1.9 mm)
  /** Throws std::invalid_argument naming the first bad field. */
  void validate() const;
};

/** Latest vision observation, both navigation lines. */
struct VisionInput {
  bool valid = false;
  double stamp = -1;
  std::array<double, 2> yaw{{0, 0}};      ///< look-ahead yaw per line (NavLine index), rad
  std::array<double, 2> lateral{{0, 0}};  ///< m
  double reliability = 0;                 ///< improved model
  double reliability_paper = 0;
};

/** Latest laser estimate (localizer pose and reliabilities). */
struct LaserInput {
  bool valid = false;
  double stamp = -1;
  double x = 0, y = 0, yaw = 0;  ///< pose of base_link in map
  double reliability = 0;        ///< the localizer's own (ellipse x match score)
  double reliability_paper = 0;  ///< ellipse only (eq. 11-12)
  /// Optional xy covariance (m^2) and scan-match score: when has_covariance, the improved
  /// model uses the standard deviation across the path instead of the whole ellipse (in
  /// an aisle the ellipse is dominated by the along-track uncertainty, which does not
  /// matter for line following).
  bool has_covariance = false;
  double cov_xx = 0, cov_xy = 0, cov_yy = 0;
  double match_score = 1.0;
};

enum class NavPhase { Idle = 0, Following = 1, Turning = 2, Dwelling = 3, Stopping = 4, Done = 5 };

struct NavOutput {
  double v = 0, w = 0;   ///< command, m/s and rad/s
  NavPhase phase = NavPhase::Idle;
  std::string reason;    ///< why the robot does what it does
  int leg = 0;
  double along = 0;      ///< m along the current leg (from the laser pose)
  double yaw_vision = 0, yaw_laser = 0, yaw_fused = 0, lateral_fused = 0;
  double weight_vision = 0, weight_laser = 0;
  double share_vision = 0;  ///< share of the vision in the fused yaw (reliability x precision), [0,1]
  bool vision_fresh = false, laser_fresh = false, vision_gated = false, laser_gated = false;
  /// The laser pose lies outside the current aisle (farther than width/2 from its centre
  /// line, i.e. inside a cage row): the filter has jumped (often into a similar aisle), so
  /// the laser is not used on this step, in any mode.
  bool laser_outside_aisle = false;
  /// On a transit that ends at the start of the next aisle's navigation line and points
  /// along it: the vision of that aisle is used whenever valid (all modes but laser_only;
  /// while the vision is not valid the laser drives alone, as on any transit).
  bool approach = false;
  bool fused_valid = false;
  Source dominant = Source::None;
};

/**
 * Reliability-weighted fusion with staleness, gating and smoothing. step() returns the
 * fused yaw error towards the look-ahead point of the current path.
 */
class YawFusion {
 public:
  /** Fuses at `now`; `yaw_rate` (rad/s, odometry or IMU) predicts the state between samples. */
  FusedYaw step(const YawSample& vision, const YawSample& laser, double now, double yaw_rate,
                const NavigationParams& p, bool* vision_gated, bool* laser_gated);
  void reset() {
    have_state_ = false;
    coast_since_ = -1;
  }

 private:
  bool have_state_ = false;
  double state_ = 0, last_t_ = 0;
  double coast_since_ = -1;  ///< s; start of the current run of history-gated samples, -1 = none
};

/** Commands with kinematic limits: rate-limited towards a target (v, w). */
class LimitedCommand {
 public:
  void apply(double v_target, double w_target, double dt, const NavigationParams& p, double* v, double* w);
  void reset() { v_ = w_ = 0; }
  double v() const { return v_; }
  double w() const { return w_; }

 private:
  double v_ = 0, w_ = 0;
};

/**
 * Pure-pursuit steering on a yaw error towards the look-ahead point: w = -g 2 v sin(yaw)/L
 * (g = steer_gain). With the look-ahead yaw (which contains the lateral offset) this is the
 * classic pure-pursuit law; for a straight line it is critically-to-well damped
 * (zeta ~ 0.7 at g = 1). Returns the unlimited target (v, w).
 */
void lineFollowTarget(double yaw, double v_cruise, const NavigationParams& p, double* v, double* w);

/**
 * Wrapper correction: an upstream planner's command (v_in, w_in) plus the fused steering
 * correction, limited to max_vel_theta. When `fused_valid` is false the input passes through.
 */
void correctCommand(double v_in, double w_in, double fused_yaw, bool fused_valid, const NavigationParams& p,
                    double* v_out, double* w_out);

/** The whole navigation core: route progress, fusion, control, safety. */
class Navigator {
 public:
  Navigator(const NavigationParams& params, const std::vector<RouteLeg>& route);

  void setParams(const NavigationParams& params);  ///< validated; takes effect next step
  const NavigationParams& params() const { return params_; }
  void setRoute(const std::vector<RouteLeg>& route);  ///< restarts at leg 0 (throws if empty)
  const std::vector<RouteLeg>& route() const { return route_; }

  void setVision(const VisionInput& v) { vision_ = v; }
  void setLaser(const LaserInput& l) { laser_ = l; }
  void setYawRate(double w) { yaw_rate_ = w; }

  /** One control step at time `now` (s) after `dt` (s) since the previous one. */
  NavOutput step(double now, double dt);

  int leg() const { return leg_; }
  bool done() const { return leg_ >= static_cast<int>(route_.size()); }

 private:
  NavigationParams params_;
  std::vector<RouteLeg> route_;
  VisionInput vision_;
  LaserInput laser_;
  double yaw_rate_ = 0;
  int leg_ = 0;
  size_t next_stop_ = 0;
  bool turning_ = false;
  double dwell_until_ = -1;
  double last_along_ = 0;
  double last_laser_stamp_ = -1;
  YawFusion fusion_;
  LimitedCommand cmd_;
};

}  // namespace composite_nav
