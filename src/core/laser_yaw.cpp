// eq. 5 laser yaw, cross-track, error ellipse and eq. 11-12 reliability.
#include "composite_nav/laser_yaw.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "composite_nav/angles.h"

namespace composite_nav {

namespace {
void checkPath(const PathSegment& p) {
  if (!std::isfinite(p.x0) || !std::isfinite(p.y0) || !std::isfinite(p.x1) || !std::isfinite(p.y1))
    throw std::invalid_argument("path: end points must be finite");
  if (std::hypot(p.x1 - p.x0, p.y1 - p.y0) < 1e-9) throw std::invalid_argument("path: start and end coincide");
}
}  // namespace

double crossTrack(double x, double y, const PathSegment& p) {
  checkPath(p);
  if (!std::isfinite(x) || !std::isfinite(y)) throw std::invalid_argument("crossTrack: pose must be finite");
  const double L = std::hypot(p.x1 - p.x0, p.y1 - p.y0);
  const double ux = (p.x1 - p.x0) / L, uy = (p.y1 - p.y0) / L;
  // z of u x (r - p0): positive when the point is on the left of the direction.
  return ux * (y - p.y0) - uy * (x - p.x0);
}

LaserYawResult laserYaw(double x, double y, double theta, const PathSegment& p, double lookahead) {
  checkPath(p);
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(theta))
    throw std::invalid_argument("laserYaw: pose must be finite");
  if (!std::isfinite(lookahead) || lookahead < 0) throw std::invalid_argument("laserYaw: lookahead must be >= 0");
  const double L = std::hypot(p.x1 - p.x0, p.y1 - p.y0);
  const double ux = (p.x1 - p.x0) / L, uy = (p.y1 - p.y0) / L;
  LaserYawResult r;
  r.along = ux * (x - p.x0) + uy * (y - p.y0);
  r.cross_track = ux * (y - p.y0) - uy * (x - p.x0);
  r.target_x = p.x0 + (r.along + lookahead) * ux;
  r.target_y = p.y0 + (r.along + lookahead) * uy;
  // With lookahead 0 and the robot on the line the target is the robot itself; fall back
  // to the path direction (the limit of the look-ahead direction).
  const double dx = r.target_x - x, dy = r.target_y - y;
  const double dir = (std::hypot(dx, dy) < 1e-12) ? std::atan2(uy, ux) : std::atan2(dy, dx);
  r.yaw = wrapAngle(theta - dir);
  return r;
}

void errorEllipse(double cxx, double cxy, double cyy, double* major, double* minor, double* angle) {
  const double tr = 0.5 * (cxx + cyy);
  const double d = std::sqrt(std::max(0.0, 0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy));
  const double l1 = std::max(0.0, tr + d), l2 = std::max(0.0, tr - d);
  *major = std::sqrt(l1);
  *minor = std::sqrt(l2);
  double a = 0.5 * std::atan2(2.0 * cxy, cxx - cyy);
  if (a <= -M_PI / 2) a += M_PI;
  *angle = a;
}

double laserReliability(double major, double minor, double r_min, double r_max, double match, double match_min,
                        double match_good) {
  if (!(r_max > r_min)) throw std::invalid_argument("laserReliability: r_max must be > r_min");
  if (!std::isfinite(major) || !std::isfinite(minor) || !std::isfinite(match)) return 0.0;
  const double e = std::hypot(major, minor);
  double r = std::clamp((r_max - e) / (r_max - r_min), 0.0, 1.0);
  if (match_good > match_min) r *= std::clamp((match - match_min) / (match_good - match_min), 0.0, 1.0);
  return r;
}

}  // namespace composite_nav
