/**
 * @file navigator_inputs.h
 * @brief The one mapping from the sensor stages' outputs to the navigator's inputs, and the
 *        variant presets. The fusion nodelet, the nav_core plugin and the Python closed loop
 *        all call these functions (the nodelet after converting its messages back into the
 *        core structs, include/composite_nav/ros/messages.h), so what is measured is what runs.
 *
 * ROS-free; time is double seconds; poses in `map` (m, rad), covariances in m^2.
 */
#pragma once

#include "composite_nav/localizer.h"
#include "composite_nav/navigation.h"
#include "composite_nav/vision.h"

namespace composite_nav {

/** Which pipeline runs: the paper's as published, or the package's improved one. */
enum class Variant { Improved = 0, Paper = 1 };

/** "improved" / "paper" -> Variant; throws std::invalid_argument naming the text otherwise. */
Variant variantFromString(const std::string& name);
const char* variantName(Variant v);

/**
 * The vision stage's preset for a variant. Paper: the extreme-slope edge rule (no pairing),
 * the eq. 7 yaw (heading error against the navigation line's direction) and the search of the
 * whole ROI at full resolution on every frame (decimation 1, track_band_px 0). Improved: edge
 * pairing and the look-ahead yaw; the speed levers keep their values in `base`. Every other
 * field keeps its value in `base`.
 */
VisionParams visionPreset(Variant v, VisionParams base = VisionParams{});

/**
 * The navigator's preset for a variant. Paper: eq. 13 on the paper's reliabilities (eq. 8-10
 * and the ellipse-only eq. 11-12), no gating, no smoothing, no online noise estimation
 * (noise_estimation off), and no threshold beyond the
 * paper's own (eq. 13 is undefined only at R_v + R_l = 0). Improved: `base` as it is
 * (the improved reliabilities, gating and smoothing are the defaults).
 */
NavigationParams navigationPreset(Variant v, NavigationParams base = NavigationParams{});

/**
 * The vision's parameters for the aisle the robot is in or heading for
 * (Navigator::aisleAhead): `base` with that aisle's `width` (m) as expected_width and its
 * navigation line as nav_line; validated (throws std::invalid_argument for a width outside
 * expected_width's range). Aisles of one route differ in width, and a pair of edges that
 * fits one aisle's width is rejected, and rated unreliable, in another: the vision nodelet
 * applies this when the fusion nodelet announces the next aisle (topic aisle_ahead, Vision.cfg
 * follow_route), the Python closed loop whenever Navigator::aisleAhead changes.
 */
VisionParams visionParamsForAisle(VisionParams base, double width, NavLine line);

/**
 * One camera frame's result -> the navigator's vision input.
 * `yaw_mode` is the mode the vision ran with: LookAhead gives each navigation line its own
 * look-ahead yaw; Line (eq. 7) gives both lines the eq. 7 yaw of the configured line (the
 * two navigation lines are parallel to the aisle edges' bisector, so eq. 7 does not depend
 * on the line). Invalid results give an invalid input with the stamp kept, so the navigator
 * drops the vision at once instead of steering by the previous frame until it goes stale.
 */
VisionInput visionInput(const VisionResult& r, double stamp, YawMode yaw_mode);

/**
 * One localizer estimate -> the navigator's laser input. The pose counts as soon as the
 * filter is initialised (as amcl publishes it whatever its state); how far to trust it is
 * the navigator's reliability model: the covariance always, and the scan-match score,
 * which is taken as 0 unless the filter is Tracking.
 */
LaserInput laserInput(const LocalizerEstimate& e);

}  // namespace composite_nav
