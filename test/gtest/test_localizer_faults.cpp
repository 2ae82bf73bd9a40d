// Localizer core under hostile input: absurd odometry, odometry jumps, absurd initial poses,
// oversized scans, the particle bound under recovery. Synthetic house and ray-cast scans
// (test_localizer_world.h): the true pose of every scan is known.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <vector>

#include "composite_nav/grid_map.h"
#include "composite_nav/localizer.h"
#include "test_localizer_world.h"

using namespace composite_nav;
using cn_test::Laser;
using cn_test::ScanNoise;

namespace {
constexpr double kDeg = M_PI / 180.0;

bool finitePose(const Pose2& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw); }

bool finiteEstimate(const LocalizerEstimate& e) {
  if (!finitePose(e.pose) || !finitePose(e.map_to_odom)) return false;
  for (int i = 0; i < 9; ++i)
    if (!std::isfinite(e.covariance(i))) return false;
  return true;
}

// A robot driving along aisle 1 of the default house (y = 5.75) at 0.5 m/s, scans at 25 Hz,
// with drifting odometry. Each step() returns the estimate for the current scan; `odom_offset`
// is added to the reported odometry (a fault of the odometry source, not a motion).
struct Drive {
  const OccupancyGridData grid = cn_test::defaultHouse();
  GridMap map{grid};
  Laser L;
  cn_test::Odometry odo;
  std::mt19937 rng{11};
  Pose2 truth{5.0, 5.75, 0.0};
  double t = 0.0;
  double v = 0.5;

  explicit Drive(double x0 = 5.0) { truth.x = x0; }

  LocalizerEstimate step(Localizer& loc, const Pose2& odom_override, bool use_override) {
    const auto r = cn_test::makeScan(map, truth, L, ScanNoise{}, rng);
    const Pose2 odom = use_override ? odom_override : odo.pose;
    const LocalizerEstimate e = loc.update(odom, cn_test::scanInput(r, L, t), {L.x, L.y, L.yaw});
    advance();
    return e;
  }
  LocalizerEstimate step(Localizer& loc) { return step(loc, {}, false); }
  LocalizerEstimate stepOffset(Localizer& loc, const Pose2& offset) {
    return step(loc, compose(offset, odo.pose), true);
  }
  void advance() {
    const Pose2 incr{v * 0.04, 0.0, 0.0};
    truth = compose(truth, incr);
    odo.step(incr, rng);
    t += 0.04;
  }
  double error(const LocalizerEstimate& e) const { return std::hypot(e.pose.x - truth.x, e.pose.y - truth.y); }
};

LocalizerParams faultParams() {
  LocalizerParams p;
  p.seed = 21;
  p.max_particles = 2000;
  return p;
}

// Tracks from a tight prior; returns the last estimate (asserting Tracking).
LocalizerEstimate startTracking(Localizer& loc, Drive& d, int steps = 40) {
  loc.setMap(d.grid);
  loc.initGaussian(d.truth.x, d.truth.y, d.truth.yaw, 0.01, 0.01, 0.003);
  LocalizerEstimate e;
  for (int k = 0; k < steps; ++k) e = d.step(loc);
  EXPECT_EQ(e.state, LocalizerState::Tracking) << e.reason;
  return e;
}

void expectSameParticles(const std::vector<Pose2>& a, const std::vector<Pose2>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].x, b[i].x) << what << " particle " << i;
    ASSERT_EQ(a[i].y, b[i].y) << what << " particle " << i;
    ASSERT_EQ(a[i].yaw, b[i].yaw) << what << " particle " << i;
  }
}
}  // namespace

// ------------------------------------------------------------------ 1, 2: absurd odometry
// odom -> base_link translated by 1e300 m (finite): the motion covariance overflowed, the
// eigen-solve failed and its empty result was indexed (SIGSEGV). 1e80: a NaN pose came out
// as valid. Both must be refused with a reason, the filter untouched, and tracking go on.
TEST(LocalizerFaults, AbsurdOdometryIsRejectedAndTheFilterKept) {
  for (const double x : {1e300, 1e80, -1e80, 1e12}) {
    Localizer loc(faultParams());
    Drive d;
    startTracking(loc, d);
    const std::vector<Pose2> before = loc.particles();
    const LocalizerEstimate bad = d.step(loc, {x, d.odo.pose.y, d.odo.pose.yaw}, true);
    EXPECT_FALSE(bad.valid) << "x = " << x;
    EXPECT_FALSE(bad.filter_updated) << "x = " << x;
    EXPECT_NE(bad.reason.find("odometry"), std::string::npos) << bad.reason;
    expectSameParticles(before, loc.particles(), "after absurd odometry");
    // Good odometry again: tracking goes on, finite and on the truth.
    LocalizerEstimate e;
    for (int k = 0; k < 20; ++k) {
      e = d.step(loc);
      ASSERT_TRUE(e.valid) << e.reason;
      ASSERT_TRUE(finiteEstimate(e));
    }
    EXPECT_EQ(e.state, LocalizerState::Tracking) << "x = " << x;
    EXPECT_LT(d.error(e), 0.3) << "x = " << x;
    std::printf("[absurd odom x=%g] %s\n", x, bad.reason.c_str());
  }
}

// Whatever the input, an estimate that says valid is finite.
TEST(LocalizerFaults, NeverAValidNonFiniteEstimate) {
  Localizer loc(faultParams());
  Drive d;
  startTracking(loc, d);
  const double xs[] = {1e300, 1e200, 1e150, 1e100, 1e80, 1e40, 1e20, 1e10, 1e6, 1e3};
  for (double x : xs) {
    const LocalizerEstimate e = d.step(loc, {x, -x, 0.3}, true);
    if (e.valid) {
      EXPECT_TRUE(finiteEstimate(e)) << "x = " << x;
    }
  }
  // Laser poses that are finite but absurd.
  for (double x : {1e300, 1e80, 1e9}) {
    const auto r = cn_test::makeScan(d.map, d.truth, d.L, ScanNoise{}, d.rng);
    const LocalizerEstimate e = loc.update(d.odo.pose, cn_test::scanInput(r, d.L, d.t), {x, 0.0, 0.0});
    d.advance();
    EXPECT_FALSE(e.valid) << "laser x = " << x;
  }
}

// ------------------------------------------------------------------ 3: odometry jumps
// The odometry source jumps +10 m (x, along the aisle) or +2.75 m (y: onto the next aisle's
// centre line, where the scan fits as well) for 3 s and back. The particles must not follow
// the jumps; no estimate may say Tracking away from the truth, and the run ends Tracking on
// the truth.
TEST(LocalizerFaults, OdometryTeleportAndBackNeverTracksAWrongPose) {
  for (const Pose2 jump : {Pose2{10.0, 0.0, 0.0}, Pose2{0.0, 2.75, 0.0}, Pose2{0.0, 0.0, 2.0}}) {
    Localizer loc(faultParams());
    Drive d(4.0);
    startTracking(loc, d);
    int tracking_wrong = 0, after_jump_tracking = 0;
    double worst = 0.0;
    LocalizerEstimate e;
    // Offset in the odom frame: reported = offset (+) odom.
    for (int k = 0; k < 75; ++k) {
      e = d.stepOffset(loc, jump);
      ASSERT_TRUE(!e.valid || finiteEstimate(e));
      if (k == 0 && e.state == LocalizerState::Tracking) ++after_jump_tracking;
      if (e.valid && e.state == LocalizerState::Tracking && d.error(e) > 0.5) ++tracking_wrong;
      if (e.valid) worst = std::max(worst, d.error(e));
    }
    const LocalizerEstimate back = d.step(loc);
    EXPECT_NE(back.state, LocalizerState::Tracking) << "Tracking right after the jump back";
    for (int k = 0; k < 100; ++k) {
      e = d.step(loc);
      if (std::getenv("CN_DEBUG") && e.filter_updated)
        std::printf("  k=%d err %.3f major %.3f yaw std %.3f match %.2f n %d state %s\n", k, d.error(e),
                    e.ellipse_major, std::sqrt(e.covariance(2, 2)), e.match_score, e.particles, toString(e.state));
      ASSERT_TRUE(!e.valid || finiteEstimate(e));
      if (e.valid && e.state == LocalizerState::Tracking && d.error(e) > 0.5) ++tracking_wrong;
    }
    std::printf("[jump %.2f %.2f %.2f] worst error while jumped %.2f m, Tracking away from the truth %d, final "
                "error %.3f m, state %s\n",
                jump.x, jump.y, jump.yaw, worst, tracking_wrong, d.error(e), toString(e.state));
    EXPECT_EQ(after_jump_tracking, 0) << "Tracking right after the jump";
    EXPECT_EQ(tracking_wrong, 0);
    EXPECT_EQ(e.state, LocalizerState::Tracking);
    EXPECT_LT(d.error(e), 0.3);
  }
}

// ------------------------------------------------------------------ 4: absurd initial poses
TEST(LocalizerFaults, AbsurdInitialPoseIsRefusedNamingTheValue) {
  Localizer loc(faultParams());
  const OccupancyGridData g = cn_test::defaultHouse();  // 36 x 11.5 m from (0, 0)
  loc.setMap(g);
  struct Case {
    double x, y, yaw, cxx, cyy, caa;
    const char* field;
  };
  const Case cases[] = {
      {5, 5.75, 0, 1e300, 0.25, 0.07, "cov_xx"},  {5, 5.75, 0, 0.25, 1.7e308, 0.07, "cov_yy"},
      {5, 5.75, 0, 0.25, 0.25, 1e300, "cov_aa"},  {1e300, 5.75, 0, 0.25, 0.25, 0.07, "x"},
      {5, -1e300, 0, 0.25, 0.25, 0.07, "y"},      {80.0, 5.75, 0, 0.25, 0.25, 0.07, "x"},
      {5, 5.75, 0, 101.0, 0.25, 0.07, "cov_xx"},  {5, 5.75, 0, 0.25, 0.25, 40.0, "cov_aa"},
      {5, 5.75, 0, 0.0, 0.25, 0.07, "cov_xx"},
  };
  for (const Case& c : cases) {
    try {
      loc.initGaussian(c.x, c.y, c.yaw, c.cxx, c.cyy, c.caa);
      ADD_FAILURE() << "accepted " << c.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
      std::printf("  refused: %s\n", e.what());
    }
    EXPECT_EQ(loc.state(), LocalizerState::Uninitialized);
  }
  // Within bounds: accepted (a margin around the map, variances up to the limits).
  EXPECT_NO_THROW(loc.initGaussian(-0.5, 12.0, 3.0, 100.0, 100.0, 4 * M_PI * M_PI));
  EXPECT_NO_THROW(loc.initGaussian(5, 5.75, 0, 0.25, 0.25, 0.07));
}

// ------------------------------------------------------------------ 6: particle bound
// Recovery used to append up to max_particles random samples to a full set (7852 and 8676
// particles seen with max_particles 5000). A kidnap makes it inject at every update.
TEST(LocalizerFaults, ParticlesNeverExceedMaxParticlesUnderRecovery) {
  for (const bool kld : {true, false}) {
    LocalizerParams p = faultParams();
    p.kld_adaptive = kld;
    p.max_particles = 1500;
    p.recovery_alpha_fast = 0.5;  // react fast: injections within a few updates
    Localizer loc(p);
    Drive d;
    startTracking(loc, d, 30);
    d.truth = {18.0, 3.0, M_PI / 2};  // kidnapped into the cross aisle; odometry knows nothing
    int injections = 0, worst = 0;
    for (int k = 0; k < 120; ++k) {
      const LocalizerEstimate e = d.step(loc);
      ASSERT_TRUE(e.valid) << e.reason;
      injections += e.injected > 0;
      worst = std::max(worst, e.particles);
      ASSERT_LE(e.particles, p.max_particles) << "update " << k << ", injected " << e.injected;
      ASSERT_LE(static_cast<int>(loc.particles().size()), p.max_particles);
    }
    std::printf("[particle bound, kld %d] %d updates with injections, at most %d particles\n", kld, injections,
                worst);
    EXPECT_GT(injections, 0);
  }
}

// ------------------------------------------------------------------ 8: what one update may cost
TEST(LocalizerFaults, OversizedScanIsRefused) {
  Localizer loc(faultParams());
  Drive d;
  startTracking(loc, d);
  const size_t n = 2000000;  // 2 million beams over 270 deg
  std::vector<float> r(n, 3.0f);
  ScanInput s;
  s.ranges = r.data();
  s.n = n;
  s.angle_min = -3 * M_PI / 4;
  s.angle_increment = 1.5 * M_PI / (n - 1);
  s.angle_max = s.angle_min + (n - 1) * s.angle_increment;
  s.range_min = 0.1;
  s.range_max = 20.0;
  s.stamp = d.t;
  const LocalizerEstimate e = loc.update(d.odo.pose, s, {d.L.x, d.L.y, d.L.yaw});
  EXPECT_FALSE(e.valid);
  EXPECT_NE(e.reason.find("beams"), std::string::npos) << e.reason;
  std::printf("  refused: %s\n", e.reason.c_str());
}

// ------------------------------------------------------------------ 1: checked decompositions
TEST(LocalizerFaults, CovarianceSqrtIsCheckedAndExact) {
  Eigen::Matrix3d Z = Eigen::Matrix3d::Constant(7.0), C;
  std::string why;
  // What 1e300 m of odometry made of the motion covariance: inf entries (and NaN from inf - inf).
  C << INFINITY, 0, 0, 0, 1, 0, 0, 0, 1;
  EXPECT_FALSE(covarianceSqrt(C, &Z, &why));
  EXPECT_NE(why.find("not finite"), std::string::npos) << why;
  EXPECT_EQ(Z, Eigen::Matrix3d::Constant(7.0));  // untouched
  C << 1, NAN, 0, NAN, 1, 0, 0, 0, 1;
  EXPECT_FALSE(covarianceSqrt(C, &Z, &why));
  // A valid one: Z Z^T reproduces it.
  C << 0.04, 0.01, 0.0, 0.01, 0.09, 0.002, 0.0, 0.002, 0.01;
  ASSERT_TRUE(covarianceSqrt(C, &Z, &why)) << why;
  EXPECT_LT((Z * Z.transpose() - C).cwiseAbs().maxCoeff(), 1e-15);
  // Rank-deficient (a zero variance) is fine: a zero eigenvalue.
  C << 1, 0, 0, 0, 0, 0, 0, 0, 1;
  ASSERT_TRUE(covarianceSqrt(C, &Z, &why)) << why;
  EXPECT_LT((Z * Z.transpose() - C).cwiseAbs().maxCoeff(), 1e-15);
}

// ------------------------------------------------------------------ 4: the map's extent
TEST(LocalizerFaults, MapExtentAndIdentity) {
  OccupancyGridData g;
  g.width = 4;
  g.height = 2;
  g.resolution = 0.5;
  g.origin_x = 1.0;
  g.origin_y = -1.0;
  g.origin_yaw = M_PI / 2;  // x of the grid along +y of the map
  g.data.assign(8, 0);
  const GridMap m(g);
  const Extent e = m.extent();
  EXPECT_NEAR(e.x_min, 0.0, 1e-12);  // 1 - height * res
  EXPECT_NEAR(e.x_max, 1.0, 1e-12);
  EXPECT_NEAR(e.y_min, -1.0, 1e-12);
  EXPECT_NEAR(e.y_max, 1.0, 1e-12);  // -1 + width * res
  EXPECT_TRUE(e.contains(0.5, 0.0));
  EXPECT_FALSE(e.contains(1.5, 0.0));
  EXPECT_TRUE(e.contains(1.5, 0.0, 0.5));
  OccupancyGridData h = g;
  EXPECT_TRUE(identical(g, h));
  h.data[3] = 100;
  EXPECT_FALSE(identical(g, h));
  h = g;
  h.origin_x += 1e-9;
  EXPECT_FALSE(identical(g, h));
}

// ------------------------------------------------------------------ 7, 9: the scan queue
TEST(ScanQueue, WaitsForTheTransformInStampOrder) {
  ScanQueue<int> q(ScanQueue<int>::Config{3, 0.5, 1.0});
  std::vector<int> evicted, flushed, taken, expired;
  double tf_until = 0.95;  // the odometry has arrived up to this stamp
  auto ready = [&](double stamp, const int&) { return stamp <= tf_until; };
  auto take = [&](int v) { taken.push_back(v); };
  auto expire = [&](int v) { expired.push_back(v); };
  using P = ScanQueue<int>::Pushed;
  // Scans at 1.00, 1.04, 1.08 arrive before their transform (late odometry under load).
  EXPECT_EQ(q.push(1.00, 1.00, 1, &evicted, &flushed), P::Queued);
  EXPECT_EQ(q.drain(1.00, ready, take, expire), 0u);
  EXPECT_EQ(q.push(1.04, 1.04, 2, &evicted, &flushed), P::Queued);
  EXPECT_EQ(q.push(1.08, 1.08, 3, &evicted, &flushed), P::Queued);
  EXPECT_EQ(q.size(), 3u);
  // The transform catches up to 1.05: the two oldest are handed out, in order.
  tf_until = 1.05;
  EXPECT_EQ(q.drain(1.10, ready, take, expire), 2u);
  EXPECT_EQ(taken, (std::vector<int>{1, 2}));
  // Not newer than the newest seen: refused (the same stamp twice, or slightly older).
  EXPECT_EQ(q.push(1.08, 1.11, 9, &evicted, &flushed), P::OutOfOrder);
  EXPECT_EQ(q.push(0.60, 1.11, 9, &evicted, &flushed), P::OutOfOrder);
  // Full: the oldest is evicted.
  EXPECT_EQ(q.push(1.12, 1.12, 4, &evicted, &flushed), P::Queued);
  EXPECT_EQ(q.push(1.16, 1.16, 5, &evicted, &flushed), P::Queued);
  EXPECT_EQ(q.push(1.20, 1.20, 6, &evicted, &flushed), P::Queued);
  EXPECT_EQ(evicted, (std::vector<int>{3}));
  EXPECT_EQ(q.size(), 3u);
  // The transform never comes: each expires max_wait after its arrival, oldest first.
  EXPECT_EQ(q.drain(1.65, ready, take, expire), 0u);
  EXPECT_EQ(expired, (std::vector<int>{4}));
  EXPECT_EQ(q.drain(1.80, ready, take, expire), 0u);
  EXPECT_EQ(expired, (std::vector<int>{4, 5, 6}));
  EXPECT_TRUE(q.empty());
  EXPECT_TRUE(flushed.empty());
}

TEST(ScanQueue, ClockJumpBackRestartsTheTimeLine) {
  using P = ScanQueue<int>::Pushed;
  std::vector<int> flushed;
  // A stamp more than jump_back older than the newest (a bag loop, a simulator restart).
  {
    ScanQueue<int> q;
    EXPECT_EQ(q.push(100.0, 100.0, 1, nullptr, &flushed), P::Queued);
    EXPECT_EQ(q.push(100.04, 100.04, 2, nullptr, &flushed), P::Queued);
    EXPECT_EQ(q.push(99.5, 100.08, 3, nullptr, &flushed), P::OutOfOrder);  // 0.54 s back: just late
    EXPECT_EQ(q.push(80.0, 100.12, 4, nullptr, &flushed), P::ClockJumpBack);
    EXPECT_EQ(flushed, (std::vector<int>{1, 2}));
    EXPECT_EQ(q.size(), 1u);
    EXPECT_EQ(q.newestStamp(), 80.0);
    EXPECT_EQ(q.push(80.04, 100.16, 5, nullptr, &flushed), P::Queued);  // and it goes on
  }
  // The receiver's clock going back (ROS time under use_sim_time), whatever the stamps.
  {
    ScanQueue<int> q;
    flushed.clear();
    EXPECT_EQ(q.push(100.0, 100.0, 1, nullptr, &flushed), P::Queued);
    EXPECT_EQ(q.push(100.04, 98.0, 2, nullptr, &flushed), P::ClockJumpBack);
    EXPECT_EQ(flushed, (std::vector<int>{1, 2}));  // 2 is stamped on the old time line
    EXPECT_TRUE(q.empty());
    // Seen in the stamps a moment later: the same jump, not a second one.
    EXPECT_EQ(q.push(95.0, 98.04, 3, nullptr, &flushed), P::Queued);
  }
  // A jump seen first in the stamps (the receiver's clock not updated yet), then in `now`:
  // counted once.
  {
    ScanQueue<int> q;
    EXPECT_EQ(q.push(100.0, 100.0, 1), P::Queued);
    EXPECT_EQ(q.push(95.0, 100.04, 2), P::ClockJumpBack);
    EXPECT_EQ(q.push(95.04, 95.04, 3), P::Queued);
  }
  // Before any scan nothing is a jump.
  {
    ScanQueue<int> q;
    EXPECT_EQ(q.push(5.0, 0.0, 1), P::Queued);
  }
}

// After a clock jump back the nodelet restarts the core's time line too: the filter is kept
// and the older stamps are accepted.
TEST(LocalizerFaults, ResetClockAcceptsOlderStampsKeepingTheFilter) {
  Localizer loc(faultParams());
  Drive d;
  startTracking(loc, d);
  const double t_jump = d.t;
  d.t -= 5.0;  // the clock went back 5 s; the robot and its odometry did not
  LocalizerEstimate e = d.step(loc);
  EXPECT_FALSE(e.valid);
  EXPECT_NE(e.reason.find("older"), std::string::npos) << e.reason;
  loc.resetClock();
  for (int k = 0; k < 20; ++k) {
    e = d.step(loc);
    ASSERT_TRUE(e.valid) << e.reason;
  }
  EXPECT_LT(d.t, t_jump);
  EXPECT_EQ(e.state, LocalizerState::Tracking);
  EXPECT_LT(d.error(e), 0.3);
}

// Sparse scans: the robot drives 3 m (0.5 m/s for 6 s) with no scan in between, as with a
// starved CPU or a bag of keyframes. 3 m is beyond max_odom_jump_xy (2 m), but 0.5 m/s is
// far below max_odom_speed (5 m/s): motion, so the prediction moves the cloud by it and the
// estimate after the gap is near the truth. The same increment is a jump with the speed
// limit off (max_odom_speed 0: the fixed limit alone) and after resetClock (no time line:
// the fixed limits alone): the prediction is skipped and the estimate stays ~3 m behind.
// With the increment predicted as one step of amcl's noise (odom_noise_step_d 0) the
// heading noise alone spreads the cloud sideways by t x sqrt(alpha2) x t = 4 m, across the
// 2.75 m aisle pitch; in 0.5 m sub-steps it stays in the aisle and the filter keeps Tracking.
TEST(LocalizerFaults, SparseScansCarryMotionNotJumps) {
  for (const int mode : {0, 1, 2}) {  // 0: defaults, 1: max_odom_speed 0, 2: resetClock before the gap's scan
    LocalizerParams p = faultParams();
    if (mode == 1) p.max_odom_speed = 0.0;
    Localizer loc(p);
    Drive d;
    startTracking(loc, d);
    for (int k = 0; k < 150; ++k) d.advance();  // 6 s, 3 m, no scan
    if (mode == 2) loc.resetClock();
    const LocalizerEstimate e = d.step(loc);
    ASSERT_TRUE(e.valid) << e.reason;
    std::printf("[gap mode %d] odom_jump %d, error %.3f m, %s: %s\n", mode, e.odom_jump, d.error(e),
                toString(e.state), e.reason.c_str());
    EXPECT_TRUE(e.filter_updated);
    if (mode == 0) {
      EXPECT_FALSE(e.odom_jump) << e.reason;
      EXPECT_EQ(e.reason, "ok");
      EXPECT_LT(d.error(e), 0.3);
      LocalizerEstimate after = e;
      for (int k = 0; k < 20; ++k) after = d.step(loc);
      EXPECT_EQ(after.state, LocalizerState::Tracking);
      EXPECT_LT(d.error(after), 0.3);
    } else {
      EXPECT_TRUE(e.odom_jump) << e.reason;
      EXPECT_NE(e.state, LocalizerState::Tracking);
      EXPECT_GT(d.error(e), 2.0);
    }
  }
}
