/**
 * @file synthetic_aisle.h
 * @brief Renders an aisle image whose right answer is known by construction (for tests,
 *        the benchmark and the demo before the simulator). ROS-free.
 *
 * The aisle is straight: floor between two vertical cage faces. The robot stands at
 * lateral position `robot_y` from the aisle centre (m, + left) with heading `robot_yaw`
 * relative to the aisle direction (rad, + left). Pixels are ray cast exactly through
 * CameraModel, so the floor/cage boundary is the true edge line.
 */
#pragma once

#include <opencv2/core.hpp>

#include "composite_nav/camera_model.h"

namespace composite_nav {

struct SyntheticAisle {
  double width = 1.2;       ///< m
  double robot_y = 0.2;     ///< m from the aisle centre, + left
  double robot_yaw = 0.0;   ///< rad relative to the aisle direction
  double cage_height = 1.6; ///< m
  int floor_grey = 170;
  int cage_grey = 60;
  bool draw_left = true;    ///< false: the left side is open floor (no edge)
  bool draw_right = true;
  double noise_sigma = 4.0; ///< grey levels of Gaussian noise
  double glare = 0.0;       ///< 0..1: strength of a saturating sun patch over the left edge
  unsigned seed = 1;
  /// Fine wire mesh on both cage faces instead of the coarse bars: vertical wires every
  /// mesh_spacing m, horizontal ones every 2 x mesh_spacing, mesh_wire m thick, grey
  /// mesh_grey; below mesh_base m a plain strip (cage_grey + 20). 0 = off (the coarse bars).
  double mesh_spacing = 0.0;
  double mesh_wire = 0.003;
  int mesh_grey = 120;
  double mesh_base = 0.15;
  /// Rays per pixel along each axis, averaged (an antialiased render of fine detail, as a
  /// real lens integrates it); 1 = one ray through the pixel centre.
  int supersample = 1;
};

/** Renders a BGR image of camera.width x camera.height. */
cv::Mat renderSyntheticAisle(const CameraModel& camera, const SyntheticAisle& aisle);

}  // namespace composite_nav
