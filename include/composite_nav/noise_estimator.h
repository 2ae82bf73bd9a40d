/**
 * @file noise_estimator.h
 * @brief Online noise estimation for the yaw fusion: how noisy each source is now, measured
 *        against the robot's own odometry and against the other source, instead of a
 *        constant found on one house.
 *
 * Self-consistency. While the robot follows one straight path (one leg), every sample of a
 * source (look-ahead yaw y, rad; lateral offset d, m, + left) says where that path lies:
 * with the odometry pose (x, y, theta) at the sample's stamp it is a straight line in the
 * odometry frame, of direction phi = theta - psi (psi = y + atan2(-d, L), the heading
 * relative to the path, L the look-ahead) through the foot point p - d n (n the line's left
 * normal). The path does not move and odometry is good over a few seconds, so a good source
 * gives the same line sample after sample. Each source keeps a reference line, the
 * exponentially smoothed (time constant ref_tau), Huber-limited average of its own lines;
 * a new sample's residual is what it reads minus what its reference line predicts at the
 * sample's odometry pose. Per source and per quantity (yaw, lateral) the estimator keeps the
 * exponentially weighted (time constant tau) mean square q and mean m of the residuals
 * (each residual limited to huber_k sigmas first):
 *  - white noise of variance s^2 gives q = s^2 (the reference's own share is divided out)
 *    and m ~ 0;
 *  - a drift that odometry does not explain (a localizer sliding sideways while its
 *    covariance stays tight) lags the reference and gives a persistent m of one sign;
 *  - an outlier counts at most huber_k sigmas, so one bad frame neither takes the weight
 *    away at once nor drags the reference.
 *
 * Disagreement. With a common truth, the mean square of the difference of the two sources
 * is D = s_v^2 + s_l^2 + (bias_v - bias_l)^2. D is tracked like q (each new sample against
 * the other source's latest line, carried to this sample's pose by odometry). What the
 * self-consistency does not explain, E = max(0, D - q_v - q_l), is a bias one source has;
 * it is given to the sources in proportion to their drift evidence m^2 (when neither shows
 * any, in proportion to q). The variance of source s is q_s + E share_s, and the fusion
 * weighs by its inverse.
 *
 * What it cannot see: a source whose lines are consistently wrong in a way odometry explains
 * too (a pose rotated about the start with a heading to match): its residuals show no drift,
 * and E is then split by q alone.
 *
 * Priors: before a source's first residual its variance is the prior passed in (a localizer's
 * covariance, a nominal vision std); each update keeps the old value with weight exp(-dt/tau),
 * so the prior's influence is exp(-t/tau) after t seconds of samples. A new leg drops the
 * reference lines and keeps the variances.
 *
 * ROS-free; time in s, angles in rad, lengths in m; the odometry frame is any fixed planar
 * frame (only differences over a few seconds are used). Not thread-safe.
 */
#pragma once

#include <cmath>
#include <deque>

namespace composite_nav {

/** Settings (NavigationParams: noise_tau, noise_ref_tau, noise_huber, lookahead). */
struct NoiseEstimatorConfig {
  double tau = 0.4;        ///< s, time constant of the variances (> 0)
  double ref_tau = 2.0;    ///< s, time constant of each source's reference line and of D (> 0)
  double huber_k = 3.0;    ///< sigmas; larger residuals count as this many (>= 1)
  double lookahead = 1.5;  ///< m, the look-ahead of the yaws (y = psi + atan2(d, L))
  /// Smallest std the Huber limit assumes (rad, m): a source that has been exact so far
  /// still gets its next residual limited, not passed whole.
  double min_std_yaw = 1e-3, min_std_lateral = 1e-3;
};

/** A planar pose in the odometry frame: m, m, rad (not wrapped). */
struct OdomPose {
  double x = 0, y = 0, yaw = 0;
};

/**
 * Dead reckoning from (speed, yaw rate) with a short history, so that a sample is placed at
 * its own stamp rather than at the control step that consumed it.
 */
class OdometryTrack {
 public:
  /** Integrates from the previous call to `now` (s) with speed (m/s, forward) and yaw rate
   *  (rad/s); the first call, or a step back in time, only (re)starts the track. Non-finite
   *  rates count as 0. Keeps about `history` s of poses. */
  void advance(double now, double speed, double yaw_rate, double history = 5.0);
  /** The pose at time t (s), linearly interpolated and clamped to the poses kept. False
   *  (pose untouched) before the first advance(). */
  bool poseAt(double t, OdomPose* pose) const;
  void reset() { hist_.clear(); }

 private:
  struct Stamped {
    double t;
    OdomPose p;
  };
  std::deque<Stamped> hist_;
};

/** The straight line a sample implies, in the odometry frame. */
struct ImpliedLine {
  bool valid = false;
  double phi = 0;        ///< direction, rad
  double qx = 0, qy = 0; ///< a point on it, m
  /** What a source would read at `pose` if the path were this line: look-ahead yaw (rad)
   *  and lateral offset (m, + left). */
  void predict(const OdomPose& pose, double lookahead, double* yaw, double* lateral) const;
  static ImpliedLine fromSample(double yaw, double lateral, const OdomPose& pose, double lookahead);
};

/** Exponentially weighted moments of one residual stream. */
struct ResidualMoments {
  double q = NAN;  ///< mean square (the variance estimate before the disagreement share)
  double m = 0;    ///< mean (drift evidence)
};

/** One source's self-consistency state. */
class SourceNoise {
 public:
  /**
   * Feeds one new sample (once per sample, not per control step): look-ahead yaw (rad),
   * lateral offset (m), stamp (s), the odometry pose at the stamp, and the priors (rad^2,
   * m^2; used while q is still unset, ignored unless positive and finite). Samples with a
   * non-finite value or a stamp not after the previous one are ignored (returns false).
   */
  bool update(double yaw, double lateral, double stamp, const OdomPose& odom, double prior_var_yaw,
              double prior_var_lateral, const NoiseEstimatorConfig& c);
  const ResidualMoments& yaw() const { return yaw_; }
  const ResidualMoments& lateral() const { return lat_; }
  /** The line of the latest sample (for the disagreement), and its stamp (s; -1 = none). */
  const ImpliedLine& lastLine() const { return last_; }
  double lastStamp() const { return last_stamp_; }
  /** The Huber-limited residuals of the latest sample that had a reference (rad, m), and
   *  its stamp (s; -1 = none yet). */
  double residualYaw() const { return res_yaw_; }
  double residualLateral() const { return res_lat_; }
  double residualStamp() const { return res_stamp_; }
  /** A new path: the lines are dropped, the moments kept. */
  void forgetLine() {
    ref_ = ImpliedLine{};
    last_ = ImpliedLine{};
    res_stamp_ = -1;
  }
  void reset() { *this = SourceNoise(); }

 private:
  ImpliedLine ref_, last_;
  double last_stamp_ = -1;
  double res_yaw_ = 0, res_lat_ = 0, res_stamp_ = -1;
  ResidualMoments yaw_, lat_;
};

/** Variances (rad^2, m^2) of one source as the fusion uses them. */
struct SourceVariance {
  double yaw = NAN, lateral = NAN;
  bool known() const { return std::isfinite(yaw) && std::isfinite(lateral); }
};

/**
 * The estimator of both sources (vision, laser) and of their disagreement. Usage per control
 * step: advance(now, speed, yaw_rate); then addVision / addLaser for each sample not seen
 * before; then variance(...) for the weights and the gates.
 */
class FusionNoiseEstimator {
 public:
  void advance(double now, double speed, double yaw_rate) { odom_.advance(now, speed, yaw_rate); }
  /** Feeds a new sample of one source (see SourceNoise::update); `other_fresh_for` (s):
   *  the other source's latest line counts for the disagreement when it is at most this old.
   *  Returns false when the sample was ignored (repeated stamp, non-finite, no odometry yet). */
  bool addVision(double yaw, double lateral, double stamp, double prior_var_yaw, double prior_var_lateral,
                 double other_fresh_for, const NoiseEstimatorConfig& c) {
    return add(0, yaw, lateral, stamp, prior_var_yaw, prior_var_lateral, other_fresh_for, c);
  }
  bool addLaser(double yaw, double lateral, double stamp, double prior_var_yaw, double prior_var_lateral,
                double other_fresh_for, const NoiseEstimatorConfig& c) {
    return add(1, yaw, lateral, stamp, prior_var_yaw, prior_var_lateral, other_fresh_for, c);
  }
  /** The variances of the vision / the laser: self-consistency plus their share of the
   *  unexplained disagreement (see the file comment). NaN fields until the source has had a
   *  prior or a sample. */
  SourceVariance vision() const { return variance(0); }
  SourceVariance laser() const { return variance(1); }
  /** The disagreement's mean square (rad^2, m^2; NaN before both sources were seen together). */
  double disagreementYaw() const { return d_yaw_; }
  double disagreementLateral() const { return d_lat_; }
  const SourceNoise& source(int k) const { return src_[k]; }
  /** A new path: reference lines dropped, variances and disagreement kept. */
  void newPath() {
    src_[0].forgetLine();
    src_[1].forgetLine();
  }
  void reset() { *this = FusionNoiseEstimator(); }

 private:
  bool add(int k, double yaw, double lateral, double stamp, double pvy, double pvl, double other_fresh_for,
           const NoiseEstimatorConfig& c);
  SourceVariance variance(int k) const;
  OdometryTrack odom_;
  SourceNoise src_[2];
  double d_yaw_ = NAN, d_lat_ = NAN, d_stamp_ = -1;
  struct OwnNoise {
    double yaw = NAN, lateral = NAN;              ///< own variance
    double drift_yaw = NAN, drift_lateral = NAN;  ///< drift evidence
    double stamp = -1;
  };
  double mean_d_yaw_ = NAN, mean_d_lat_ = NAN;  ///< slow mean of vision - laser
  OwnNoise own_[2];  ///< mean of (own residual) x (difference from the other source)
};

}  // namespace composite_nav
