#include "composite_nav/navigator_inputs.h"

#include <stdexcept>
#include <string>

namespace composite_nav {

Variant variantFromString(const std::string& name) {
  if (name == "improved") return Variant::Improved;
  if (name == "paper") return Variant::Paper;
  throw std::invalid_argument("unknown variant '" + name + "' (expected improved or paper)");
}

const char* variantName(Variant v) { return v == Variant::Paper ? "paper" : "improved"; }

VisionParams visionPreset(Variant v, VisionParams p) {
  p.edge_pairing = v != Variant::Paper;
  p.yaw_mode = v == Variant::Paper ? YawMode::Line : YawMode::LookAhead;
  // The paper searches the whole ROI at full resolution on every frame; the speed levers
  // (decimated search with full-resolution refinement, band tracking) are the improved
  // variant's, which keeps its own values from `p`.
  if (v == Variant::Paper) {
    p.decimation = 1;
    p.track_band_px = 0.0;
  }
  return p;
}

VisionParams visionParamsForAisle(VisionParams p, double width, NavLine line) {
  // 0 would mean "unknown" to the vision; an aisle always has a width.
  if (!(width > 0)) throw std::invalid_argument("aisle width must be > 0 m, got " + std::to_string(width));
  p.expected_width = width;
  p.nav_line = line;
  p.validate();
  return p;
}

NavigationParams navigationPreset(Variant v, NavigationParams p) {
  if (v == Variant::Paper) {
    p.reliability_model = VisionReliabilityModel::Paper;
    p.gating = false;
    p.smoothing_tau = 0.0;
    // eq. 13 weighs by the reliabilities alone: no online noise estimate either.
    p.noise_estimation = false;
    // eq. 13 is undefined only at R_v + R_l = 0: no threshold of ours beyond that.
    p.min_reliability = 1e-6;
  }
  return p;
}

VisionInput visionInput(const VisionResult& r, double stamp, YawMode yaw_mode) {
  VisionInput in;
  in.valid = r.valid;
  in.stamp = stamp;
  if (r.valid) {
    for (int k = 0; k < 2; ++k) {
      in.yaw[k] = yaw_mode == YawMode::Line ? r.yaw_line : r.yaw_lookaheads[k];
      in.lateral[k] = r.lateral_offsets[k];
    }
  }
  in.reliability = r.reliability_improved;
  in.reliability_paper = r.reliability_paper;
  if (r.valid) in.aisle_width = r.aisle_width;
  return in;
}

LaserInput laserInput(const LocalizerEstimate& e) {
  LaserInput in;
  in.valid = e.valid && e.state != LocalizerState::Uninitialized;
  in.stamp = e.stamp;
  in.x = e.pose.x;
  in.y = e.pose.y;
  in.yaw = e.pose.yaw;
  in.cov_xx = e.covariance(0, 0);
  in.cov_xy = e.covariance(0, 1);
  in.cov_yy = e.covariance(1, 1);
  in.match_score = e.state == LocalizerState::Tracking ? e.match_score : 0.0;
  return in;
}

}  // namespace composite_nav
