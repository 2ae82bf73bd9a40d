/**
 * @file messages.h
 * @brief The package's messages <-> the core structs. The nodelets publish through these and
 *        the fusion reads its inputs back through them, so the fusion nodelet calls the very
 *        core functions (navigator_inputs.h) that the Python closed loop calls.
 *
 * The round trip core -> message -> core is exact for every field the navigator uses
 * (doubles are carried as float64).
 */
#pragma once

#include <composite_nav/AisleObservation.h>
#include <composite_nav/LocalizerStatus.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>

#include "composite_nav/localizer.h"
#include "composite_nav/ros/conversions.h"
#include "composite_nav/vision.h"

namespace composite_nav {
namespace ros_conv {

/** Fills every field of `obs` but the header from a vision result and the yaw mode it ran with. */
void toMsg(const VisionResult& r, YawMode yaw_mode, AisleObservation* obs);

/** The vision result fields the navigator uses, back from a message; `*yaw_mode` from its field. */
VisionResult fromMsg(const AisleObservation& obs, YawMode* yaw_mode);

/** Fills every field of `st` but the header from an accepted estimate. */
void toMsg(const LocalizerEstimate& e, LocalizerStatus* st);

/** The estimate back from a message (stamp from the header). */
LocalizerEstimate fromMsg(const LocalizerStatus& st);

/**
 * amcl's pose message as a localizer estimate (for a fusion fed by amcl): the pose and the
 * x, y, yaw block of the covariance; the state counts as Tracking and the match score as
 * unknown (NaN). The stamp is the header's.
 */
LocalizerEstimate fromAmclPose(const geometry_msgs::PoseWithCovarianceStamped& msg);

/**
 * Checks a status message the fusion is about to use (valid ones only): a finite pose; a
 * covariance that is finite, symmetric, positive semi-definite (up to rounding), with
 * variances >= 0 and at most 1e4 m^2 (x, y) and 100 rad^2 (yaw); a match score in [0, 1]
 * or NaN (unknown). Empty when usable.
 */
InputProblem checkStatus(const LocalizerStatus& st);

/** amcl's pose for the fusion: a finite pose and covariance, and the x, y, yaw block of the
 *  covariance held to checkStatus's rules. */
InputProblem checkAmclPose(const geometry_msgs::PoseWithCovarianceStamped& msg);

/**
 * Checks an observation the fusion is about to use (valid ones only): finite look-ahead yaws
 * and offsets of both lines, a known yaw_mode (and a finite yaw_line in line mode),
 * reliabilities in [0, 1], yaws within [-pi, pi], lateral offsets within 10 m.
 */
InputProblem checkObservation(const AisleObservation& obs);

}  // namespace ros_conv
}  // namespace composite_nav
