#include "composite_nav/fusion.h"

#include <cmath>
#include <stdexcept>

#include "composite_nav/angles.h"

namespace composite_nav {

void FusionParams::validate() const {
  if (!(stale_timeout > 0)) throw std::invalid_argument("FusionParams.stale_timeout must be > 0");
  if (!(min_reliability > 0 && min_reliability < 1))
    throw std::invalid_argument("FusionParams.min_reliability must be in (0, 1)");
}

double fuseEq13(double phi_v, double r_v, double phi_l, double r_l) {
  const double s = r_v + r_l;
  if (!(s > 0)) throw std::invalid_argument("fuseEq13: R_vision + R_laser must be > 0");
  return (phi_v * r_v + phi_l * r_l) / s;
}

namespace {
bool fresh(const YawSample& s, double now, double timeout) {
  return s.valid && s.stamp >= 0 && std::isfinite(s.yaw) && now - s.stamp <= timeout && s.stamp - now <= timeout;
}
double clamp01(double r) { return std::isfinite(r) ? std::fmin(1.0, std::fmax(0.0, r)) : 0.0; }
}  // namespace

FusedYaw fuseYaw(const YawSample& v, const YawSample& l, double now, const FusionParams& p) {
  FusedYaw f;
  f.vision_fresh = fresh(v, now, p.stale_timeout);
  f.laser_fresh = fresh(l, now, p.stale_timeout);
  const bool use_v = f.vision_fresh && p.mode != FusionMode::LaserOnly;
  const bool use_l = f.laser_fresh && p.mode != FusionMode::VisionOnly;
  f.weight_vision = use_v ? clamp01(v.reliability) : 0.0;
  f.weight_laser = use_l ? clamp01(l.reliability) : 0.0;
  // Single-source modes steer by their source whatever its reliability: that is the
  // paper's vision-only / laser-only baseline.
  if (p.mode == FusionMode::VisionOnly && use_v) f.weight_vision = 1.0;
  if (p.mode == FusionMode::LaserOnly && use_l) f.weight_laser = 1.0;
  const double s = f.weight_vision + f.weight_laser;
  if (s < p.min_reliability) {
    if (!use_v && !use_l)
      f.reason = (p.mode == FusionMode::Fusion) ? "both_stale_or_invalid"
                 : (p.mode == FusionMode::VisionOnly ? "vision_stale_or_invalid" : "laser_stale_or_invalid");
    else
      f.reason = "both_unreliable";
    return f;
  }
  // Mixing share: reliability x precision (inverse-variance weighting when the sources
  // give their precision); with equal precisions this is eq. 13 exactly.
  const double pv = f.weight_vision * (std::isfinite(v.precision) && v.precision > 0 ? v.precision : 0.0);
  const double pl = f.weight_laser * (std::isfinite(l.precision) && l.precision > 0 ? l.precision : 0.0);
  const double a = (pv + pl > 0) ? pv / (pv + pl) : f.weight_vision / s;
  f.share_vision = a;
  const double lv = use_v ? v.yaw : 0.0, ll = use_l ? l.yaw : 0.0;
  f.yaw = (f.weight_laser == 0.0) ? wrapAngle(lv) : wrapAngle(ll + a * wrapAngle(lv - ll));
  // The lateral offset has its own noise (a source can be good at one and poor at the
  // other): its own precisions when both give one.
  double a_lat = a;
  if (std::isfinite(v.lateral_precision) && std::isfinite(l.lateral_precision) && v.lateral_precision > 0 &&
      l.lateral_precision > 0) {
    const double qv = f.weight_vision * v.lateral_precision, ql = f.weight_laser * l.lateral_precision;
    if (qv + ql > 0) a_lat = qv / (qv + ql);
  }
  f.share_vision_lateral = a_lat;
  f.lateral = a_lat * (use_v ? v.lateral : 0.0) + (1.0 - a_lat) * (use_l ? l.lateral : 0.0);
  f.dominant = a >= 0.5 ? Source::Vision : Source::Laser;
  f.valid = true;
  f.reason = !use_v ? "vision_unavailable" : (!use_l ? "laser_unavailable" : "ok");
  if (p.mode != FusionMode::Fusion) f.reason = "ok";
  return f;
}

}  // namespace composite_nav
