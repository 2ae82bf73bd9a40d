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
 *    an increment beyond odom_noise_step_d (m) / odom_noise_step_a (rad) is predicted as its
 *    equal sub-steps (splitIncrement), each drawn with that noise and composed per particle
 *    (one large increment between sparse scans is as uncertain as the same motion in updates
 *    of that size, not quadratically more);
 *  - weighting: amcl's likelihood field, p = z_hit N(d; 0, sigma_hit) + z_rand / range_max,
 *    d = distance of a beam end point to the nearest obstacle cell (clamped to
 *    laser_likelihood_max_dist), summed as log-likelihoods over laser_max_beams evenly
 *    spaced beams, looked up in a distance transform computed once per map, raised to
 *    init_likelihood_power while initialising / lost, to likelihood_power while Tracking over
 *    one odometry step of at most odom_noise_step_d / _a, and to 1 otherwise (after a jump,
 *    over a longer increment);
 *    With laser_cube_sum the scan weight is amcl's instead: 1 + sum over the beams of p^3
 *    (the log of it is what update() works with), flat enough that a few beams which disagree
 *    with the map cannot move the estimate along a featureless aisle;
 *  - progressive correction: when the one-shot weighting would leave an effective sample
 *    size fraction below temper_ess (a prediction much wider than the likelihood, as after a
 *    large increment), the likelihood is applied in up to temper_max_stages pieces, each
 *    keeping half the set effective, with systematic resampling and a regularisation jitter
 *    in between (LocalizerEstimate::tempering_stages says how many ran); otherwise the update
 *    is the one-shot one, unchanged;
 *  - resampling: KLD-adaptive sample size (Fox; needs multinomial resampling, MRPT's
 *    pfStandardProposal resamples every update) or a fixed count resampled when the
 *    effective sample size falls below `resample_ess` every `resample_interval` updates;
 *    low_variance_resampling picks the parents systematically (one uniform draw for the set;
 *    the KLD sample size is still found by the multinomial draws), which removes most of the
 *    random walk resampling adds along directions the scan does not observe;
 *  - recovery: amcl's w_slow / w_fast averages of the mean per-beam likelihood; a fraction
 *    max(0, 1 - w_fast / w_slow) of the particles is replaced by samples drawn uniformly over
 *    free space, each weighted by its own likelihood (so random samples only survive where
 *    the scan fits).
 * The filter runs on the first scan after an initialisation and afterwards only once the
 * odometry moved update_min_d or turned update_min_a; between updates update() reports the
 * last filter estimate carried forward by odometry (the map -> odom correction is constant).
 *
 * Hostile input (doc/LOCALIZER.md, "Bad input and faults"): update() is a transaction. An
 * input it refuses (malformed scan, non-finite or absurd odometry / laser pose, older stamp)
 * or a step that fails (a decomposition that does not succeed, a non-finite estimate) leaves
 * the particles, the recovery averages, the time line and the state as they were, and the
 * estimate says why (valid = false, reason). An odometry increment between two consecutive
 * scans beyond max(max_odom_jump_xy, max_odom_speed x dt) / max(max_odom_jump_yaw,
 * max_odom_yaw_rate x dt), dt the time between their stamps (fixed limits only after
 * resetClock), is not motion: the particles are not
 * moved by it, the cloud is widened by odom_jump_spread_xy / _yaw and the filter leaves
 * Tracking until it has converged again (converged_updates). Cost of one update: at most
 * max_particles x min(laser_max_beams, n) likelihood lookups for the weighting plus as many
 * for the recovery injections and as many per progressive-correction stage; scans of more
 * than kMaxScanBeams beams are refused.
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
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "composite_nav/grid_map.h"
#include "composite_nav/laser_yaw.h"

namespace composite_nav {

/** Values equal composite_nav/LocalizerStatus STATE_*. */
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
  bool odom_jump = false;        ///< the odometry jumped on this scan: prediction skipped, cloud widened
  int tempering_stages = 0;      ///< progressive-correction stages of this update (0: one-shot; temper_ess)
};

/**
 * Square-root factor of a symmetric 3x3 covariance, the way the motion model samples from
 * it: Z = V sqrt(D) with cov = V D V^T from a symmetric eigen-decomposition (MRPT's
 * eig_symmetric, eigenvalues ascending, round-off negatives set to 0), so cov = Z Z^T.
 * Returns false and says why in *why (Z untouched) when an entry of cov is not finite, the
 * decomposition fails or does not give three finite eigenvalues, or Z is not finite.
 */
bool covarianceSqrt(const Eigen::Matrix3d& cov, Eigen::Matrix3d* Z, std::string* why);

/** An odometry increment cut into `steps` equal sub-steps `step` (compose `step` `steps`
 *  times = the increment): the circular arc of the SE(2) logarithm divided by `steps`. */
struct MotionSplit {
  Pose2 step;
  int steps = 1;
};
/** Upper bound of MotionSplit::steps (a 100 m increment at 0.5 m steps). */
constexpr int kMaxMotionSteps = 200;
/**
 * Splits `incr` (in the previous robot frame, m / rad) into the fewest equal sub-steps whose
 * translation is at most max_d and rotation at most max_a (each limit ignored when <= 0),
 * at most kMaxMotionSteps; one step (the increment itself) when it is within both.
 */
MotionSplit splitIncrement(const Pose2& incr, double max_d, double max_a);

/** Names of the initial-pose fields in the messages of Localizer::checkInitialPose(). */
struct InitialPoseFields {
  const char* x = "x";
  const char* y = "y";
  const char* yaw = "yaw";
  const char* cov_xx = "cov_xx";
  const char* cov_yy = "cov_yy";
  const char* cov_aa = "cov_aa";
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
   *  Throws std::invalid_argument (the filter untouched) without a map or when
   *  checkInitialPose() refuses the values; the message names the field and the value. */
  void initGaussian(double x, double y, double yaw, double cov_xx, double cov_yy, double cov_aa);

  /** Bounds of an initial pose: every value finite; (x, y) within the map's extent
   *  (GridMap::extent()) plus kInitialPoseMargin when `map` is given (not checked without);
   *  cov_xx, cov_yy in (0, kMaxInitialVarXY] m^2; cov_aa in (0, kMaxInitialVarYaw] rad^2.
   *  Returns "" when acceptable, else "<field> = <value> ..." naming the first bad one. */
  static std::string checkInitialPose(const GridMap* map, double x, double y, double yaw, double cov_xx,
                                      double cov_yy, double cov_aa, const InitialPoseFields& names = {});
  static constexpr double kInitialPoseMargin = 1.0;                     ///< m around the map
  static constexpr double kMaxInitialVarXY = 100.0;                     ///< m^2 (10 m std)
  static constexpr double kMaxInitialVarYaw = 4.0 * M_PI * M_PI;        ///< rad^2 ((2 pi)^2)
  /** Largest |x|, |y| of an odometry pose update() accepts, m (beyond it: refused). */
  static constexpr double kMaxOdomCoordinate = 1e6;
  /** Largest |x|, |y| of the laser pose in base_link update() accepts, m. */
  static constexpr double kMaxLaserOffset = 100.0;
  /** Largest scan (beams) update() accepts; of those, laser_max_beams are used. */
  static constexpr size_t kMaxScanBeams = 100000;

  /** Forgets the last accepted stamp (the time line), keeping the filter: after a clock
   *  jump back the next scan may be older than the last one. */
  void resetClock();
  /** Uniform over the map's free cells, max_particles particles (throws without a map). */
  void initGlobal();

  /**
   * Processes one scan with the odometry pose at its stamp. Never throws for bad data:
   * an invalid scan (checkScan), a non-finite odometry pose or one beyond kMaxOdomCoordinate,
   * a non-finite laser pose or one beyond kMaxLaserOffset, a stamp older than the last
   * accepted one, no map or no initialisation, and a filter step that fails (a decomposition,
   * a non-finite estimate) give valid=false with a reason naming the field and the value and
   * leave the filter as it was. A valid estimate is finite (pose, covariance, map_to_odom).
   * Ranges that are NaN, inf, <= 0, < range_min or >= range_max count as "no return".
   * An odometry jump (see the file comment) gives a valid estimate with odom_jump = true,
   * state not Tracking, and a reason saying so.
   */
  LocalizerEstimate update(const Pose2& odom, const ScanInput& scan, const Pose2& laser_in_base);

  State state() const { return state_; }
  /** Last estimate (valid=false before the first filter update). */
  const LocalizerEstimate& last() const { return last_; }
  /** Particle poses in map (for particlecloud). */
  std::vector<Pose2> particles() const;

  /** Checks a scan (size within kMaxScanBeams, finite and ordered angles and limits);
   *  empty string when acceptable, else the reason. */
  static std::string checkScan(const ScanInput& scan);

 private:
  class Filter;  // MRPT particle set with the likelihood-field hook
  void initCommon();
  void initGaussianUnchecked(double x, double y, double yaw, double cxx, double cyy, double caa);
  // local: tracking, rejoining or just after a jump (full likelihood); else global (tempered).
  void applyFilterOptions(bool local);
  LocalizerEstimate summarize(double stamp, const Pose2& odom) const;
  double matchScore(const Pose2& pose) const;
  void updateState(double match, double major, double yaw_std, bool with_motion);

  LocalizerParams params_;
  std::unique_ptr<GridMap> map_;
  std::unique_ptr<Filter> pf_;
  struct PfImpl;
  std::unique_ptr<PfImpl> impl_;
  State state_ = State::Uninitialized;
  bool have_odom_ = false;       // an update happened since the initialisation
  Pose2 odom_at_update_;         // odometry at the last filter update (re-based at a jump)
  bool have_last_odom_ = false;  // a scan was accepted since the initialisation
  Pose2 last_odom_;              // odometry of the last accepted scan (jump detection)
  double last_odom_stamp_ = -1e300;  // its stamp (-1e300: no time line, after resetClock)
  bool rejoining_ = false;       // re-converging locally after an odometry jump (full likelihood)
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

/**
 * Scans waiting for their odometry transform, oldest first: what tf2_ros::MessageFilter does
 * in front of amcl, bounded, plus the detection of a clock jump back. ROS-free (the
 * localizer nodelet keeps one; tests drive it directly). Times are seconds: `stamp` is the
 * scan's header stamp, `now` the receiver's clock (ROS time, the sim clock under
 * use_sim_time). Stamps are accepted strictly increasing, so the queue is ordered by stamp.
 * Not thread-safe: the caller serialises.
 */
template <class T>
class ScanQueue {
 public:
  struct Config {
    size_t capacity = 20;   ///< scans held at most (>= 1); a new one beyond it evicts the oldest
    double max_wait = 1.0;  ///< s of `now` a scan may wait for its transform, then it expires
    double jump_back = 1.0; ///< s: a stamp this much older than the newest seen is a clock jump back
  };
  enum class Pushed {
    Queued,        ///< waiting (possibly after evicting the oldest)
    OutOfOrder,    ///< not newer than the newest stamp seen (within jump_back): not queued
    ClockJumpBack  ///< the stamp is more than jump_back older than the newest, or `now` went back
                   ///< by more than jump_back: the queued scans were flushed and the time line
                   ///< restarted with this scan (or, when only `now` went back, after it: this
                   ///< scan of the old line is flushed too)
  };

  explicit ScanQueue(const Config& c = Config{}) : cfg_(c) {
    if (cfg_.capacity < 1) cfg_.capacity = 1;
  }
  void setConfig(const Config& c) {
    cfg_ = c;
    if (cfg_.capacity < 1) cfg_.capacity = 1;
    while (q_.size() > cfg_.capacity) q_.pop_front();
  }
  const Config& config() const { return cfg_; }

  /** Queues a scan. Scans evicted because the queue is full are appended to *evicted, scans
   *  flushed by a clock jump back to *flushed (either may be null: they are then discarded).
   *  After a jump the receiver's clock is not compared with its value before the jump, so a
   *  jump seen first in the stamps and then in `now` (or the reverse) counts once. */
  Pushed push(double stamp, double now, T item, std::vector<T>* evicted = nullptr, std::vector<T>* flushed = nullptr) {
    const bool stamp_back = stamp < newest_ - cfg_.jump_back;
    const bool now_back = now < last_now_ - cfg_.jump_back;
    if (stamp_back || now_back) {
      for (auto& e : q_)
        if (flushed) flushed->push_back(std::move(e.item));
      q_.clear();
      last_now_ = -std::numeric_limits<double>::infinity();
      if (!stamp_back) {
        // The clock went back but this stamp did not: it is of the old time line (its
        // transform is gone with the tf buffer); the next one starts the new line.
        if (flushed) flushed->push_back(std::move(item));
        newest_ = -std::numeric_limits<double>::infinity();
        return Pushed::ClockJumpBack;
      }
      newest_ = stamp;
      q_.push_back(Entry{stamp, now, std::move(item)});
      return Pushed::ClockJumpBack;
    }
    last_now_ = std::max(last_now_, now);
    if (!(stamp > newest_)) return Pushed::OutOfOrder;
    newest_ = stamp;
    q_.push_back(Entry{stamp, now, std::move(item)});
    while (q_.size() > cfg_.capacity) {
      if (evicted) evicted->push_back(std::move(q_.front().item));
      q_.pop_front();
    }
    return Pushed::Queued;
  }

  /**
   * Hands out the waiting scans oldest first: take(item) for each one whose transform is
   * there (ready(stamp, item) true), stopping at the first that is not, unless that one
   * waited more than max_wait (now - arrival): it goes to expire(item) and the next one is
   * tried. Returns the number taken.
   */
  template <class Ready, class Take, class Expire>
  size_t drain(double now, Ready&& ready, Take&& take, Expire&& expire) {
    size_t n = 0;
    while (!q_.empty()) {
      Entry e = std::move(q_.front());
      q_.pop_front();
      e.arrival = std::min(e.arrival, now);  // the clock went back while it waited
      if (ready(e.stamp, static_cast<const T&>(e.item))) {
        take(std::move(e.item));
        ++n;
      } else if (now - e.arrival > cfg_.max_wait) {
        expire(std::move(e.item));
      } else {
        q_.push_front(std::move(e));
        break;
      }
    }
    return n;
  }

  size_t size() const { return q_.size(); }
  bool empty() const { return q_.empty(); }
  /** Newest stamp seen since the last clock jump (-inf before any). */
  double newestStamp() const { return newest_; }
  /** Drops the waiting scans and forgets the time line. */
  void clear() {
    q_.clear();
    newest_ = last_now_ = -std::numeric_limits<double>::infinity();
  }

 private:
  struct Entry {
    double stamp;
    double arrival;
    T item;
  };
  Config cfg_;
  std::deque<Entry> q_;
  double newest_ = -std::numeric_limits<double>::infinity();
  double last_now_ = -std::numeric_limits<double>::infinity();
};

}  // namespace composite_nav
