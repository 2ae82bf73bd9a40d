#include "composite_nav/noise_estimator.h"

#include <algorithm>
#include <cmath>

#include "composite_nav/angles.h"

namespace composite_nav {

namespace {
bool finite3(double a, double b, double c) { return std::isfinite(a) && std::isfinite(b) && std::isfinite(c); }

// Huber limit: r itself when within k sigmas of the current estimate (at least the floor),
// else k sigmas with r's sign. Without an estimate yet the residual passes whole.
double limited(double r, double q, double k, double floor_std) {
  if (!std::isfinite(q)) return r;
  const double lim = k * std::sqrt(std::max(q, floor_std * floor_std));
  return std::clamp(r, -lim, lim);
}

// One exponential update of the moments with weight a in (0, 1]; `sq` is the squared
// residual already corrected for the reference's own noise.
void updateMoments(ResidualMoments* mo, double r, double sq, double a) {
  mo->q = std::isfinite(mo->q) ? mo->q + a * (sq - mo->q) : sq;
  mo->m += a * (r - mo->m);
}
}  // namespace

void OdometryTrack::advance(double now, double speed, double yaw_rate, double history) {
  if (!std::isfinite(now)) return;
  if (!std::isfinite(speed)) speed = 0;
  if (!std::isfinite(yaw_rate)) yaw_rate = 0;
  if (hist_.empty() || now < hist_.back().t) {
    // First call, or time went back (a bag loop, a reset clock): a new track.
    hist_.clear();
    hist_.push_back({now, OdomPose{}});
    return;
  }
  const double dt = now - hist_.back().t;
  if (dt <= 0) return;
  OdomPose p = hist_.back().p;
  // Midpoint rule: exact for a constant-rate arc to second order.
  const double th = p.yaw + 0.5 * yaw_rate * dt;
  p.x += speed * std::cos(th) * dt;
  p.y += speed * std::sin(th) * dt;
  p.yaw += yaw_rate * dt;
  hist_.push_back({now, p});
  while (hist_.size() > 2 && hist_[1].t < now - history) hist_.pop_front();
}

bool OdometryTrack::poseAt(double t, OdomPose* pose) const {
  if (hist_.empty()) return false;
  if (!(t > hist_.front().t)) {
    *pose = hist_.front().p;
    return true;
  }
  if (t >= hist_.back().t) {
    *pose = hist_.back().p;
    return true;
  }
  // Samples are recent: search from the newest end.
  size_t i = hist_.size() - 1;
  while (i > 0 && hist_[i - 1].t > t) --i;
  const Stamped& a = hist_[i - 1];
  const Stamped& b = hist_[i];
  const double f = (b.t > a.t) ? (t - a.t) / (b.t - a.t) : 1.0;
  pose->x = a.p.x + f * (b.p.x - a.p.x);
  pose->y = a.p.y + f * (b.p.y - a.p.y);
  pose->yaw = a.p.yaw + f * (b.p.yaw - a.p.yaw);
  return true;
}

ImpliedLine ImpliedLine::fromSample(double yaw, double lateral, const OdomPose& pose, double lookahead) {
  ImpliedLine l;
  const double psi = yaw + std::atan2(-lateral, lookahead);  // heading relative to the path
  l.phi = wrapAngle(pose.yaw - psi);
  // The robot stands `lateral` to the left of the line: the foot point is p - lateral * n.
  l.qx = pose.x + lateral * std::sin(l.phi);
  l.qy = pose.y - lateral * std::cos(l.phi);
  l.valid = true;
  return l;
}

void ImpliedLine::predict(const OdomPose& pose, double lookahead, double* yaw, double* lateral) const {
  const double nx = -std::sin(phi), ny = std::cos(phi);
  *lateral = nx * (pose.x - qx) + ny * (pose.y - qy);
  const double psi = wrapAngle(pose.yaw - phi);
  *yaw = wrapAngle(psi + std::atan2(*lateral, lookahead));
}

bool SourceNoise::update(double yaw, double lateral, double stamp, const OdomPose& odom, double pvy, double pvl,
                         const NoiseEstimatorConfig& c) {
  if (!finite3(yaw, lateral, stamp) || !finite3(odom.x, odom.y, odom.yaw)) return false;
  if (last_stamp_ >= 0 && !(stamp > last_stamp_)) return false;
  if (!std::isfinite(yaw_.q) && std::isfinite(pvy) && pvy > 0) yaw_.q = pvy;
  if (!std::isfinite(lat_.q) && std::isfinite(pvl) && pvl > 0) lat_.q = pvl;
  const double dt = last_stamp_ >= 0 ? stamp - last_stamp_ : 0.0;
  last_stamp_ = stamp;
  last_ = ImpliedLine::fromSample(yaw, lateral, odom, c.lookahead);
  if (!ref_.valid) {
    ref_ = last_;
    return true;
  }
  double y_pred = 0, d_pred = 0;
  ref_.predict(odom, c.lookahead, &y_pred, &d_pred);
  const double ry = wrapAngle(yaw - y_pred), rd = lateral - d_pred;
  const double ryl = limited(ry, yaw_.q, c.huber_k, c.min_std_yaw), rdl = limited(rd, lat_.q, c.huber_k, c.min_std_lateral);
  // Weights of this sample: dt / tau for the moments, dt / ref_tau for the reference.
  // A long gap (a source back after a dropout) weighs at most as one full time constant.
  const double a = 1.0 - std::exp(-std::min(dt, c.tau) / c.tau);
  const double b = 1.0 - std::exp(-std::min(dt, c.ref_tau) / c.ref_tau);
  // The reference averages the source's own noise with weight b, so for white noise of
  // variance s^2 the residual has variance s^2 (1 + b / (2 - b)) = 2 s^2 / (2 - b).
  const double ref_share = 0.5 * (2.0 - b);
  updateMoments(&yaw_, ryl, ryl * ryl * ref_share, a);
  updateMoments(&lat_, rdl, rdl * rdl * ref_share, a);
  // Move the reference towards the sample by b, less for a limited (outlying) residual.
  double s = 1.0;
  if (std::abs(ry) > 0) s = std::min(s, std::abs(ryl) / std::abs(ry));
  if (std::abs(rd) > 0) s = std::min(s, std::abs(rdl) / std::abs(rd));
  const double w = b * s;
  const double phi = wrapAngle(ref_.phi + w * wrapAngle(last_.phi - ref_.phi));
  const double d_new = d_pred + w * rd;
  ref_.phi = phi;
  ref_.qx = odom.x + d_new * std::sin(phi);
  ref_.qy = odom.y - d_new * std::cos(phi);
  res_yaw_ = ryl;
  res_lat_ = rdl;
  res_stamp_ = stamp;
  return true;
}

bool FusionNoiseEstimator::add(int k, double yaw, double lateral, double stamp, double pvy, double pvl,
                               double other_fresh_for, const NoiseEstimatorConfig& c) {
  OdomPose pose;
  if (!odom_.poseAt(stamp, &pose)) return false;
  SourceNoise& me = src_[k];
  if (!me.update(yaw, lateral, stamp, pose, pvy, pvl, c)) return false;
  // The disagreement: this sample against the other source's latest line, carried to this
  // sample's pose by odometry (the two sources are sampled at different times).
  const SourceNoise& o = src_[1 - k];
  if (!(o.lastLine().valid && std::abs(stamp - o.lastStamp()) <= other_fresh_for)) return true;
  double yo = 0, dlo = 0;
  o.lastLine().predict(pose, c.lookahead, &yo, &dlo);
  const double dy = limited(wrapAngle(yaw - yo), d_yaw_, c.huber_k, c.min_std_yaw);
  const double dd = limited(lateral - dlo, d_lat_, c.huber_k, c.min_std_lateral);
  const double dt = d_stamp_ >= 0 ? std::max(0.0, stamp - d_stamp_) : 0.0;
  const double a = 1.0 - std::exp(-std::min(dt, c.tau) / c.tau);
  d_yaw_ = std::isfinite(d_yaw_) ? d_yaw_ + a * (dy * dy - d_yaw_) : dy * dy;
  d_lat_ = std::isfinite(d_lat_) ? d_lat_ + a * (dd * dd - d_lat_) : dd * dd;
  d_stamp_ = stamp;
  // The own noise: this sample's residual against its own reference, times its difference
  // from the other source. With r = e_k + c - (reference error) and diff = e_k - e_o, the
  // odometry's error c (common to both sources' residuals, absent from their difference)
  // and the other source's noise drop out of the mean: E[r diff] = var(e_k), plus, for a
  // source drifting away, its lag times its growing offset.
  // The difference is taken about its slow mean (time constant ref_tau, the reference's):
  // a standing offset between the two would otherwise multiply every residual's noise.
  // The product with that slow mean is the drift evidence: a source drifting away from the
  // other has residuals of the sign of the offset it builds.
  const double sign = k == 0 ? 1.0 : -1.0;  // the mean is kept as vision - laser
  const double b = 1.0 - std::exp(-std::min(dt, c.ref_tau) / c.ref_tau);
  mean_d_yaw_ = std::isfinite(mean_d_yaw_) ? mean_d_yaw_ + b * (sign * dy - mean_d_yaw_) : sign * dy;
  mean_d_lat_ = std::isfinite(mean_d_lat_) ? mean_d_lat_ + b * (sign * dd - mean_d_lat_) : sign * dd;
  if (me.residualStamp() != stamp) return true;
  OwnNoise& g = own_[k];
  const double ga = g.stamp >= 0 ? 1.0 - std::exp(-std::min(stamp - g.stamp, c.tau) / c.tau) : 1.0;
  const double fy = dy - sign * mean_d_yaw_, fl = dd - sign * mean_d_lat_;
  const double py = me.residualYaw() * fy, pl = me.residualLateral() * fl;
  const double ey = me.residualYaw() * sign * mean_d_yaw_, el = me.residualLateral() * sign * mean_d_lat_;
  auto ew = [&](double* x, double target, double init) {
    *x = std::isfinite(*x) ? *x + ga * (target - *x) : init;
  };
  ew(&g.yaw, py, std::isfinite(me.yaw().q) ? me.yaw().q : py);
  ew(&g.lateral, pl, std::isfinite(me.lateral().q) ? me.lateral().q : pl);
  ew(&g.drift_yaw, ey, ey);
  ew(&g.drift_lateral, el, el);
  g.stamp = stamp;
  return true;
}

SourceVariance FusionNoiseEstimator::variance(int k) const {
  // The own noise (from the product with the disagreement once the pair has been seen
  // together, else the self-consistency q), plus this source's share of the disagreement
  // the two own noises do not explain: a slow error of one of them that neither residual
  // shows (a consistently wrong line), shared out in proportion to the own noise.
  auto one = [&](double g_me, double q_me, double e_me, double g_ot, double q_ot, double e_ot, double d) -> double {
    const double sm = std::isfinite(g_me) ? std::max(0.0, g_me) : q_me;
    const double so = std::isfinite(g_ot) ? std::max(0.0, g_ot) : q_ot;
    if (!std::isfinite(sm)) return NAN;
    if (!std::isfinite(so) || !std::isfinite(d)) return sm;
    const double excess = std::max(0.0, d - sm - so);
    // By the drift evidence when there is any, else by the own noise.
    const double em = std::isfinite(e_me) ? std::max(0.0, e_me) : 0.0;
    const double eo = std::isfinite(e_ot) ? std::max(0.0, e_ot) : 0.0;
    double share = 0.5;
    if (em + eo > 0)
      share = em / (em + eo);
    else if (sm + so > 0)
      share = sm / (sm + so);
    return sm + share * excess;
  };
  const SourceNoise& me = src_[k];
  const SourceNoise& ot = src_[1 - k];
  const OwnNoise& gm = own_[k];
  const OwnNoise& go = own_[1 - k];
  SourceVariance v;
  v.yaw = one(gm.yaw, me.yaw().q, gm.drift_yaw, go.yaw, ot.yaw().q, go.drift_yaw, d_yaw_);
  v.lateral = one(gm.lateral, me.lateral().q, gm.drift_lateral, go.lateral, ot.lateral().q, go.drift_lateral, d_lat_);
  return v;
}

}  // namespace composite_nav
