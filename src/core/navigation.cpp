#include "composite_nav/navigation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "composite_nav/angles.h"

namespace composite_nav {

namespace {
void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("NavigationParams: ") + what);
}
double approach(double x, double target, double step) {
  return x + std::clamp(target - x, -step, step);
}
// A transit "leads into" the next aisle when it ends at the start of that aisle's
// navigation line and points along it.
constexpr double kApproachMaxAngle = 2.0 * M_PI / 180.0;  // rad
constexpr double kApproachMaxGap = 0.05;                  // m
constexpr double kApproachMaxHeading = 20.0 * M_PI / 180.0;  // rad
}  // namespace

void NavigationParams::validate() const {
  require(stale_timeout > 0, "stale_timeout must be > 0");
  require(min_reliability > 0 && min_reliability < 1, "min_reliability must be in (0, 1)");
  require(gate_yaw > 0, "gate_yaw must be > 0");
  require(gate_max_coast >= 0, "gate_max_coast must be >= 0");
  require(smoothing_tau >= 0, "smoothing_tau must be >= 0");
  require(nav_fraction > 0 && nav_fraction < 0.5, "nav_fraction must be in (0, 0.5)");
  require(lookahead > 0, "lookahead must be > 0");
  require(max_vel_x > 0 && max_vel_theta > 0, "max_vel_x and max_vel_theta must be > 0");
  require(acc_lim_x > 0 && acc_lim_theta > 0, "acc_lim_x and acc_lim_theta must be > 0");
  require(steer_gain > 0, "steer_gain must be > 0");
  require(turn_in_place_yaw > 0 && turn_in_place_yaw < M_PI, "turn_in_place_yaw must be in (0, pi)");
  require(turn_in_place_exit_yaw > 0 && turn_in_place_exit_yaw <= turn_in_place_yaw,
          "turn_in_place_exit_yaw must be in (0, turn_in_place_yaw]");
  require(goal_tolerance > 0, "goal_tolerance must be > 0");
  require(aisle_end_zone >= 0, "aisle_end_zone must be >= 0");
  require(vision_lateral_std > 0, "vision_lateral_std must be > 0");
  require(laser_ct_std_min >= 0 && laser_ct_std_min < laser_ct_std_max, "need 0 <= laser_ct_std_min < laser_ct_std_max");
  require(laser_match_min < laser_match_good, "need laser_match_min < laser_match_good");
}

PathSegment legPath(const RouteLeg& leg, double frac) {
  PathSegment p{leg.x0, leg.y0, leg.x1, leg.y1};
  if (leg.kind == RouteLeg::Kind::Transit) return p;
  const double dx = leg.x1 - leg.x0, dy = leg.y1 - leg.y0, n = std::hypot(dx, dy);
  if (!(n > 0)) throw std::invalid_argument("route leg has zero length");
  const double nx = -dy / n, ny = dx / n;  // left normal
  const double off = leg.line == NavLine::Left ? 0.5 * leg.width - frac * leg.width : -0.5 * leg.width + frac * leg.width;
  return PathSegment{leg.x0 + off * nx, leg.y0 + off * ny, leg.x1 + off * nx, leg.y1 + off * ny};
}

FusedYaw YawFusion::step(const YawSample& vision_in, const YawSample& laser_in, double now, double yaw_rate,
                         const NavigationParams& p, bool* vision_gated, bool* laser_gated) {
  YawSample v = vision_in, l = laser_in;
  *vision_gated = *laser_gated = false;
  const double dt = have_state_ ? std::max(0.0, now - last_t_) : 0.0;
  const double pred = have_state_ ? wrapAngle(state_ + yaw_rate * dt) : 0.0;
  FusionParams fp;
  fp.mode = p.mode;
  fp.stale_timeout = p.stale_timeout;
  fp.min_reliability = p.min_reliability;
  if (p.gating && p.mode == FusionMode::Fusion && have_state_) {
    // A source is an outlier only when there is a consistent alternative: it is far from
    // the prediction and from the other source, while the other agrees with the
    // prediction. Without an alternative nothing is rejected (no lock-out).
    auto fresh = [&](const YawSample& s) { return s.valid && s.stamp >= 0 && now - s.stamp <= p.stale_timeout; };
    if (fresh(v) && fresh(l)) {
      const double dv = std::abs(wrapAngle(v.yaw - pred)), dl = std::abs(wrapAngle(l.yaw - pred));
      const double dvl = std::abs(wrapAngle(v.yaw - l.yaw));
      if (dvl > p.gate_yaw) {
        if (dv > p.gate_yaw && dl <= p.gate_yaw) {
          v.valid = false;
          *vision_gated = true;
        } else if (dl > p.gate_yaw && dv <= p.gate_yaw) {
          l.valid = false;
          *laser_gated = true;
        }
      }
    }
  }
  FusedYaw f = fuseYaw(v, l, now, fp);
  // History gate: the pairwise gate above needs a second source to disagree with. With one
  // source left (mixed_house's waterlogged aisle: the laser lost, the vision alone) a wrong
  // edge pick reads 0.3 rad off on every other frame while odometry says the robot has not
  // turned; steering by it turned the fused yaw 0.15 rad and cost a centimetre of line.
  // Such a sample is replaced by the prediction, for at most gate_max_coast: a change that
  // persists is real (or the state is wrong) and is then accepted.
  const bool outside_gate = f.valid && have_state_ && std::abs(wrapAngle(f.yaw - pred)) > p.gate_yaw;
  if (outside_gate && p.gating && p.mode == FusionMode::Fusion && p.gate_max_coast > 0) {
    if (coast_since_ < 0) coast_since_ = now;
    if (now - coast_since_ < p.gate_max_coast) {
      (f.dominant == Source::Laser ? *laser_gated : *vision_gated) = true;
      state_ = pred;
      f.yaw = state_;
      f.reason = "history_gated";
      last_t_ = now;
      return f;
    }
  }
  // Only a sample inside the gate ends a run (an invalid step in between does not restart
  // the window, or alternating outliers and gaps would lock the source out).
  if (f.valid && !outside_gate) coast_since_ = -1;
  if (f.valid) {
    if (p.smoothing_tau > 0 && have_state_ && dt > 0) {
      // First-order smoothing whose prediction follows the robot's own rotation, so it
      // filters sensor noise without lagging behind the robot's turns.
      const double a = std::exp(-dt / p.smoothing_tau);
      state_ = wrapAngle(pred + (1.0 - a) * wrapAngle(f.yaw - pred));
    } else {
      state_ = f.yaw;
    }
    f.yaw = state_;
    have_state_ = true;
  } else if (have_state_) {
    state_ = pred;
  }
  last_t_ = now;
  return f;
}

void LimitedCommand::apply(double v_target, double w_target, double dt, const NavigationParams& p, double* v,
                           double* w) {
  v_target = std::clamp(v_target, -p.max_vel_x, p.max_vel_x);
  w_target = std::clamp(w_target, -p.max_vel_theta, p.max_vel_theta);
  v_ = approach(v_, v_target, p.acc_lim_x * dt);
  w_ = approach(w_, w_target, p.acc_lim_theta * dt);
  *v = v_;
  *w = w_;
}

void lineFollowTarget(double yaw, double v_cruise, const NavigationParams& p, double* v, double* w) {
  // Slow down as the heading error grows, so the turn radius stays sensible.
  const double slow = std::max(0.25, 1.0 - std::abs(yaw) / p.turn_in_place_yaw);
  *v = v_cruise * slow;
  *w = -p.steer_gain * 2.0 * (*v) * std::sin(yaw) / p.lookahead;
}

void correctCommand(double v_in, double w_in, double fused_yaw, bool fused_valid, const NavigationParams& p,
                    double* v_out, double* w_out) {
  *v_out = v_in;
  if (!fused_valid) {
    *w_out = w_in;
    return;
  }
  const double v_ref = std::max(std::abs(v_in), 0.05);
  const double corr = -p.steer_gain * 2.0 * v_ref * std::sin(fused_yaw) / p.lookahead;
  *w_out = std::clamp(w_in + corr, -p.max_vel_theta, p.max_vel_theta);
}

Navigator::Navigator(const NavigationParams& params, const std::vector<RouteLeg>& route) {
  setParams(params);
  setRoute(route);
}

void Navigator::setParams(const NavigationParams& params) {
  params.validate();
  params_ = params;
}

void Navigator::setRoute(const std::vector<RouteLeg>& route) {
  if (route.empty()) throw std::invalid_argument("route is empty");
  for (const auto& leg : route) legPath(leg, params_.nav_fraction);  // validates lengths
  route_ = route;
  leg_ = 0;
  next_stop_ = 0;
  dwell_until_ = -1;
  last_along_ = 0;
  last_laser_stamp_ = -1;
  turning_ = false;
  fusion_.reset();
}

NavOutput Navigator::step(double now, double dt) {
  const NavigationParams& P = params_;
  NavOutput out;
  out.leg = leg_;
  auto finish = [&](double vt, double wt, NavPhase phase, const std::string& why) {
    cmd_.apply(vt, wt, dt, P, &out.v, &out.w);
    out.phase = phase;
    out.reason = why;
    return out;
  };
  if (done()) return finish(0, 0, NavPhase::Done, "route complete");

  const RouteLeg& leg = route_[leg_];
  const PathSegment path = legPath(leg, P.nav_fraction);
  const double len = std::hypot(path.x1 - path.x0, path.y1 - path.y0);
  const bool laser_fresh = laser_.valid && laser_.stamp >= 0 && now - laser_.stamp <= P.stale_timeout;

  // A pose inside a cage row is physically impossible: the filter has jumped (a neighbouring
  // aisle of the same width fits the scan as well). Steering by it would drive the robot
  // across the rows, so the laser is dropped until its pose is back in the aisle.
  bool laser_outside = false;
  if (laser_fresh && leg.kind == RouteLeg::Kind::Aisle && leg.width > 0) {
    const double dx = leg.x1 - leg.x0, dy = leg.y1 - leg.y0, n = std::hypot(dx, dy);
    const double ct_centre = (-(laser_.x - leg.x0) * dy + (laser_.y - leg.y0) * dx) / n;
    laser_outside = std::abs(ct_centre) > 0.5 * leg.width;
  }
  out.laser_outside_aisle = laser_outside;

  YawSample ls;
  double laser_along = 0;
  if (laser_fresh && !laser_outside) {
    const LaserYawResult lr = laserYaw(laser_.x, laser_.y, laser_.yaw, path, P.lookahead);
    laser_along = lr.along;
    ls.valid = true;
    ls.yaw = lr.yaw;
    ls.lateral = lr.cross_track;
    if (P.reliability_model == VisionReliabilityModel::Paper) {
      ls.reliability = laser_.reliability_paper;
    } else if (laser_.has_covariance) {
      const double dx = path.x1 - path.x0, dy = path.y1 - path.y0, n = std::hypot(dx, dy);
      const double nx = -dy / n, ny = dx / n;
      const double var_ct = nx * nx * laser_.cov_xx + 2 * nx * ny * laser_.cov_xy + ny * ny * laser_.cov_yy;
      const double r_ct = normalizeDecreasing(std::sqrt(std::max(0.0, var_ct)), P.laser_ct_std_min, P.laser_ct_std_max);
      const double r_match = std::clamp((laser_.match_score - P.laser_match_min) / (P.laser_match_good - P.laser_match_min), 0.0, 1.0);
      ls.reliability = r_ct * r_match;
      if (P.precision_weighting) {
        const double sd = std::max(std::sqrt(std::max(0.0, var_ct)), std::max(P.laser_ct_std_min, 1e-4));
        ls.precision = 1.0 / (sd * sd);
      }
    } else {
      ls.reliability = laser_.reliability;
    }
    ls.stamp = laser_.stamp;
  }
  const bool laser_usable = ls.valid && ls.reliability >= P.min_reliability;
  // Progress from a new laser pose while the laser is usable (laser_only: whenever it is
  // valid, it is that baseline's only source), dead reckoning otherwise. A lost filter's
  // along-track runs off: in mixed_house a vision_only robot declared the waterlogged aisle
  // done 1.9 m before its end. Within the stale timeout an old pose would hold the progress
  // back (0.2 m at 0.4 m/s and 0.5 s) while the robot moves on.
  const bool new_pose = ls.valid && laser_.stamp != last_laser_stamp_;
  if (new_pose && (P.mode == FusionMode::LaserOnly || laser_usable))
    last_along_ = laser_along;
  else
    last_along_ += cmd_.v() * dt;
  if (ls.valid) last_laser_stamp_ = laser_.stamp;
  out.along = last_along_;
  out.yaw_laser = ls.yaw;

  // Leg progress: monitoring points, then the leg's end.
  if (next_stop_ < leg.stops.size() && last_along_ >= leg.stops[next_stop_].first) {
    dwell_until_ = now + leg.stops[next_stop_].second;
    ++next_stop_;
  }
  if (now < dwell_until_) return finish(0, 0, NavPhase::Dwelling, "monitoring point");
  if (last_along_ >= len - P.goal_tolerance) {
    ++leg_;
    next_stop_ = 0;
    last_along_ = 0;
    last_laser_stamp_ = -1;  // the next step takes the progress on the new leg from the laser
    fusion_.reset();
    out.leg = leg_;
    if (done()) return finish(0, 0, NavPhase::Done, "route complete");
    return finish(cmd_.v(), 0, NavPhase::Following, "next leg");
  }

  YawSample vs;
  // The vision is used on an aisle leg from a look-ahead before its start on: a robot
  // standing at the start whose first laser pose lands a centimetre behind it must still
  // see (with `>= 0` a vision_only robot waited there forever, depending on the seed).
  const bool in_aisle = leg.kind == RouteLeg::Kind::Aisle && last_along_ >= -P.lookahead;
  // On a transit that leads straight into the next aisle the camera already looks down
  // that aisle: its vision is used whenever valid. Driven on the laser alone, the robot
  // entered the waterlogged aisle 2 of mixed_house 0.26 m off its line and the first
  // metres of the aisle were spent correcting (the largest error of that scenario, in
  // every mode).
  const RouteLeg* approach = nullptr;
  if (leg.kind == RouteLeg::Kind::Transit && leg_ + 1 < static_cast<int>(route_.size()) &&
      route_[leg_ + 1].kind == RouteLeg::Kind::Aisle) {
    const PathSegment np = legPath(route_[leg_ + 1], P.nav_fraction);
    const double dir = std::atan2(path.y1 - path.y0, path.x1 - path.x0);
    const double ndir = std::atan2(np.y1 - np.y0, np.x1 - np.x0);
    const bool collinear = std::abs(wrapAngle(dir - ndir)) < kApproachMaxAngle &&
                           std::hypot(np.x0 - path.x1, np.y0 - path.y1) < kApproachMaxGap;
    // Only once the camera looks down the aisle (by the laser's heading): right after a
    // corner it still faces the cross aisle, and what it took for aisle edges there
    // (mixed_house: R = 0.4, yaw -0.19 while facing 90 degrees off) kept the robot from
    // turning.
    const bool facing = ls.valid && std::abs(wrapAngle(laser_.yaw - dir)) < kApproachMaxHeading;
    if (collinear && facing) approach = &route_[leg_ + 1];
  }
  const RouteLeg* seen = in_aisle ? &leg : approach;
  out.approach = approach != nullptr;
  if (seen != nullptr && vision_.valid) {
    const int k = static_cast<int>(seen->line);
    vs.valid = true;
    vs.yaw = vision_.yaw[k];
    vs.lateral = vision_.lateral[k];
    vs.reliability = P.reliability_model == VisionReliabilityModel::Paper ? vision_.reliability_paper : vision_.reliability;
    // Precision only when the laser gives one too (improved model with a covariance);
    // otherwise both stay 1 and eq. 13 mixes by reliability alone.
    if (P.reliability_model != VisionReliabilityModel::Paper && P.precision_weighting && laser_.has_covariance)
      vs.precision = 1.0 / (P.vision_lateral_std * P.vision_lateral_std);
    vs.stamp = vision_.stamp;
  }
  out.yaw_vision = vs.yaw;

  NavigationParams fp = P;
  // Aisle ends and transits between aisles: no aisle is visible, the laser alone steers.
  // In the aisle-end zone too, unless the laser is unusable there (lost in water, outside
  // the aisle): then the vision, still valid and rated, finishes the aisle rather than the
  // robot stopping a metre before its end.
  // On the approach to an aisle the vision joins as soon as it sees the aisle (vision_only
  // steers by it alone then); until it does, the laser drives as on any transit.
  const bool transit_on_laser = leg.kind == RouteLeg::Kind::Transit && !(approach != nullptr && vs.valid);
  if (transit_on_laser || (leg.kind == RouteLeg::Kind::Aisle && last_along_ > len - P.aisle_end_zone && laser_usable))
    fp.mode = FusionMode::LaserOnly;
  bool vg = false, lg = false;
  const FusedYaw f = fusion_.step(vs, ls, now, yaw_rate_, fp, &vg, &lg);
  out.vision_gated = vg;
  out.laser_gated = lg;
  out.vision_fresh = f.vision_fresh;
  out.laser_fresh = f.laser_fresh;
  out.weight_vision = f.weight_vision;
  out.weight_laser = f.weight_laser;
  out.share_vision = f.share_vision;
  out.fused_valid = f.valid;
  out.yaw_fused = f.yaw;
  out.lateral_fused = f.lateral;
  out.dominant = f.dominant;
  if (!f.valid) {
    turning_ = false;
    // In the aisle-end zone the vision is expected to end (the aisle ends inside its view);
    // with the laser unusable too, the robot drives the rest of the zone straight on its
    // odometry (progress by dead reckoning) instead of stopping short of the aisle's end.
    // At most aisle_end_zone metres blind, and never on a transit.
    if (P.end_zone_dead_reckoning && leg.kind == RouteLeg::Kind::Aisle && last_along_ > len - P.aisle_end_zone)
      return finish(0.5 * P.max_vel_x, 0, NavPhase::Following, "aisle end: no usable source, odometry to the end (half speed)");
    return finish(0, 0, NavPhase::Stopping, "no usable source: " + f.reason);
  }
  turning_ = std::abs(f.yaw) > (turning_ ? P.turn_in_place_exit_yaw : P.turn_in_place_yaw);
  if (turning_) {
    const double wt = -std::copysign(P.max_vel_theta * std::min(1.0, std::abs(f.yaw)), f.yaw);
    return finish(0, wt, NavPhase::Turning, "turning towards the path");
  }
  double vt, wt;
  lineFollowTarget(f.yaw, P.max_vel_x, P, &vt, &wt);
  return finish(vt, wt, NavPhase::Following, f.reason);
}

}  // namespace composite_nav
