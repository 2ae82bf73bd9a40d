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

#include "composite_nav/params/table.h"

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "composite_nav/fusion.h"
#include "composite_nav/laser_yaw.h"
#include "composite_nav/noise_estimator.h"
#include "composite_nav/route.h"
#include "composite_nav/vision.h"

namespace composite_nav {

/**
 * Fusion and control tunables. Members, defaults and ranges come from the table
 * include/composite_nav/params/navigation.def (with the shared geometry.def), which also
 * generates cfg/Fusion.cfg, the fusion nodelet's config mapping and the Python binding.
 */
struct NavigationParams {
#define CN_PARAMS_TABLE "composite_nav/params/navigation.def"
#define CN_PARAMS_SELF NavigationParams
#include "composite_nav/params/struct_body.h"
  /** Every field within its table range, plus the relations between fields
   *  (turn_in_place_exit_yaw <= turn_in_place_yaw, the min/max pairs ordered). Throws
   *  std::invalid_argument naming the first bad field. */
  void validate() const;
};

/** Whether the fusion weighs the sources by their online noise estimates: noise_estimation
 *  with precision_weighting, never with the paper's reliability model. */
bool noiseEstimationActive(const NavigationParams& p);

/** Latest vision observation, both navigation lines. */
struct VisionInput {
  bool valid = false;
  double stamp = -1;
  std::array<double, 2> yaw{{0, 0}};      ///< look-ahead yaw per line (NavLine index), rad
  std::array<double, 2> lateral{{0, 0}};  ///< m
  double reliability = 0;                 ///< improved model
  double reliability_paper = 0;
  /// The aisle width the vision measured between its two edges, m (NaN: not given). Against
  /// the driven leg's width it tells a wrong edge pick (NavigationParams::vision_width_check).
  double aisle_width = NAN;
};

/**
 * Latest laser estimate: the localizer's pose and its uncertainty. Everything measured
 * against the route (the eq. 5 yaw, the cross-track distance, the reliabilities) is the
 * navigator's, since only it knows which leg is driven.
 */
struct LaserInput {
  bool valid = false;
  double stamp = -1;
  double x = 0, y = 0, yaw = 0;             ///< pose of base_link in map, m and rad
  double cov_xx = 0, cov_xy = 0, cov_yy = 0;  ///< xy covariance of the pose, m^2
  /// Fraction of beams that agree with the map, [0, 1]; NaN when the source does not say
  /// (amcl): the improved reliability then applies no match factor.
  double match_score = NAN;
};

enum class NavPhase { Idle = 0, Following = 1, Turning = 2, Dwelling = 3, Stopping = 4, Done = 5 };

struct NavOutput {
  double v = 0, w = 0;   ///< command, m/s and rad/s
  NavPhase phase = NavPhase::Idle;
  std::string reason;    ///< why the robot does what it does
  int leg = 0;
  double along = 0;      ///< m along the current leg (from the laser pose)
  double yaw_vision = 0, yaw_laser = 0, yaw_fused = 0, lateral_fused = 0;
  double lateral_laser = NAN;  ///< m, the laser pose's signed distance from the current path (+ left); NaN without a laser sample
  double lateral_vision = NAN;  ///< m, the vision's offset from the navigation line it steers by (+ left); NaN without a vision sample
  double laser_excess_std = 0;  ///< m, the laser's excess std from its disagreement with the vision (laserExcessVariance)
  /// rad, the robot's heading relative to the path's direction implied by the fused yaw and
  /// lateral offset (yaw_fused + atan2(-lateral_fused, lookahead)); 0 when not fused_valid.
  double heading_error = 0;
  bool on_aisle = false;     ///< the current leg is an aisle (not a transit, not done)
  double remaining = 0;      ///< m left on the current leg's path (from the progress estimate)
  double weight_vision = 0, weight_laser = 0;
  double share_vision = 0;  ///< share of the vision in the fused yaw (reliability x precision), [0,1]
  double share_vision_lateral = 0;  ///< share of the vision in the fused lateral offset, [0,1]
  /// The noise std the fusion weighs each source by (noise_estimation: the online estimate;
  /// yaw in rad, lateral in m); NaN when not estimated.
  double std_vision_yaw = NAN, std_laser_yaw = NAN, std_vision_lateral = NAN, std_laser_lateral = NAN;
  bool vision_fresh = false, laser_fresh = false, vision_gated = false, laser_gated = false;
  /// The laser pose lies outside the current aisle (farther than width/2 from its centre
  /// line, i.e. inside a cage row): the filter has jumped (often into a similar aisle), so
  /// the laser is not used on this step, in any mode.
  bool laser_outside_aisle = false;
  /// This step's new laser pose was not taken for the progress along the leg: its
  /// along-track position is more than progress_gate_sigmas from the dead-reckoned progress.
  bool progress_gated = false;
  /// m, the standard deviation of the progress along the leg (`along`); +inf until the
  /// leg's first laser pose.
  double along_std = INFINITY;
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
 *
 * With noise_estimation (improved model, precision_weighting on) each source's precision is
 * the inverse of its noise variance estimated online (FusionNoiseEstimator,
 * noise_estimator.h): yaw and lateral offset separately; the precision a sample comes with
 * (the vision's nominal std, the laser's covariance) is only the prior of that estimate.
 * The gates then work in standard deviations of the estimated noise (gate_sigmas): the
 * pairwise gate on the difference of the two yaws against the sum of their variances, the
 * innovations against the odometry-predicted state against the source's variance plus the
 * fused one. Without it (and always for the paper's model) the precisions are taken as given
 * and the gates are the fixed angle gate_yaw.
 */
class YawFusion {
 public:
  /** Fuses at `now`; `yaw_rate` (rad/s, odometry or IMU) predicts the state between samples,
   *  and with `speed` (m/s, forward; odometry or the last command) it is the dead reckoning
   *  the noise estimator measures the sources against. */
  FusedYaw step(const YawSample& vision, const YawSample& laser, double now, double yaw_rate, double speed,
                const NavigationParams& p, bool* vision_gated, bool* laser_gated);
  /** A new path (leg): the state and the sources' reference lines go; the noise estimates stay. */
  void reset() {
    have_state_ = false;
    coast_since_ = -1;
    noise_.newPath();
  }
  /** Everything, the noise estimates too (a new route). */
  void resetAll() {
    reset();
    noise_.reset();
    seen_vision_ = seen_laser_ = -1;
  }
  /** The online estimator (its variances are what the last step weighed by, when enabled). */
  const FusionNoiseEstimator& noise() const { return noise_; }

 private:
  bool have_state_ = false;
  double state_ = 0, last_t_ = 0;
  double state_lateral_ = 0;  ///< m, the last fused lateral offset, carried by odometry
  double coast_since_ = -1;  ///< s; start of the current run of history-gated samples, -1 = none
  FusionNoiseEstimator noise_;
  double seen_vision_ = -1, seen_laser_ = -1;  ///< stamps of the samples already fed to noise_
};

/** Commands with kinematic limits: rate-limited towards a target (v, w). */
class LimitedCommand {
 public:
  void apply(double v_target, double w_target, double dt, const NavigationParams& p, double* v, double* w);
  /** Takes (v, w) as the current command (what was last published by other means). */
  void hold(double v, double w) {
    v_ = v;
    w_ = w;
  }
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

/** A pose in the robot's frame (base_link): m, m, rad. */
struct PlanPose {
  double x = 0, y = 0, yaw = 0;
};

/**
 * The fused navigation line as a local plan in base_link: the straight line on which the
 * robot stands `lateral` m to the left (+) with its heading `heading_error` rad left of the
 * line's direction, sampled every `spacing` m from the robot's projection onto it for
 * `length` m (the last point exactly at `length`). Each pose points along the line.
 * Throws std::invalid_argument for a non-finite input, spacing <= 0 or length < 0.
 */
std::vector<PlanPose> fusedLinePlan(double heading_error, double lateral, double length, double spacing);

/**
 * The paper's laser reliability (eq. 11-12, sign fixed): from the size of the pose's xy
 * error ellipse sqrt(major^2 + minor^2) between laser_r_min (R = 1) and laser_r_max (R = 0).
 * 0 for a non-finite covariance.
 */
double laserReliabilityPaper(const LaserInput& l, const NavigationParams& p);

/**
 * The vision's lateral variance for precision_weighting, m^2: vision_lateral_std^2, plus,
 * with vision_width_check and a finite `measured_width` (m, between the two edges the
 * vision chose) and `leg_width` > 0 (m, the driven aisle's), the square of
 * max(f, 1 - f) (measured_width - leg_width), f = nav_fraction: the navigation line's error
 * when one edge is picked wrong by the width's error. Frame-free (widths only).
 */
double visionLateralVariance(double measured_width, double leg_width, const NavigationParams& p);

/**
 * The laser's excess variance from its disagreement with the vision, m^2 (>= 0): with
 * laser_consistency_check (improved model, precision_weighting, vision_width_check, no
 * noise_estimation) and both samples carrying a lateral offset (m, + left of the same
 * navigation line) and a finite positive precision (1/m^2) and reliability,
 * max(0, d^2 - k^2 (V_v + V_l)) with d the lateral disagreement, k = consistency_sigmas and
 * V = 1 / (reliability x precision) each source's variance as the fusion weighs it; 0
 * otherwise. The fusion adds it to the laser's variance: within k sigmas nothing changes,
 * beyond, the laser's share falls as 1/d^2 and the vision keeps the line.
 */
double laserExcessVariance(const YawSample& vision, const YawSample& laser, const NavigationParams& p);

/**
 * The improved laser reliability: the pose's standard deviation across `path` (what line
 * following needs; in an aisle the ellipse is dominated by the along-track spread) between
 * laser_ct_std_min (R = 1) and laser_ct_std_max (R = 0), times the match factor
 * clamp((match - laser_match_min) / (laser_match_good - laser_match_min), 0, 1) (1 when the
 * match score is unknown). `*precision` (may be null) gets 1 / max(std, laser_ct_std_min,
 * 1e-4)^2 when precision_weighting is on, else 1.
 */
double laserReliabilityImproved(const LaserInput& l, const PathSegment& path, const NavigationParams& p,
                                double* precision);

/**
 * True when the transit `path` leads into the aisle whose navigation line is `next`: it ends
 * within 5 cm of that line's start and points along it (within 2 degrees).
 */
bool leadsInto(const PathSegment& path, const PathSegment& next);

/**
 * The whole navigation core: route progress, the two samples, the fusion, the control law.
 * One step() is the rule book in order: leg progress (monitoring points, leg end), the laser
 * and vision samples for the current leg, the fusion of the sources the leg allows, and the
 * control law on the fused yaw.
 */
class Navigator {
 public:
  /** `route` is a specification (route.h); it is expanded with params.nav_fraction. */
  Navigator(const NavigationParams& params, const std::vector<RouteLeg>& route);

  /** Validated; takes effect next step. A new nav_fraction re-expands the route in place
   *  (same legs, the transits' ends moved with the navigation lines). */
  void setParams(const NavigationParams& params);
  const NavigationParams& params() const { return params_; }
  /** Restarts at leg 0. Throws RouteError for an empty or unusable route. */
  void setRoute(const std::vector<RouteLeg>& route);
  /** The expanded legs being driven (transits with way points replaced by straight legs). */
  const std::vector<RouteLeg>& route() const { return route_; }
  const std::vector<RouteLeg>& routeSpec() const { return spec_; }

  void setVision(const VisionInput& v) { vision_ = v; }
  void setLaser(const LaserInput& l) { laser_ = l; }
  void setYawRate(double w) { yaw_rate_ = w; }
  double yawRate() const { return yaw_rate_; }
  /** Forward speed from odometry (m/s) for the noise estimator's dead reckoning; NaN (the
   *  default, or odometry gone stale) = the navigator's own last command. */
  void setSpeed(double v) { speed_ = v; }
  double speed() const { return speed_; }

  /** One control step at time `now` (s) after `dt` (s) since the previous one. */
  NavOutput step(double now, double dt);

  int leg() const { return leg_; }
  bool done() const { return leg_ >= static_cast<int>(route_.size()); }
  /**
   * The aisle the camera is in or heading for: index into route() of the current leg when it
   * is an aisle, else of the next aisle leg after the current one; -1 when no aisle is left.
   * Its width is the one the vision should pair edges for (VisionParams::expected_width):
   * aisles of one route may differ in width, and a pair that fits the previous aisle's width
   * is rejected in the next one. Changes only when leg() does.
   */
  int aisleAhead() const;

 private:
  /// The current leg's geometry, computed once per step.
  struct LegView {
    const RouteLeg* leg;
    PathSegment path;
    double length;
  };
  YawSample laserSample(const LegView& lv, double now, double* along, bool* outside) const;
  bool updateProgress(const YawSample& laser, double laser_along, const PathSegment& path, bool laser_usable, double dt);
  const RouteLeg* approachedAisle(const LegView& lv, const YawSample& laser) const;
  YawSample visionSample(const RouteLeg* seen) const;
  FusionMode allowedSources(const LegView& lv, bool approach_seen, bool laser_usable) const;
  NavOutput control(const FusedYaw& f, const LegView& lv, double dt, NavOutput out);
  NavOutput finish(double v_target, double w_target, double dt, NavPhase phase, const std::string& why,
                   NavOutput out);

  NavigationParams params_;
  std::vector<RouteLeg> spec_, route_;
  VisionInput vision_;
  LaserInput laser_;
  double yaw_rate_ = 0;
  double speed_ = NAN;
  int leg_ = 0;
  size_t next_stop_ = 0;
  bool turning_ = false;
  double dwell_until_ = -1;
  double last_along_ = 0;
  double along_std_ = INFINITY;  // m, of last_along_: the last pose taken's, grown by odom_scale_std per metre since
  double last_laser_stamp_ = -1;
  bool progress_measured_ = false;  // this step's progress came from a usable laser pose
  YawFusion fusion_;
  LimitedCommand cmd_;
};

}  // namespace composite_nav
