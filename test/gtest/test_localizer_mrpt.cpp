// Localizer on real data: MRPT's localization_demo.rawlog (a SICK LMS200, 361 beams over
// 180 deg, wheel odometry; 37 action/observation pairs, ~14 m) in the map built from
// localization_demo.simplemap.gz (72 keyframes of an earlier run). Fed straight into the
// core, no ROS. The log has no ground truth; correctness is shown by (a) the scan-match
// score: the fraction of beams ending within 10 cm of a mapped obstacle, which an wrong pose
// cannot keep high over a 14 m path through several rooms, and (b) agreement between two
// independent initialisations (global over the whole map, and a coarse Gaussian guess).
#include <gtest/gtest.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CRawlog.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3DPDF.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <vector>

#include "composite_nav/grid_map.h"
#include "composite_nav/localizer.h"

using namespace composite_nav;

namespace {
const std::string kDir = CN_MRPT_DATASETS;
const std::string kMap = kDir + "/localization_demo.simplemap.gz";
const std::string kLog = kDir + "/localization_demo.rawlog";
constexpr double kDeg = M_PI / 180.0;

bool haveData() { return std::ifstream(kMap).good() && std::ifstream(kLog).good(); }

// MRPT 2.5.8 inserts a scan into a grid with the beams spaced aperture/N (the rest of MRPT
// and ROS use aperture/(N-1)). Widen the aperture to A*N/(N-1) and turn the sensor by half
// the difference: beam i then lands at yaw - A/2 + i*A/(N-1), the true direction.
mrpt::obs::CObservation2DRangeScan correctedForInsertion(const mrpt::obs::CObservation2DRangeScan& o) {
  mrpt::obs::CObservation2DRangeScan c = o;
  const double N = static_cast<double>(o.getScanSize());
  const double A = o.aperture, A2 = A * N / (N - 1.0);
  c.aperture = static_cast<float>(A2);
  const double dy = 0.5 * (A2 - A) * (o.rightToLeft ? 1.0 : -1.0);
  c.sensorPose = mrpt::poses::CPose3D(o.sensorPose.x(), o.sensorPose.y(), o.sensorPose.z(),
                                      o.sensorPose.yaw() + dy, o.sensorPose.pitch(), o.sensorPose.roll());
  return c;
}

OccupancyGridData buildMap(double res, bool correct) {
  mrpt::maps::CSimpleMap sm;
  EXPECT_TRUE(sm.loadFromFile(kMap));
  mrpt::maps::COccupancyGridMap2D grid(-10, 10, -10, 10, res);
  grid.insertionOptions.maxDistanceInsertion = 15;
  grid.insertionOptions.maxOccupancyUpdateCertainty = 0.55f;
  grid.insertionOptions.considerInvalidRangesAsFreeSpace = false;
  for (size_t i = 0; i < sm.size(); ++i) {
    mrpt::poses::CPose3DPDF::Ptr pose;
    mrpt::obs::CSensoryFrame::Ptr sf;
    sm.get(i, pose, sf);
    const mrpt::poses::CPose3D p = pose->getMeanVal();
    for (const auto& o : *sf) {
      auto scan = std::dynamic_pointer_cast<mrpt::obs::CObservation2DRangeScan>(o);
      if (!scan) continue;
      grid.insertObservation(correct ? correctedForInsertion(*scan) : *scan, p);
    }
  }
  // Trinary, like map_server: occupied >= 65, free <= 25, else unknown.
  OccupancyGridData g = gridFromMrpt(grid);
  for (auto& v : g.data) v = v >= 65 ? 100 : (v >= 0 && v <= 25 ? 0 : -1);
  return g;
}

struct Step {
  Pose2 odom;
  std::vector<float> ranges;
  double angle_min, inc, range_max;
  Pose2 laser;
  double stamp;
};

// An MRPT scan as the localizer's input (odometry left to the caller). rightToLeft: beam 0 is
// the rightmost (-A/2), as in ROS with a positive increment.
Step stepFromScan(const mrpt::obs::CObservation2DRangeScan& o) {
  Step s;
  const size_t N = o.getScanSize();
  s.ranges.resize(N);
  for (size_t i = 0; i < N; ++i) {
    const size_t j = o.rightToLeft ? i : N - 1 - i;
    s.ranges[i] = o.getScanRangeValidity(j) ? o.getScanRange(j) : NAN;
  }
  s.angle_min = -0.5 * o.aperture;
  s.inc = o.aperture / (N - 1.0);
  s.range_max = o.maxRange;
  s.laser = {o.sensorPose.x(), o.sensorPose.y(), o.sensorPose.yaw()};
  s.stamp = mrpt::Clock::toDouble(o.timestamp);
  return s;
}

std::vector<Step> readLog() {
  std::vector<Step> steps;
  mrpt::io::CFileGZInputStream f(kLog);
  auto arch = mrpt::serialization::archiveFrom(f);
  mrpt::obs::CActionCollection::Ptr act;
  mrpt::obs::CSensoryFrame::Ptr sf;
  size_t pos = 0;
  mrpt::poses::CPose2D odo;
  while (mrpt::obs::CRawlog::readActionObservationPair(arch, act, sf, pos)) {
    if (auto m = act->getBestMovementEstimation()) odo = odo + m->poseChange->getMeanVal();
    auto o = sf->getObservationByClass<mrpt::obs::CObservation2DRangeScan>();
    if (!o) continue;
    Step s = stepFromScan(*o);
    s.odom = {odo.x(), odo.y(), odo.phi()};
    steps.push_back(std::move(s));
  }
  return steps;
}

// The simplemap's keyframes in order: the scan of each (odometry not set) and its pose, the
// ground truth of a keyframe replay (the map is built from the same poses).
struct Keyframes {
  std::vector<Step> steps;
  std::vector<Pose2> truth;
};

Keyframes readKeyframes() {
  Keyframes kf;
  mrpt::maps::CSimpleMap sm;
  EXPECT_TRUE(sm.loadFromFile(kMap));
  for (size_t i = 0; i < sm.size(); ++i) {
    mrpt::poses::CPose3DPDF::Ptr pose;
    mrpt::obs::CSensoryFrame::Ptr sf;
    sm.get(i, pose, sf);
    auto o = sf->getObservationByClass<mrpt::obs::CObservation2DRangeScan>();
    if (!o) continue;
    const mrpt::poses::CPose3D p = pose->getMeanVal();
    kf.steps.push_back(stepFromScan(*o));
    kf.truth.push_back({p.x(), p.y(), p.yaw()});
  }
  return kf;
}

LocalizerParams realParams() {
  LocalizerParams p;
  p.seed = 11;
  p.max_particles = 20000;
  p.update_min_d = 0.0;  // the log has one pair per ~0.4 m already: use every one
  p.update_min_a = 0.0;
  p.laser_sigma_hit = 0.1;
  p.laser_likelihood_max_dist = 1.0;
  p.laser_max_beams = 90;
  p.match_dist = 0.15;
  return p;
}

struct RunResult {
  std::vector<LocalizerEstimate> est;
  double median_match_after_convergence = 0.0;
  double min_match_after_convergence = 1.0;
  int first_tracking = -1;
};

RunResult run(Localizer& loc, const std::vector<Step>& steps, bool verbose) {
  RunResult r;
  for (size_t k = 0; k < steps.size(); ++k) {
    const Step& s = steps[k];
    ScanInput in;
    in.ranges = s.ranges.data();
    in.n = s.ranges.size();
    in.angle_min = s.angle_min;
    in.angle_increment = s.inc;
    in.angle_max = s.angle_min + (in.n - 1) * s.inc;
    in.range_min = 0.0;
    in.range_max = s.range_max;
    in.stamp = s.stamp;
    const LocalizerEstimate e = loc.update(s.odom, in, s.laser);
    EXPECT_TRUE(e.valid) << e.reason;
    r.est.push_back(e);
    if (r.first_tracking < 0 && e.state == LocalizerState::Tracking) r.first_tracking = static_cast<int>(k);
    if (r.first_tracking >= 0) r.min_match_after_convergence = std::min(r.min_match_after_convergence, e.match_score);
    if (verbose || std::getenv("CN_DEBUG"))
      std::printf("  %2zu odom (%6.2f %6.2f %7.1f) est (%7.3f %7.3f %7.2f) n=%5d major=%.3f match=%.2f %s\n", k,
                  s.odom.x, s.odom.y, s.odom.yaw / kDeg, e.pose.x, e.pose.y, e.pose.yaw / kDeg, e.particles,
                  e.ellipse_major, e.match_score, toString(e.state));
  }
  std::vector<double> m;
  for (size_t k = std::max(0, r.first_tracking); k < r.est.size(); ++k) m.push_back(r.est[k].match_score);
  if (!m.empty()) {
    std::nth_element(m.begin(), m.begin() + m.size() / 2, m.end());
    r.median_match_after_convergence = m[m.size() / 2];
  }
  return r;
}
}  // namespace

TEST(LocalizerMrpt, ApertureQuirkCorrection) {
  // A 3-beam 180 deg scan of 2 m ranges inserted with the correction must mark cells at
  // -90, 0 and +90 deg (without it MRPT 2.5.8 puts them at -90, -30, +30).
  mrpt::obs::CObservation2DRangeScan o;
  o.aperture = static_cast<float>(M_PI);
  o.rightToLeft = true;
  o.resizeScanAndAssign(3, 2.0f, true);
  o.maxRange = 10.0f;
  mrpt::maps::COccupancyGridMap2D g(-3, 3, -3, 3, 0.05);
  g.insertObservation(correctedForInsertion(o), mrpt::poses::CPose3D());
  auto occupiedNear = [&](double x, double y) {
    float m = 1.f;
    for (double dx = -0.06; dx <= 0.06; dx += 0.02)
      for (double dy = -0.06; dy <= 0.06; dy += 0.02) m = std::min(m, g.getPos(x + dx, y + dy));
    return m < 0.45f;
  };
  EXPECT_TRUE(occupiedNear(0.0, -2.0));  // right beam end
  EXPECT_TRUE(occupiedNear(2.0, 0.0));   // centre beam
  EXPECT_TRUE(occupiedNear(0.0, 2.0));   // left beam
  EXPECT_FALSE(occupiedNear(2.0 * std::cos(M_PI / 6), -1.0));  // where the quirk would put it
}

TEST(LocalizerMrpt, ConvergesAndTracksRealLog) {
  if (!haveData()) GTEST_SKIP() << "mrpt-common datasets not found in " << kDir << " (apt-get install mrpt-common)";
  const OccupancyGridData map = buildMap(0.05, true);
  std::printf("map %d x %d cells at %.2f m, origin (%.2f, %.2f)\n", map.width, map.height, map.resolution,
              map.origin_x, map.origin_y);
  const std::vector<Step> steps = readLog();
  ASSERT_GE(steps.size(), 30u);

  // (1) Global localization over the whole map.
  Localizer glob(realParams());
  glob.setMap(map);
  glob.initGlobal();
  const RunResult g = run(glob, steps, true);
  const LocalizerEstimate& gl = g.est.back();
  std::printf("[global] converged at pair %d; final (%.3f, %.3f, %.2f deg) ellipse %.3f m match %.2f; min match "
              "after convergence %.2f\n",
              g.first_tracking, gl.pose.x, gl.pose.y, gl.pose.yaw / kDeg, gl.ellipse_major, gl.match_score,
              g.min_match_after_convergence);
  EXPECT_EQ(gl.state, LocalizerState::Tracking);
  ASSERT_GE(g.first_tracking, 0);
  EXPECT_LT(g.first_tracking, 20);
  // A wrong pose matches well for a pair or two, not for a median over 30 pairs.
  EXPECT_GT(g.median_match_after_convergence, 0.6);
  EXPECT_GT(gl.match_score, 0.55);

  // (2) A coarse Gaussian guess: the global run's pose at the first pair, moved 0.6 m and
  // 12 deg, sigma 0.5 m / 0.3 rad. Must end on the same pose as (1).
  const Pose2 ref0 = g.est[std::max(0, g.first_tracking)].pose;
  const Pose2 start = compose(ref0, inverse(compose(inverse(steps[0].odom), steps[std::max(0, g.first_tracking)].odom)));
  LocalizerParams p = realParams();
  p.max_particles = 5000;
  Localizer gauss(p);
  gauss.setMap(map);
  gauss.initGaussian(start.x + 0.45, start.y - 0.4, start.yaw + 12 * kDeg, 0.25, 0.25, 0.09);
  const RunResult r = run(gauss, steps, false);
  const LocalizerEstimate& gs = r.est.back();
  std::printf("[gaussian] start guess (%.2f, %.2f, %.1f deg); converged at pair %d; final (%.3f, %.3f, %.2f deg) "
              "match %.2f, %d particles; min match after convergence %.2f\n",
              start.x + 0.45, start.y - 0.4, (start.yaw + 12 * kDeg) / kDeg, r.first_tracking, gs.pose.x, gs.pose.y,
              gs.pose.yaw / kDeg, gs.match_score, gs.particles, r.min_match_after_convergence);
  EXPECT_EQ(gs.state, LocalizerState::Tracking);
  EXPECT_GT(r.median_match_after_convergence, 0.6);
  EXPECT_LT(std::hypot(gs.pose.x - gl.pose.x, gs.pose.y - gl.pose.y), 0.10);
  EXPECT_LT(std::abs(std::remainder(gs.pose.yaw - gl.pose.yaw, 2 * M_PI)), 2 * kDeg);
  // Agreement along the log: in the corridor stretch (pairs ~11-15, match < 0.5) the
  // along-corridor position is weakly observable and the two runs may differ by decimetres;
  // over the last 8 pairs (room with structure) they must agree.
  double worst = 0, worst_end = 0;
  for (size_t k = std::max(r.first_tracking, g.first_tracking); k < steps.size(); ++k) {
    const double d = std::hypot(r.est[k].pose.x - g.est[k].pose.x, r.est[k].pose.y - g.est[k].pose.y);
    worst = std::max(worst, d);
    if (k + 8 >= steps.size()) worst_end = std::max(worst_end, d);
  }
  std::printf("[agreement] max distance between the two runs once both track: %.3f m (last 8 pairs: %.3f m); "
              "median match global %.2f, gaussian %.2f\n",
              worst, worst_end, g.median_match_after_convergence, r.median_match_after_convergence);
  EXPECT_LT(worst_end, 0.15);
}

// Sparse scans: the simplemap's 72 keyframes replayed in order as the only scans, as a bag of
// keyframes (or a localizer starved of CPU) delivers them. The keyframe poses are the ground
// truth (the map is built from them). Odometry is the true increment between consecutive
// keyframes, in the previous keyframe's frame, with seeded Gaussian noise of wheel-odometry
// size over such increments: x and y each sigma = 4 % of the distance + 1 cm, yaw sigma = 4 %
// of the turn + 0.01 rad per metre driven (heading drift from wheel-diameter mismatch) +
// 0.25 deg. Start: a coarse Gaussian guess 0.4 m / 0.3 m and 10 deg off the first keyframe,
// prior sigma 0.5 m / 0.25 rad (covers it at < 1 sigma per axis). The localizer runs with its
// default parameters except what this input needs: update_min_d = update_min_a = 0 (every
// keyframe is a scan to use) and the seed. The RMSE counts every keyframe from index
// kKeyframeSkip on: keyframe 0 is weighted without motion, and the state machine's
// converged_updates (3) moving updates are what it allows itself to converge from a prior.
TEST(LocalizerMrpt, TracksSparseKeyframes) {
  if (!haveData()) GTEST_SKIP() << "mrpt-common datasets not found in " << kDir << " (apt-get install mrpt-common)";
  const OccupancyGridData map = buildMap(0.05, true);
  Keyframes kf = readKeyframes();
  ASSERT_GE(kf.steps.size(), 60u);
  constexpr size_t kKeyframeSkip = 3;
  double max_t = 0, max_r = 0, sum_t = 0;
  for (size_t k = 1; k < kf.truth.size(); ++k) {
    const Pose2 d = between(kf.truth[k - 1], kf.truth[k]);
    max_t = std::max(max_t, std::hypot(d.x, d.y));
    max_r = std::max(max_r, std::abs(d.yaw));
    sum_t += std::hypot(d.x, d.y);
  }
  std::printf("%zu keyframes, %.1f m; increments: mean %.2f m, max %.2f m, max turn %.1f deg\n", kf.truth.size(),
              sum_t, sum_t / (kf.truth.size() - 1), max_t, max_r / kDeg);

  const int kSeeds[] = {1, 2, 3, 4, 5};
  // Also with the scan tempered while tracking (config/localizer_tempered.yaml): the tempering
  // is for steady tracking over small steps; a keyframe increment is weighed in full (with
  // the power applied to every tracking update, RMSE 0.3-0.5 m here over these 5 seeds).
  for (const double power : {1.0, 0.3})
  for (const int seed : kSeeds) {
    std::mt19937 eng(static_cast<uint32_t>(seed));
    std::normal_distribution<double> n01(0.0, 1.0);
    Pose2 odo{0.0, 0.0, 0.0};
    for (size_t k = 0; k < kf.steps.size(); ++k) {
      if (k > 0) {
        const Pose2 d = between(kf.truth[k - 1], kf.truth[k]);
        const double t = std::hypot(d.x, d.y);
        const double s_xy = 0.04 * t + 0.01, s_yaw = 0.04 * std::abs(d.yaw) + 0.01 * t + 0.25 * kDeg;
        const Pose2 noisy{d.x + s_xy * n01(eng), d.y + s_xy * n01(eng), d.yaw + s_yaw * n01(eng)};
        odo = compose(odo, noisy);
      }
      kf.steps[k].odom = odo;  // stamps: the scans' own (0.2-83 s apart)
    }
    LocalizerParams p;
    p.seed = seed;
    p.update_min_d = 0.0;
    p.update_min_a = 0.0;
    p.likelihood_power = power;
    Localizer loc(p);
    loc.setMap(map);
    const Pose2& t0 = kf.truth[0];
    loc.initGaussian(t0.x + 0.4, t0.y - 0.3, t0.yaw + 10 * kDeg, 0.25, 0.25, 0.0625);
    const RunResult r = run(loc, kf.steps, false);
    double se = 0, se_yaw = 0, worst = 0;
    size_t worst_k = 0, n = 0;
    for (size_t k = kKeyframeSkip; k < r.est.size(); ++k) {
      const double e = std::hypot(r.est[k].pose.x - kf.truth[k].x, r.est[k].pose.y - kf.truth[k].y);
      const double ey = std::remainder(r.est[k].pose.yaw - kf.truth[k].yaw, 2 * M_PI);
      se += e * e;
      se_yaw += ey * ey;
      ++n;
      if (e > worst) {
        worst = e;
        worst_k = k;
      }
      if (std::getenv("CN_DEBUG"))
        std::printf("    kf %2zu err %.3f m %.2f deg n=%d ess %.4f stages %d %s\n", k, e, ey / kDeg, r.est[k].particles, r.est[k].ess, r.est[k].tempering_stages,
                    toString(r.est[k].state));
    }
    const double rmse = std::sqrt(se / n), rmse_yaw = std::sqrt(se_yaw / n);
    std::printf("[keyframes power %.1f seed %d] keyframes %zu-%zu: position RMSE %.3f m, yaw RMSE %.2f deg, worst "
                "%.3f m at keyframe %zu; final state %s\n",
                power, seed, kKeyframeSkip, r.est.size() - 1, rmse, rmse_yaw / kDeg, worst, worst_k,
                toString(r.est.back().state));
    EXPECT_LE(rmse, 0.10) << "power " << power << " seed " << seed;
    EXPECT_LE(worst, 0.30) << "power " << power << " seed " << seed << " keyframe " << worst_k;
    EXPECT_LE(rmse_yaw, 2.0 * kDeg) << "power " << power << " seed " << seed;
    EXPECT_EQ(r.est.back().state, LocalizerState::Tracking) << "power " << power << " seed " << seed;
  }
}
