/** @file angles.h @brief Angle helpers (rad). ROS-free. */
#pragma once

#include <cmath>

namespace composite_nav {

/** Wraps an angle to (-pi, pi]. */
inline double wrapAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0) a += 2.0 * M_PI;
  return a - M_PI;
}

}  // namespace composite_nav
