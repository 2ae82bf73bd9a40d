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

#include "composite_nav/params/table.h"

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
 * Tunables. Members, defaults and ranges come from the table
 * include/composite_nav/params/localizer.def, which also generates cfg/Localizer.cfg, the
 * localizer nodelet's config mapping and the Python binding (doc/PARAMETERS.md).
 * max_particles and kld_adaptive change the particle set's structure: setParams()
 * re-initialises the filter at the current estimate (Gaussian with the current covariance)
 * when either changes while initialised. All others take effect on the next update.
 * seed != 0: init*() reseed the instance's generator; 0: nondeterministic (std::random_device).
 */
struct LocalizerParams {
#define CN_PARAMS_TABLE "composite_nav/params/localizer.def"
#define CN_PARAMS_SELF LocalizerParams
#include "composite_nav/params/struct_body.h"

  /** Every field within its table range, plus the relations between fields
   *  (max_particles >= min_particles, recovery_alpha_fast > recovery_alpha_slow when recovery
   *  is on, lost_xy_std > converged_xy_std). Throws std::invalid_argument naming the first
   *  bad field. */
  void validate() const;
  /** True when switching from a to b needs a re-initialisation (max_particles or kld_adaptive differ). */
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
