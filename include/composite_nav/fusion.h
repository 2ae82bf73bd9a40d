/**
 * @file fusion.h
 * @brief Reliability-weighted yaw fusion (paper eq. 13) with defined behaviour for
 *        zero reliabilities and stale sources. ROS-free; time is double seconds.
 *
 * Angles in rad, wrapped to (-pi, pi]. Reliabilities in [0, 1], higher is better
 * (the sign-fixed eq. 10 / eq. 12, see normalizeDecreasing() in vision.h).
 */
#pragma once

#include <cmath>
#include <string>

namespace composite_nav {

/** One source's latest estimate. */
struct YawSample {
  bool valid = false;   ///< false: the source had nothing usable
  double yaw = 0.0;     ///< heading error, rad
  double lateral = 0.0; ///< lateral offset from the line, m (+ left)
  double reliability = 0.0;  ///< [0,1]
  double stamp = -1.0;  ///< s; negative = never received
  /// Relative precision (1/m^2, any common scale) that multiplies the reliability in the
  /// mix of eq. 13 (inverse-variance weighting); 1 for both = the paper's eq. 13. Does not
  /// enter the usability threshold (min_reliability acts on the reliabilities alone).
  double precision = 1.0;
  /// Relative precision of the lateral offset for its own mix (same role as `precision`);
  /// NaN: the lateral is mixed with the yaw's share.
  double lateral_precision = NAN;
};

enum class FusionMode { Fusion = 0, VisionOnly = 1, LaserOnly = 2 };
enum class Source { None = 0, Vision = 1, Laser = 2 };

struct FusionParams {
  FusionMode mode = FusionMode::Fusion;
  double stale_timeout = 0.5;       ///< s; an older sample gets weight 0
  double min_reliability = 1e-3;    ///< total weight below this: no fused value
  /** Throws std::invalid_argument naming the bad field. */
  void validate() const;
};

struct FusedYaw {
  bool valid = false;
  std::string reason;  ///< "ok", "both_unreliable", "vision_stale", ...
  double yaw = 0.0;      ///< rad (0 when invalid)
  double lateral = 0.0;  ///< m (0 when invalid)
  double weight_vision = 0.0;  ///< effective reliabilities used, [0,1]
  double share_vision = 0.0;   ///< share of the vision in the fused yaw, [0,1] (reliability x precision)
  double share_vision_lateral = 0.0;  ///< share of the vision in the fused lateral offset, [0,1]
  double weight_laser = 0.0;
  bool vision_fresh = false;
  bool laser_fresh = false;
  Source dominant = Source::None;
  /// m, sqrt of the laser's excess variance from its disagreement with the vision
  /// (laserExcessVariance, navigation.h); 0 when the two agree or the check is off.
  double laser_excess_std = 0.0;
};

/**
 * eq. 13 as printed: (phi_v R_v + phi_l R_l) / (R_v + R_l). Precondition R_v + R_l > 0
 * (throws std::invalid_argument otherwise). For two angles on either side of +-pi use
 * fuseYaw(), which averages on the circle.
 */
double fuseEq13(double phi_v, double r_v, double phi_l, double r_l);

/**
 * Fuses the two sources at time `now` (s). A source contributes its reliability as weight
 * when it is valid, not stale (now - stamp <= stale_timeout, and not in the future by
 * more than that) and allowed by the mode; otherwise weight 0. The yaw is the weighted
 * mean computed as phi_l + w_v/(w_v+w_l) * wrap(phi_v - phi_l), identical to eq. 13 when
 * the two angles differ by less than pi; the lateral offset is mixed likewise, with the
 * shares of reliability x lateral_precision when both samples give one (else the yaw's). If
 * the total weight is below min_reliability the
 * result is invalid with a reason; callers must then not steer by it.
 */
FusedYaw fuseYaw(const YawSample& vision, const YawSample& laser, double now, const FusionParams& params);

}  // namespace composite_nav
