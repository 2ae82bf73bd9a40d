#include "composite_nav/navigation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "composite_nav/angles.h"
#include "composite_nav/params/table.h"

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
constexpr double kMinStdYaw = 1e-3;      // rad, floor of the estimated noise (YawFusion::step)
constexpr double kMinStdLateral = 1e-3;  // m
// The laser pose's position variance in the unit direction (ux, uy), m^2.
double poseVarianceIn(const LaserInput& l, double ux, double uy) {
  return ux * ux * l.cov_xx + 2 * ux * uy * l.cov_xy + uy * uy * l.cov_yy;
}
}  // namespace

bool noiseEstimationActive(const NavigationParams& p) {
  return p.noise_estimation && p.precision_weighting && p.reliability_model != VisionReliabilityModel::Paper;
}

void NavigationParams::validate() const {
  // Each field within its table range (navigation.def), then the relations between fields.
  params::checkRanges(*this, "NavigationParams");
  require(turn_in_place_exit_yaw <= turn_in_place_yaw, "turn_in_place_exit_yaw must be <= turn_in_place_yaw");
  require(laser_r_min < laser_r_max, "need laser_r_min < laser_r_max");
  require(laser_ct_std_min < laser_ct_std_max, "need laser_ct_std_min < laser_ct_std_max");
  require(laser_match_min < laser_match_good, "need laser_match_min < laser_match_good");
}

double laserReliabilityPaper(const LaserInput& l, const NavigationParams& p) {
  double major = NAN, minor = NAN, angle = NAN;
  errorEllipse(l.cov_xx, l.cov_xy, l.cov_yy, &major, &minor, &angle);
  return laserReliability(major, minor, p.laser_r_min, p.laser_r_max);
}

double laserReliabilityImproved(const LaserInput& l, const PathSegment& path, const NavigationParams& p,
                                double* precision) {
  const double dx = path.x1 - path.x0, dy = path.y1 - path.y0, n = std::hypot(dx, dy);
  const double var_ct = poseVarianceIn(l, -dy / n, dx / n);
  if (precision) *precision = 1.0;
  if (!std::isfinite(var_ct)) return 0.0;
  const double sd = std::sqrt(std::max(0.0, var_ct));
  const double r_ct = normalizeDecreasing(sd, p.laser_ct_std_min, p.laser_ct_std_max);
  const double r_match =
      std::isnan(l.match_score)
          ? 1.0
          : std::clamp((l.match_score - p.laser_match_min) / (p.laser_match_good - p.laser_match_min), 0.0, 1.0);
  if (precision && p.precision_weighting) {
    const double floor_sd = std::max(sd, std::max(p.laser_ct_std_min, 1e-4));
    *precision = 1.0 / (floor_sd * floor_sd);
  }
  return r_ct * r_match;
}

std::vector<PlanPose> fusedLinePlan(double heading_error, double lateral, double length, double spacing) {
  if (!std::isfinite(heading_error) || !std::isfinite(lateral) || !std::isfinite(length) || !std::isfinite(spacing))
    throw std::invalid_argument("fusedLinePlan: non-finite input");
  if (!(spacing > 0) || length < 0) throw std::invalid_argument("fusedLinePlan: need spacing > 0 and length >= 0");
  // Line frame: the line is the x axis, the robot stands at (0, lateral) with heading
  // heading_error. base_link = rotation by -heading_error of (point - robot).
  const double c = std::cos(heading_error), s = std::sin(heading_error);
  const int n = static_cast<int>(std::ceil(length / spacing - 1e-9));
  std::vector<PlanPose> plan;
  plan.reserve(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double along = std::min(i * spacing, length);
    const double dx = along, dy = -lateral;
    plan.push_back(PlanPose{c * dx + s * dy, -s * dx + c * dy, wrapAngle(-heading_error)});
  }
  return plan;
}

bool leadsInto(const PathSegment& path, const PathSegment& next) {
  const double dir = std::atan2(path.y1 - path.y0, path.x1 - path.x0);
  const double ndir = std::atan2(next.y1 - next.y0, next.x1 - next.x0);
  return std::abs(wrapAngle(dir - ndir)) < kApproachMaxAngle &&
         std::hypot(next.x0 - path.x1, next.y0 - path.y1) < kApproachMaxGap;
}

FusedYaw YawFusion::step(const YawSample& vision_in, const YawSample& laser_in, double now, double yaw_rate,
                         double speed, const NavigationParams& p, bool* vision_gated, bool* laser_gated) {
  YawSample v = vision_in, l = laser_in;
  *vision_gated = *laser_gated = false;
  const double dt = have_state_ ? std::max(0.0, now - last_t_) : 0.0;
  const bool adaptive = noiseEstimationActive(p);
  // The prediction of the look-ahead yaw y = psi + atan(d / L): the robot's rotation, and
  // (with the noise estimation, whose gates are tight enough to see it) the change of the
  // look-ahead angle as the robot moves sideways, dy/dt = w + v sin(psi) / (L (1 + (d/L)^2)).
  double rate = yaw_rate;
  if (adaptive && have_state_ && std::isfinite(speed)) {
    const double L = p.lookahead, d = state_lateral_;
    const double psi = state_ + std::atan2(-d, L);
    rate += speed * std::sin(psi) / (L * (1.0 + (d / L) * (d / L)));
    state_lateral_ += speed * std::sin(psi) * dt;
  }
  const double pred = have_state_ ? wrapAngle(state_ + rate * dt) : 0.0;
  FusionParams fp;
  fp.mode = p.mode;
  fp.stale_timeout = p.stale_timeout;
  fp.min_reliability = p.min_reliability;
  auto fresh = [&](const YawSample& s) { return s.valid && s.stamp >= 0 && now - s.stamp <= p.stale_timeout; };
  // Online noise: every new sample of a source feeds its estimate, whatever the mode and
  // the gates (a gated sample is evidence of noise too); the precision a sample came with
  // seeds the estimate (lateral variance; the yaw's through the look-ahead).
  SourceVariance sv, sl;
  if (adaptive) {
    noise_.advance(now, speed, yaw_rate);
    const NoiseEstimatorConfig c{p.noise_tau, p.noise_ref_tau, p.noise_huber, p.lookahead, kMinStdYaw, kMinStdLateral};
    auto feed = [&](const YawSample& s, double* seen, bool is_vision) {
      if (!fresh(s) || s.stamp == *seen) return;
      const double pl = (std::isfinite(s.precision) && s.precision > 0) ? 1.0 / s.precision : NAN;
      const double py = pl / (p.lookahead * p.lookahead);
      if (is_vision)
        noise_.addVision(s.yaw, s.lateral, s.stamp, py, pl, p.stale_timeout, c);
      else
        noise_.addLaser(s.yaw, s.lateral, s.stamp, py, pl, p.stale_timeout, c);
      *seen = s.stamp;
    };
    feed(v, &seen_vision_, true);
    feed(l, &seen_laser_, false);
    // Floors of 1 mrad / 1 mm: below the resolution of either sensor (a laser beam every
    // 4 mrad, a pixel ~2 mm at the look-ahead), they keep exact (simulated) sensors finite
    // and the gates from closing on discretisation error.
    auto floored = [](SourceVariance var) {
      if (var.known()) {
        var.yaw = std::max(var.yaw, kMinStdYaw * kMinStdYaw);
        var.lateral = std::max(var.lateral, kMinStdLateral * kMinStdLateral);
      }
      return var;
    };
    sv = floored(noise_.vision());
    sl = floored(noise_.laser());
    auto setPrecision = [](YawSample* s, const SourceVariance& var) {
      if (!var.known()) return;
      s->precision = 1.0 / var.yaw;
      s->lateral_precision = 1.0 / var.lateral;
    };
    setPrecision(&v, sv);
    setPrecision(&l, sl);
  }
  const bool sigma_gates = adaptive && sv.known() && sl.known();
  const double var_v = sigma_gates ? sv.yaw : NAN, var_l = sigma_gates ? sl.yaw : NAN;
  if (p.gating && p.mode == FusionMode::Fusion && have_state_) {
    // A source is an outlier only when there is a consistent alternative: it is far from
    // the prediction and from the other source, while the other agrees with the
    // prediction. Without an alternative nothing is rejected (no lock-out).
    if (fresh(v) && fresh(l)) {
      const double dv = std::abs(wrapAngle(v.yaw - pred)), dl = std::abs(wrapAngle(l.yaw - pred));
      const double dvl = std::abs(wrapAngle(v.yaw - l.yaw));
      // The same test in either unit: fixed angles, or standard deviations of the estimated
      // noise (the state's own variance taken as the fused one, 1 / (1/var_v + 1/var_l)).
      const double var_f = sigma_gates ? 1.0 / (1.0 / var_v + 1.0 / var_l) : NAN;
      const double g_vl = sigma_gates ? p.gate_sigmas * std::sqrt(var_v + var_l) : p.gate_yaw;
      const double g_v = sigma_gates ? p.gate_sigmas * std::sqrt(var_v + var_f) : p.gate_yaw;
      const double g_l = sigma_gates ? p.gate_sigmas * std::sqrt(var_l + var_f) : p.gate_yaw;
      if (dvl > g_vl) {
        if (dv > g_v && dl <= g_l) {
          v.valid = false;
          *vision_gated = true;
        } else if (dl > g_l && dv <= g_v) {
          l.valid = false;
          *laser_gated = true;
        }
      }
    }
  }
  // The laser's precision pays for a disagreement with the vision that neither explains.
  double excess = 0.0;
  if (p.mode == FusionMode::Fusion && fresh(v) && fresh(l)) {
    excess = laserExcessVariance(v, l, p);
    if (excess > 0) l.precision = 1.0 / (1.0 / l.precision + l.reliability * excess);
  }
  FusedYaw f = fuseYaw(v, l, now, fp);
  f.laser_excess_std = std::sqrt(excess);
  // History gate: the pairwise gate above needs a second source to disagree with. With one
  // source left (mixed_house's waterlogged aisle: the laser lost, the vision alone) a wrong
  // edge pick reads 0.3 rad off on every other frame while odometry says the robot has not
  // turned; steering by it turned the fused yaw 0.15 rad and cost a centimetre of line.
  // Such a sample is replaced by the prediction, for at most gate_max_coast: a change that
  // persists is real (or the state is wrong) and is then accepted.
  double history_gate = p.gate_yaw;
  if (adaptive && f.valid) {
    // The fused sample's variance from the sources it used; the prediction's taken as the same.
    double info = 0;
    if (f.weight_vision > 0 && sv.known()) info += 1.0 / sv.yaw;
    if (f.weight_laser > 0 && sl.known()) info += 1.0 / sl.yaw;
    if (info > 0) history_gate = p.gate_sigmas * std::sqrt(2.0 / info);
  }
  const bool outside_gate = f.valid && have_state_ && std::abs(wrapAngle(f.yaw - pred)) > history_gate;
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
    state_lateral_ = f.lateral;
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
  // Expand first: a nav_fraction that makes a transit degenerate is refused as a whole.
  std::vector<RouteLeg> legs = spec_.empty() ? route_ : expandRoute(spec_, params.nav_fraction);
  params_ = params;
  route_ = std::move(legs);
}

void Navigator::setRoute(const std::vector<RouteLeg>& route) {
  std::vector<RouteLeg> legs = expandRoute(route, params_.nav_fraction);
  for (const auto& leg : legs) legPath(leg, params_.nav_fraction);  // validates lengths
  spec_ = route;
  route_ = std::move(legs);
  leg_ = 0;
  next_stop_ = 0;
  dwell_until_ = -1;
  last_along_ = 0;
  along_std_ = INFINITY;
  last_laser_stamp_ = -1;
  turning_ = false;
  fusion_.resetAll();
}

NavOutput Navigator::finish(double v_target, double w_target, double dt, NavPhase phase, const std::string& why,
                            NavOutput out) {
  cmd_.apply(v_target, w_target, dt, params_, &out.v, &out.w);
  out.phase = phase;
  out.reason = why;
  return out;
}

// Rule: the laser is measured against the current leg's path (eq. 5 yaw, cross-track) and
// rated by the selected reliability model. A pose inside a cage row is physically impossible:
// the filter has jumped (a neighbouring aisle of the same width fits the scan as well), and
// steering by it would drive the robot across the rows, so such a pose gives no sample.
YawSample Navigator::laserSample(const LegView& lv, double now, double* along, bool* outside) const {
  const NavigationParams& P = params_;
  const RouteLeg& leg = *lv.leg;
  YawSample ls;
  *along = 0;
  *outside = false;
  const bool fresh = laser_.valid && laser_.stamp >= 0 && now - laser_.stamp <= P.stale_timeout;
  if (!fresh) return ls;
  if (leg.kind == RouteLeg::Kind::Aisle && leg.width > 0) {
    const double dx = leg.x1 - leg.x0, dy = leg.y1 - leg.y0, n = std::hypot(dx, dy);
    const double ct_centre = (-(laser_.x - leg.x0) * dy + (laser_.y - leg.y0) * dx) / n;
    *outside = std::abs(ct_centre) > 0.5 * leg.width;
  }
  if (*outside) return ls;
  const LaserYawResult lr = laserYaw(laser_.x, laser_.y, laser_.yaw, lv.path, P.lookahead);
  *along = lr.along;
  ls.valid = true;
  ls.yaw = lr.yaw;
  ls.lateral = lr.cross_track;
  ls.reliability = P.reliability_model == VisionReliabilityModel::Paper
                       ? laserReliabilityPaper(laser_, P)
                       : laserReliabilityImproved(laser_, lv.path, P, &ls.precision);
  ls.stamp = laser_.stamp;
  return ls;
}

// Rule: progress along the leg comes from each new laser pose while the laser is usable
// (laser_only: whenever it is valid, that baseline's only source), and from dead reckoning
// on the commanded speed otherwise. A lost filter's along-track runs off, and within the
// stale timeout an old pose would hold the progress back while the robot moves on. With
// progress_gate_sigmas a pose farther from the dead-reckoned progress than the gate (in
// standard deviations of the two together) is not taken: in a row of evenly spaced posts a
// filter converged one post pair away fits the scan just as well and stays confident, while
// the wheels know the robot moved centimetres. A pose within the gate sets the progress (no
// blending: the filter's poses are not independent measurements, it already holds the
// odometry). The prediction's std grows by odom_scale_std per metre, so a lasting small
// correction is taken after a short drive and a jump of metres never is. Returns whether
// this step's pose was gated.
bool Navigator::updateProgress(const YawSample& ls, double laser_along, const PathSegment& path, bool laser_usable,
                               double dt) {
  const NavigationParams& P = params_;
  const bool new_pose = ls.valid && laser_.stamp != last_laser_stamp_;
  progress_measured_ = ls.valid && (P.mode == FusionMode::LaserOnly || laser_usable);
  if (ls.valid) last_laser_stamp_ = laser_.stamp;
  const double ds = cmd_.v() * dt;
  last_along_ += ds;
  along_std_ += P.odom_scale_std * std::abs(ds);  // +inf stays +inf until the leg's first pose
  if (!(new_pose && progress_measured_)) return false;
  // The pose's along-track variance: its covariance on the leg's direction, floored where the
  // laser reliability stops trusting a smaller spread (laser_ct_std_min).
  const double dx = path.x1 - path.x0, dy = path.y1 - path.y0, n = std::hypot(dx, dy);
  const double var = std::max(poseVarianceIn(laser_, dx / n, dy / n), P.laser_ct_std_min * P.laser_ct_std_min);
  const double r = std::isfinite(var) && var > 0 ? var : 0.0;
  const double nu = laser_along - last_along_;
  if (P.progress_gate_sigmas > 0 && std::isfinite(along_std_) &&
      nu * nu > P.progress_gate_sigmas * P.progress_gate_sigmas * (along_std_ * along_std_ + r))
    return true;
  last_along_ = laser_along;
  along_std_ = std::sqrt(r);
  return false;
}

int Navigator::aisleAhead() const {
  for (int i = std::max(leg_, 0); i < static_cast<int>(route_.size()); ++i)
    if (route_[i].kind == RouteLeg::Kind::Aisle) return i;
  return -1;
}

// Rule: on a transit that leads straight into the next aisle (leadsInto), the camera already
// looks down that aisle once the robot faces along it (by the laser's heading): that aisle's
// vision may be used. Right after a corner the camera still faces the cross aisle, and what
// it takes for aisle edges there must not keep the robot from turning.
const RouteLeg* Navigator::approachedAisle(const LegView& lv, const YawSample& ls) const {
  if (lv.leg->kind != RouteLeg::Kind::Transit || leg_ + 1 >= static_cast<int>(route_.size()) ||
      route_[leg_ + 1].kind != RouteLeg::Kind::Aisle)
    return nullptr;
  const PathSegment np = legPath(route_[leg_ + 1], params_.nav_fraction);
  const double dir = std::atan2(lv.path.y1 - lv.path.y0, lv.path.x1 - lv.path.x0);
  const bool facing = ls.valid && std::abs(wrapAngle(laser_.yaw - dir)) < kApproachMaxHeading;
  return leadsInto(lv.path, np) && facing ? &route_[leg_ + 1] : nullptr;
}

double visionLateralVariance(double measured_width, double leg_width, const NavigationParams& p) {
  double var = p.vision_lateral_std * p.vision_lateral_std;
  if (p.vision_width_check && std::isfinite(measured_width) && leg_width > 0) {
    // The navigation line lies at nav_fraction f of the measured width from its edge, i.e.
    // at (1 - f) x that edge + f x the other. One edge picked wrong by e (a cage bar, a glare
    // stripe) moves the measured width by e and the line by (1 - f) e or f e: the larger
    // share times the width's error is the line's error that the width shows. A pair
    // shifted together (both edges wrong the same way) leaves the width right and is not
    // seen here.
    const double e = std::max(p.nav_fraction, 1.0 - p.nav_fraction) * (measured_width - leg_width);
    var += e * e;
  }
  return var;
}

double laserExcessVariance(const YawSample& v, const YawSample& l, const NavigationParams& p) {
  if (!p.laser_consistency_check || !p.vision_width_check || !p.precision_weighting || noiseEstimationActive(p) ||
      p.reliability_model == VisionReliabilityModel::Paper)
    return 0.0;
  auto variance = [](const YawSample& s) {
    const double q = s.reliability * s.precision;
    return (std::isfinite(q) && q > 0) ? 1.0 / q : NAN;
  };
  const double var_v = variance(v), var_l = variance(l), d = l.lateral - v.lateral;
  if (!std::isfinite(var_v) || !std::isfinite(var_l) || !std::isfinite(d)) return 0.0;
  // Why the disagreement is laid on the laser: two sources cannot say which of them is
  // wrong, but the vision's variance already holds the evidence of its own errors (a wrong
  // edge pick shows as a wrong width, visionLateralVariance), and a disagreement it explains
  // stays inside the k-sigma allowance. A particle filter converged on a wrong pose keeps
  // its tight covariance: nothing but the other sensor shows that error.
  const double k = p.consistency_sigmas;
  return std::max(0.0, d * d - k * k * (var_v + var_l));
}

// Rule: the vision sample is the latest observation's yaw and offset of the navigation line
// that `seen` (the aisle in view, or null) prescribes, rated by the selected model. Its
// precision enters only when the laser's does too (improved model), else eq. 13 mixes by
// reliability alone.
YawSample Navigator::visionSample(const RouteLeg* seen) const {
  const NavigationParams& P = params_;
  YawSample vs;
  if (seen == nullptr || !vision_.valid) return vs;
  const int k = static_cast<int>(seen->line);
  vs.valid = true;
  vs.yaw = vision_.yaw[k];
  vs.lateral = vision_.lateral[k];
  vs.reliability = P.reliability_model == VisionReliabilityModel::Paper ? vision_.reliability_paper : vision_.reliability;
  if (P.reliability_model != VisionReliabilityModel::Paper && P.precision_weighting)
    vs.precision = 1.0 / visionLateralVariance(vision_.aisle_width, seen->width, P);
  vs.stamp = vision_.stamp;
  return vs;
}

// Rule: where no aisle is visible the laser steers alone: on transits (until the vision of an
// approached aisle sees it) and in the aisle-end zone, where the aisle's end lies inside the
// camera's view. In the end zone the vision still finishes the aisle when the laser is
// unusable there (lost in water, outside the aisle), rather than the robot stopping short.
FusionMode Navigator::allowedSources(const LegView& lv, bool approach_seen, bool laser_usable) const {
  const bool transit_on_laser = lv.leg->kind == RouteLeg::Kind::Transit && !approach_seen;
  const bool end_zone = lv.leg->kind == RouteLeg::Kind::Aisle && last_along_ > lv.length - params_.aisle_end_zone;
  if (transit_on_laser || (end_zone && laser_usable)) return FusionMode::LaserOnly;
  return params_.mode;
}

// Rule: the control law on the fused yaw. No fused value: ramp down to a stop and say why,
// except near the aisle's end, where the vision ends by design: in the aisle-end zone the
// robot drives the rest straight on odometry at half speed (at most aisle_end_zone metres
// blind, never on a transit). Further back, within vision_end_range, the same holds while
// the laser still measures the progress: in a wide aisle the far edge leaves the camera's
// view before the end zone (a 2.2 m aisle: ~3 m before the row end), and a vision-only
// robot that stopped there never finished its dry aisles; the laser's progress keeps the
// blind stretch bounded by where the robot really is, not by the commanded speed. A fused
// yaw beyond turn_in_place_yaw turns the robot in place until it is below
// turn_in_place_exit_yaw (hysteresis: leaving at the entry threshold drove the rest of a
// corner as an arc and entered the next aisle off its line). Otherwise pure pursuit.
NavOutput Navigator::control(const FusedYaw& f, const LegView& lv, double dt, NavOutput out) {
  const NavigationParams& P = params_;
  if (!f.valid) {
    turning_ = false;
    if (P.end_zone_dead_reckoning && lv.leg->kind == RouteLeg::Kind::Aisle) {
      const double remaining = lv.length - last_along_;
      if (remaining < P.aisle_end_zone)
        return finish(0.5 * P.max_vel_x, 0, dt, NavPhase::Following,
                      "aisle end: no usable source, odometry to the end (half speed)", out);
      if (progress_measured_ && remaining < P.vision_end_range)
        return finish(0.5 * P.max_vel_x, 0, dt, NavPhase::Following,
                      "aisle end in view: vision lost, straight to the end by the laser's progress (half speed)", out);
    }
    return finish(0, 0, dt, NavPhase::Stopping, "no usable source: " + f.reason, out);
  }
  turning_ = std::abs(f.yaw) > (turning_ ? P.turn_in_place_exit_yaw : P.turn_in_place_yaw);
  if (turning_) {
    const double wt = -std::copysign(P.max_vel_theta * std::min(1.0, std::abs(f.yaw)), f.yaw);
    return finish(0, wt, dt, NavPhase::Turning, "turning towards the path", out);
  }
  double vt, wt;
  lineFollowTarget(f.yaw, P.max_vel_x, P, &vt, &wt);
  return finish(vt, wt, dt, NavPhase::Following, f.reason, out);
}

NavOutput Navigator::step(double now, double dt) {
  const NavigationParams& P = params_;
  NavOutput out;
  out.leg = leg_;
  if (done()) return finish(0, 0, dt, NavPhase::Done, "route complete", out);

  const RouteLeg& leg = route_[leg_];
  LegView lv{&leg, legPath(leg, P.nav_fraction), 0.0};
  lv.length = std::hypot(lv.path.x1 - lv.path.x0, lv.path.y1 - lv.path.y0);

  out.on_aisle = leg.kind == RouteLeg::Kind::Aisle;
  // 1. The laser sample and the progress along the leg.
  double laser_along = 0;
  bool outside = false;
  const YawSample ls = laserSample(lv, now, &laser_along, &outside);
  const bool laser_usable = ls.valid && ls.reliability >= P.min_reliability;
  out.laser_outside_aisle = outside;
  out.progress_gated = updateProgress(ls, laser_along, lv.path, laser_usable, dt);
  out.along = last_along_;
  out.along_std = along_std_;
  out.remaining = std::max(0.0, lv.length - last_along_);
  out.yaw_laser = ls.yaw;
  if (ls.valid) out.lateral_laser = ls.lateral;

  // 2. Leg progress: a monitoring point reached starts its dwell; the leg's end (within
  // goal_tolerance, not while dwelling) moves on to the next leg, whose progress the next
  // laser pose sets.
  if (next_stop_ < leg.stops.size() && last_along_ >= leg.stops[next_stop_].first) {
    dwell_until_ = now + leg.stops[next_stop_].second;
    ++next_stop_;
  }
  const bool dwelling = now < dwell_until_;
  if (!dwelling && last_along_ >= lv.length - P.goal_tolerance) {
    ++leg_;
    next_stop_ = 0;
    last_along_ = 0;
    along_std_ = INFINITY;
    last_laser_stamp_ = -1;
    fusion_.reset();
    out.leg = leg_;
    if (done()) return finish(0, 0, dt, NavPhase::Done, "route complete", out);
    return finish(cmd_.v(), 0, dt, NavPhase::Following, "next leg", out);
  }

  // 3. The vision sample: on an aisle from a look-ahead before its start (a robot at the
  // start whose first laser pose lands just behind it must still see), or of the aisle a
  // transit leads into.
  const bool in_aisle = leg.kind == RouteLeg::Kind::Aisle && last_along_ >= -P.lookahead;
  const RouteLeg* approach = approachedAisle(lv, ls);
  out.approach = approach != nullptr;
  const YawSample vs = visionSample(in_aisle ? &leg : approach);
  out.yaw_vision = vs.yaw;
  if (vs.valid) out.lateral_vision = vs.lateral;

  // 4. The fusion of what this place allows.
  NavigationParams fp = P;
  fp.mode = allowedSources(lv, approach != nullptr && vs.valid, laser_usable);
  bool vg = false, lg = false;
  const double speed = std::isfinite(speed_) ? speed_ : cmd_.v();
  const FusedYaw f = fusion_.step(vs, ls, now, yaw_rate_, speed, fp, &vg, &lg);
  out.vision_gated = vg;
  out.laser_gated = lg;
  out.vision_fresh = f.vision_fresh;
  out.laser_fresh = f.laser_fresh;
  out.weight_vision = f.weight_vision;
  out.weight_laser = f.weight_laser;
  out.share_vision = f.share_vision;
  out.share_vision_lateral = f.share_vision_lateral;
  out.laser_excess_std = f.laser_excess_std;
  if (noiseEstimationActive(P)) {
    const SourceVariance sv = fusion_.noise().vision(), sl = fusion_.noise().laser();
    out.std_vision_yaw = std::sqrt(sv.yaw);
    out.std_vision_lateral = std::sqrt(sv.lateral);
    out.std_laser_yaw = std::sqrt(sl.yaw);
    out.std_laser_lateral = std::sqrt(sl.lateral);
  }
  out.fused_valid = f.valid;
  out.yaw_fused = f.yaw;
  out.lateral_fused = f.lateral;
  out.dominant = f.dominant;
  if (f.valid) out.heading_error = wrapAngle(f.yaw + std::atan2(-f.lateral, P.lookahead));

  // 5. The control law. At a monitoring point the robot stands still for the dwell time;
  // the fusion goes on (the estimate stays valid, and a wrapper around another planner can
  // tell a stop from a lost source).
  if (dwelling) {
    turning_ = false;
    return finish(0, 0, dt, NavPhase::Dwelling, "monitoring point", out);
  }
  return control(f, lv, dt, out);
}

}  // namespace composite_nav
