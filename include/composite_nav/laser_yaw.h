/**
 * @file laser_yaw.h
 * @brief Laser half of the method as free functions: eq. 5 heading error towards a
 *        look-ahead point on the straight inspection path, the signed cross-track
 *        distance, and eq. 11-12 reliability (sign fixed: it falls as the ellipse grows).
 *
 * ROS-free, no state. Poses in `map` (m, rad); signs per doc/CONVENTIONS.md: yaw =
 * robot heading minus the direction to the target (positive: the robot points left of
 * it), cross-track positive when the robot is left of the path (looking from start to end).
 */
#pragma once

namespace composite_nav {

/** The straight inspection path, start -> end in `map`. Must have non-zero length. */
struct PathSegment {
  double x0 = 0.0, y0 = 0.0, x1 = 1.0, y1 = 0.0;
};

struct LaserYawResult {
  double yaw = 0.0;          ///< eq. 5: wrap(theta - atan2(py - y, px - x)), rad
  double cross_track = 0.0;  ///< signed distance from the path line, + left, m
  double along = 0.0;        ///< arc length of the robot's projection from the start, m
  double target_x = 0.0, target_y = 0.0;  ///< look-ahead point P
};

/**
 * Target P = projection of (x, y) on the path's line + `lookahead` along the path
 * direction (the line is extended past its ends, so P is defined before the start and
 * past the end). Throws std::invalid_argument for a zero-length path, a negative or
 * non-finite look-ahead, or a non-finite pose.
 */
LaserYawResult laserYaw(double x, double y, double theta, const PathSegment& path, double lookahead);

/** Signed distance of (x, y) from the path line, + left. Throws like laserYaw(). */
double crossTrack(double x, double y, const PathSegment& path);

/**
 * 1-sigma semi-axes of the xy error ellipse of a 2x2 covariance [cxx cxy; cxy cyy] and the
 * major axis angle (rad, in (-pi/2, pi/2]). Negative eigenvalues (round-off) clamp to 0.
 */
void errorEllipse(double cxx, double cxy, double cyy, double* major, double* minor, double* angle);

/**
 * eq. 11-12 with the sign fixed: clamp((r_max - e) / (r_max - r_min), 0, 1), where e is
 * the ellipse size sqrt(major^2 + minor^2) (the RMS position standard deviation). When
 * match_good > match_min the result is multiplied by clamp((match - match_min) /
 * (match_good - match_min), 0, 1): a scan that disagrees with the map lowers the reliability
 * even when the particle cloud is tight. Throws std::invalid_argument if r_max <= r_min.
 * Returns 0 for non-finite inputs.
 */
double laserReliability(double major, double minor, double r_min, double r_max, double match = 1.0,
                        double match_min = 0.0, double match_good = 0.0);

}  // namespace composite_nav
