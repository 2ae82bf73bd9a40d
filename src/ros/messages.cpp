#include "composite_nav/ros/messages.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace composite_nav {
namespace ros_conv {

namespace {
bool finite(double x) { return std::isfinite(x); }
bool unitInterval(double x) { return std::isfinite(x) && x >= 0.0 && x <= 1.0; }
constexpr double kMaxLateralOffset = 10.0;  // m

}  // namespace

void toMsg(const VisionResult& r, YawMode yaw_mode, AisleObservation* obs) {
  obs->valid = r.valid;
  obs->reason = r.reason;
  obs->nav_line = static_cast<uint8_t>(r.nav_line);
  obs->yaw_mode = static_cast<uint8_t>(yaw_mode);
  obs->yaw = r.yaw;
  obs->yaw_line = r.yaw_line;
  obs->yaw_lookahead = r.yaw_lookahead;
  obs->lateral_offset = r.lateral_offset;
  obs->aisle_width = r.aisle_width;
  for (int k = 0; k < 2; ++k) {
    obs->lateral_offsets[k] = r.lateral_offsets[k];
    obs->yaw_lookaheads[k] = r.yaw_lookaheads[k];
  }
  obs->reliability = r.reliability;
  obs->reliability_paper = r.reliability_paper;
  obs->reliability_improved = r.reliability_improved;
  obs->width_variance = r.width_variance;
  obs->saturated_fraction = r.saturated_fraction;
  obs->edge_parallelism = r.edge_parallelism;
  obs->edge_residual = r.edge_residual;
  obs->gamma = r.gamma;
  obs->n_lines = static_cast<uint32_t>(r.n_lines);
  for (int i = 0; i < 4; ++i) {
    obs->left_edge[i] = r.left_edge[i];
    obs->right_edge[i] = r.right_edge[i];
    obs->left_nav[i] = r.left_nav[i];
    obs->right_nav[i] = r.right_nav[i];
  }
}

VisionResult fromMsg(const AisleObservation& obs, YawMode* yaw_mode) {
  VisionResult r;
  r.valid = obs.valid;
  r.reason = obs.reason;
  r.nav_line = obs.nav_line == AisleObservation::LINE_RIGHT ? NavLine::Right : NavLine::Left;
  *yaw_mode = obs.yaw_mode == AisleObservation::YAW_LINE ? YawMode::Line : YawMode::LookAhead;
  r.yaw = obs.yaw;
  r.yaw_line = obs.yaw_line;
  r.yaw_lookahead = obs.yaw_lookahead;
  r.lateral_offset = obs.lateral_offset;
  r.aisle_width = obs.aisle_width;
  for (int k = 0; k < 2; ++k) {
    r.lateral_offsets[k] = obs.lateral_offsets[k];
    r.yaw_lookaheads[k] = obs.yaw_lookaheads[k];
  }
  r.reliability = obs.reliability;
  r.reliability_paper = obs.reliability_paper;
  r.reliability_improved = obs.reliability_improved;
  r.width_variance = obs.width_variance;
  r.saturated_fraction = obs.saturated_fraction;
  r.edge_parallelism = obs.edge_parallelism;
  r.edge_residual = obs.edge_residual;
  r.gamma = obs.gamma;
  r.n_lines = static_cast<int>(obs.n_lines);
  return r;
}

void toMsg(const LocalizerEstimate& e, LocalizerStatus* st) {
  st->valid = e.valid;
  st->reason = e.reason;
  st->state = static_cast<uint8_t>(e.state);
  st->pose.x = e.pose.x;
  st->pose.y = e.pose.y;
  st->pose.theta = e.pose.yaw;
  for (int i = 0; i < 9; ++i) st->covariance[i] = e.covariance(i / 3, i % 3);
  st->ellipse_major = e.ellipse_major;
  st->ellipse_minor = e.ellipse_minor;
  st->ellipse_angle = e.ellipse_angle;
  st->particles = static_cast<uint32_t>(std::max(0, e.particles));
  st->match_score = e.match_score;
  st->filter_updated = e.filter_updated;
}

LocalizerEstimate fromMsg(const LocalizerStatus& st) {
  LocalizerEstimate e;
  e.valid = st.valid;
  e.reason = st.reason;
  e.state = st.state <= LocalizerStatus::STATE_LOST ? static_cast<LocalizerState>(st.state) : LocalizerState::Lost;
  e.stamp = st.header.stamp.toSec();
  e.pose.x = st.pose.x;
  e.pose.y = st.pose.y;
  e.pose.yaw = st.pose.theta;
  for (int i = 0; i < 9; ++i) e.covariance(i / 3, i % 3) = st.covariance[i];
  e.ellipse_major = st.ellipse_major;
  e.ellipse_minor = st.ellipse_minor;
  e.ellipse_angle = st.ellipse_angle;
  e.particles = static_cast<int>(st.particles);
  e.match_score = st.match_score;
  e.filter_updated = st.filter_updated;
  return e;
}

LocalizerEstimate fromAmclPose(const geometry_msgs::PoseWithCovarianceStamped& msg) {
  LocalizerEstimate e;
  e.valid = true;
  e.reason = "amcl_pose";
  e.state = LocalizerState::Tracking;
  e.stamp = msg.header.stamp.toSec();
  const auto& q = msg.pose.pose.orientation;
  e.pose.x = msg.pose.pose.position.x;
  e.pose.y = msg.pose.pose.position.y;
  e.pose.yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
  const int idx[3] = {0, 1, 5};  // x, y, yaw in the 6x6 (x y z roll pitch yaw)
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) e.covariance(i, j) = msg.pose.covariance[idx[i] * 6 + idx[j]];
  e.match_score = NAN;
  return e;
}

namespace {
// Beyond these a covariance says nothing a reliability model can use (the laser reliabilities
// are 0 from a 0.15-0.3 m standard deviation on), and a garbage value (1e300) is refused
// before it reaches a square root or a product. 1e4 m^2 (100 m std) stays above what a
// global localisation legitimately reports over a large building, 100 rad^2 above a
// uniform yaw's pi^2 / 3.
constexpr double kMaxVarianceXY = 1e4;   // m^2
constexpr double kMaxVarianceYaw = 100;  // rad^2

const char* const kCovName[3] = {"x", "y", "yaw"};

/** A pose covariance (x, y, yaw) usable as one: finite, non-negative and bounded variances,
 *  symmetric, positive semi-definite (up to rounding). */
InputProblem checkCovariance(const Eigen::Matrix3d& C) {
  if (!C.allFinite()) return {"non-finite covariance", ""};
  for (int i = 0; i < 3; ++i)
    if (C(i, i) < 0) return {"negative variance", joined("var(", kCovName[i], ") = ", C(i, i))};
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      // Rounding (a covariance rotated into the map frame) leaves asymmetries near 1e-16
      // of the entries' scale; a sender that fills the two triangles differently does not.
      const double tol = 1e-9 * std::sqrt(C(i, i) * C(j, j)) + 1e-18;
      if (std::abs(C(i, j) - C(j, i)) > tol)
        return {"covariance not symmetric", joined("cov(", kCovName[i], ", ", kCovName[j], ") = ", C(i, j), " but cov(",
                                                kCovName[j], ", ", kCovName[i], ") = ", C(j, i))};
    }
  for (int i = 0; i < 3; ++i) {
    const double bound = i < 2 ? kMaxVarianceXY : kMaxVarianceYaw;
    if (C(i, i) > bound)
      return {"variance too large", joined("var(", kCovName[i], ") = ", C(i, i), " > ", bound, i < 2 ? " m^2" : " rad^2")};
  }
  const Eigen::Matrix3d S = 0.5 * (C + C.transpose());
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S, Eigen::EigenvaluesOnly).eigenvalues();
  // Eigenvalues come sorted; a singular (perfectly correlated) covariance may round to a
  // tiny negative one.
  if (ev(0) < -1e-9 * std::max(ev(2), 0.0) - 1e-18)
    return {"covariance not positive semi-definite", joined("smallest eigenvalue ", ev(0))};
  return {};
}
}  // namespace

InputProblem checkStatus(const LocalizerStatus& st) {
  if (!st.valid) return {};
  if (!finite(st.pose.x) || !finite(st.pose.y) || !finite(st.pose.theta)) return {"non-finite pose", ""};
  Eigen::Matrix3d C;
  for (int i = 0; i < 9; ++i) C(i / 3, i % 3) = st.covariance[i];
  const InputProblem cov = checkCovariance(C);
  if (!cov.ok()) return cov;
  if (!std::isnan(st.match_score) && !unitInterval(st.match_score))
    return {"match_score outside [0, 1]", joined("match_score = ", st.match_score)};
  return {};
}

InputProblem checkAmclPose(const geometry_msgs::PoseWithCovarianceStamped& msg) {
  for (double c : msg.pose.covariance)
    if (!finite(c)) return {"non-finite covariance", ""};
  const auto& p = msg.pose.pose;
  if (!finite(p.position.x) || !finite(p.position.y) || !finite(p.orientation.x) || !finite(p.orientation.y) ||
      !finite(p.orientation.z) || !finite(p.orientation.w))
    return {"non-finite pose", ""};
  return checkCovariance(fromAmclPose(msg).covariance);
}

InputProblem checkObservation(const AisleObservation& obs) {
  if (!obs.valid) return {};
  for (int k = 0; k < 2; ++k)
    if (!finite(obs.yaw_lookaheads[k]) || !finite(obs.lateral_offsets[k]))
      return {"non-finite yaw_lookaheads/lateral_offsets", ""};
  if (obs.yaw_mode > AisleObservation::YAW_LINE) return {"unknown yaw_mode", joined("yaw_mode = ", int(obs.yaw_mode))};
  const bool line = obs.yaw_mode == AisleObservation::YAW_LINE;
  if (line && !finite(obs.yaw_line)) return {"non-finite yaw_line", ""};
  if (!unitInterval(obs.reliability_improved) || !unitInterval(obs.reliability_paper))
    return {"reliability outside [0, 1] or not finite",
            joined("reliability_improved = ", obs.reliability_improved, ", reliability_paper = ", obs.reliability_paper)};
  // A heading error is an angle, and an offset from a navigation line lies within the aisle:
  // the vision accepts no aisle wider than 10 m (max_aisle_width's range).
  for (int k = 0; k < 2; ++k)
    if (std::abs(obs.yaw_lookaheads[k]) > M_PI)
      return {"yaw outside [-pi, pi]", joined("yaw_lookaheads[", k, "] = ", obs.yaw_lookaheads[k])};
  if (line && std::abs(obs.yaw_line) > M_PI) return {"yaw outside [-pi, pi]", joined("yaw_line = ", obs.yaw_line)};
  for (int k = 0; k < 2; ++k)
    if (std::abs(obs.lateral_offsets[k]) > kMaxLateralOffset)
      return {"lateral offset beyond 10 m", joined("lateral_offsets[", k, "] = ", obs.lateral_offsets[k], " m")};
  return {};
}

}  // namespace ros_conv
}  // namespace composite_nav
