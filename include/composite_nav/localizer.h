/**
 * @file localizer.h
 * @brief Laser localization (paper Sec. II-B): a particle filter on a 2D occupancy grid
 *        built on MRPT (mrpt::slam::CMonteCarloLocalization2D particle set,
 *        mrpt::bayes::CParticleFilter, mrpt::maps::COccupancyGridMap2D), with amcl's
 *        parameter names and meaning where they exist.
 *
 * ROS-free (MRPT + Eigen); time is double seconds. Poses in `map` (m, rad); odometry is
 * the cumulative `odom -> base_link` pose (REP-105): the core forms the increments in
 * the previous robot frame itself (CActionRobotMovement2D::computeFromOdometry, Thrun
 * model). The laser pose is `base_link -> laser` (planar part).
 *
 * Model, per filter update:
 *  - prediction: amcl's "diff" odometry model (odom_alpha1..4) through MRPT's Thrun model;
 *  - weighting: amcl's likelihood field, p = z_hit N(d; 0, sigma_hit) + z_rand / range_max,
 *    d = distance of a beam end point to the nearest obstacle cell (clamped to
 *    laser_likelihood_max_dist), summed as log-likelihoods over laser_max_beams evenly
 *    spaced beams, looked up in a distance transform computed once per map;
 *  - resampling: KLD-adaptive sample size (Fox; needs multinomial resampling, MRPT's
 *    pfStandardProposal resamples every update) or a fixed count resampled when the
 *    effective sample size falls below `resample_ess` every `resample_interval` updates;
 *  - recovery: amcl's w_slow / w_fast averages of the mean per-beam likelihood; a fraction
 *    max(0, 1 - w_fast / w_slow) of the particles is replaced by samples drawn uniformly over
 *    free space, each weighted by its own likelihood (so random samples only survive where
 *    the scan fits).
 * The filter runs on the first scan after an initialisation and afterwards only once the
 * odometry moved update_min_d or turned update_min_a; between updates update() reports the
 * last filter estimate carried forward by odometry (the map -> odom correction is constant).
 *
 * Thread safety: not re-entrant; callers serialise all calls (the nodelet uses a mutex).
 * Random numbers: every draw (initialisation, motion samples, KLD / resampling, recovery
 * injections) comes from a generator owned by the instance, never from MRPT's global one;
 * init*() reseed it when LocalizerParams::seed != 0, so the same seed and input give the
 * same numbers in any process, whatever other Localizers or MRPT code draw in between.
 */
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "composite_nav/grid_map.h"
#include "composite_nav/laser_yaw.h"

namespace composite_nav {

/** Values equal composite_nav/LaserYaw STATE_*. */
enum class LocalizerState : uint8_t { Uninitialized = 0, Initializing = 1, Tracking = 2, Lost = 3 };
const char* toString(LocalizerState s);

/**
 * Tunables. Defaults here mirror cfg/Localizer.cfg (the source of truth at run time).
 * Fields marked [reinit] change the particle set's structure: setParams() re-initialises
 * the filter at the current estimate (Gaussian with the current covariance) when any of
 * them changes while initialised. All others take effect on the next update.
 */
struct LocalizerParams {
  // Particles and KLD sampling (amcl names).
  int min_particles = 100;     ///< KLD lower bound
  int max_particles = 5000;    ///< KLD upper bound; initial/global count [reinit]
  bool kld_adaptive = true;    ///< false: exactly max_particles particles [reinit]
  double kld_err = 0.01;       ///< KLD epsilon (amcl kld_err)
  double kld_z = 0.99;         ///< upper standard normal quantile (amcl kld_z); MRPT delta = 1 - Phi(z)
  double kld_bin_xy = 0.5;     ///< KLD histogram bin, m (amcl hard-codes 0.5)
  double kld_bin_yaw = 0.1745; ///< KLD histogram bin, rad (amcl hard-codes 10 deg)
  // Update policy.
  double update_min_d = 0.1;   ///< m of odometry translation before a filter update
  double update_min_a = 0.1;   ///< rad of odometry rotation before a filter update
  int resample_interval = 1;   ///< fixed-size mode: consider resampling every N updates
  double resample_ess = 0.5;   ///< fixed-size mode: resample when ESS/N < this (MRPT BETA)
  // Recovery (amcl; 0 disables). Requires 0 <= slow < fast when enabled.
  double recovery_alpha_slow = 0.001;
  double recovery_alpha_fast = 0.1;
  double recovery_threshold = 0.1;  ///< inject only when 1 - w_fast/w_slow exceeds this (noise dead band)
  // Laser likelihood field (amcl names).
  int laser_max_beams = 60;            ///< beams used per update, evenly spaced (>= 2)
  double laser_z_hit = 0.95;
  double laser_z_rand = 0.05;
  double laser_sigma_hit = 0.2;        ///< m
  double laser_likelihood_max_dist = 2.0;  ///< m, distance clamp of the field
  double likelihood_power = 1.0;       ///< exponent on the scan likelihood while Tracking
  double init_likelihood_power = 0.1;  ///< while Initializing / Lost: tempered, keeps hypotheses alive
  // Odometry noise, amcl "diff" model: std of each term = sqrt(alpha) * |motion|.
  double odom_alpha1 = 0.2;  ///< rotation noise from rotation
  double odom_alpha2 = 0.2;  ///< rotation noise from translation
  double odom_alpha3 = 0.2;  ///< translation noise from translation
  double odom_alpha4 = 0.2;  ///< translation noise from rotation
  // Match score and state machine.
  double match_dist = 0.10;             ///< m: a beam "agrees" if its end point is this close to an obstacle
  double converged_xy_std = 0.25;       ///< m, ellipse major semi-axis below which the filter has converged
  double converged_yaw_std = 0.15;      ///< rad
  double converged_match = 0.7;         ///< match score needed to enter Tracking
  int converged_updates = 3;            ///< consecutive converged filter updates (with motion) to enter Tracking
  double lost_match = 0.3;              ///< match score below which an update counts as bad
  int lost_updates = 5;                 ///< consecutive bad updates (or a major axis > lost_xy_std) -> Lost
  double lost_xy_std = 1.0;             ///< m
  double lost_likelihood_ratio = 0.5;   ///< w_fast / w_slow below this (recovery enabled) -> Lost
  unsigned seed = 0;         ///< != 0: init*() reseed the instance's generator; 0: nondeterministic (std::random_device)

  /** Throws std::invalid_argument naming the first bad field. */
  void validate() const;
  /** True when switching from a to b needs a re-initialisation (the [reinit] fields). */
  static bool needsReinit(const LocalizerParams& a, const LocalizerParams& b);
};

/** One laser scan (sensor_msgs/LaserScan without ROS). Beam i points at
 *  angle_min + i * angle_increment in the laser frame. */
struct ScanInput {
  const float* ranges = nullptr;  ///< not owned
  size_t n = 0;
  double angle_min = 0.0;
  double angle_max = NAN;          ///< NaN: not checked (derived from n)
  double angle_increment = 0.0;    ///< must be > 0
  double range_min = 0.0;
  double range_max = 0.0;
  double stamp = 0.0;              ///< s
};

/** Result of update(). */
struct LocalizerEstimate {
  bool valid = false;            ///< the input was accepted and a pose estimate exists
  std::string reason = "not_processed";  ///< "ok", "no_motion" (filter skipped) or why rejected
  bool filter_updated = false;   ///< the particle filter ran on this scan
  LocalizerState state = LocalizerState::Uninitialized;
  double stamp = 0.0;            ///< the scan's stamp
  Pose2 pose;                    ///< mean pose of base_link in map at the scan stamp
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< x, y, yaw
  double ellipse_major = NAN, ellipse_minor = NAN, ellipse_angle = NAN;  ///< 1-sigma, m; rad in map
  int particles = 0;
  double match_score = 0.0;      ///< fraction of used beams within match_dist of an obstacle, at the mean
  Pose2 map_to_odom;             ///< correction: map pose of the odom frame
  int beams_used = 0;            ///< beams with a return among the selected ones
  double ess = NAN;              ///< effective sample size fraction before resampling
  double w_slow = 0.0, w_fast = 0.0;  ///< recovery averages
  int injected = 0;              ///< random particles injected on this update
};

class Localizer {
 public:
  using State = LocalizerState;
  explicit Localizer(const LocalizerParams& params = LocalizerParams{});
  ~Localizer();
  Localizer(const Localizer&) = delete;
  Localizer& operator=(const Localizer&) = delete;

  /** Validates and applies; re-initialises at the current estimate when needsReinit().
   *  Returns true if it re-initialised. Throws std::invalid_argument (nothing changes). */
  bool setParams(const LocalizerParams& params);
  const LocalizerParams& params() const { return params_; }

  /** Replaces the map (validated; throws std::invalid_argument, keeping the old map).
   *  The filter becomes Uninitialized. */
  void setMap(const OccupancyGridData& grid);
  bool hasMap() const { return static_cast<bool>(map_); }
  const GridMap* map() const { return map_.get(); }

  /** Gaussian initial pose in map (covariances in m^2, rad^2), max_particles particles.
   *  Throws std::invalid_argument without a map or for non-finite / negative values. */
  void initGaussian(double x, double y, double yaw, double cov_xx, double cov_yy, double cov_aa);
  /** Uniform over the map's free cells, max_particles particles (throws without a map). */
  void initGlobal();

  /**
   * Processes one scan with the odometry pose at its stamp. Never throws for bad data:
   * an invalid scan / odometry / laser pose, a stamp older than the last accepted one, no map
   * or no initialisation gives valid=false with a reason and leaves the filter untouched.
   * Ranges that are NaN, inf, <= 0, < range_min or >= range_max count as "no return".
   */
  LocalizerEstimate update(const Pose2& odom, const ScanInput& scan, const Pose2& laser_in_base);

  State state() const { return state_; }
  /** Last estimate (valid=false before the first filter update). */
  const LocalizerEstimate& last() const { return last_; }
  /** Particle poses in map (for particlecloud). */
  std::vector<Pose2> particles() const;

  /** Checks a scan; empty string when acceptable, else the reason. */
  static std::string checkScan(const ScanInput& scan);

 private:
  class Filter;  // MRPT particle set with the likelihood-field hook
  void initCommon();
  void applyFilterOptions();
  LocalizerEstimate summarize(double stamp, const Pose2& odom);
  double matchScore(const Pose2& pose) const;
  void updateState(double match, double major, double yaw_std, bool with_motion);

  LocalizerParams params_;
  std::unique_ptr<GridMap> map_;
  std::unique_ptr<Filter> pf_;
  struct PfImpl;
  std::unique_ptr<PfImpl> impl_;
  State state_ = State::Uninitialized;
  bool have_odom_ = false;       // an update happened since the initialisation
  Pose2 odom_at_update_;         // odometry at the last filter update
  Pose2 map_to_odom_;
  double last_stamp_ = -1e300;
  LocalizerEstimate last_;
  int bad_updates_ = 0;
  int good_updates_ = 0;
  int updates_since_resample_ = 0;
  double w_slow_ = 0.0, w_fast_ = 0.0;
  // Beam end points of the current scan in base_link (selected, valid beams only).
  std::vector<double> ex_, ey_;
};

}  // namespace composite_nav
