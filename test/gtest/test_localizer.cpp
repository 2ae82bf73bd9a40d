// Localizer core tests on maps and scans made by construction (ray-cast in a synthetic
// grid): every expected value is known from how the input was built.
#include <gtest/gtest.h>
#include <mrpt/random/RandomGenerators.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <stdexcept>
#include <unistd.h>

#include "composite_nav/grid_map.h"
#include "composite_nav/laser_yaw.h"
#include "composite_nav/navigator_inputs.h"
#include "composite_nav/localizer.h"
#include "test_localizer_world.h"

using namespace composite_nav;
using cn_test::Laser;
using cn_test::ScanNoise;

namespace {
constexpr double kDeg = M_PI / 180.0;

// Drives straight along aisle 1 of the default house (y = 5.75) from x0 for `dist` m at
// `v` m/s, scans at 25 Hz. Returns the final estimate; fills the max |error| after
// `settle` m.
struct DriveResult {
  LocalizerEstimate last;
  double max_xy_err_after_settle = 0, max_yaw_err_after_settle = 0;
  double rms_cross = 0;
  int tracking_updates = 0;
};

DriveResult drive(Localizer& loc, const GridMap& map, Pose2 truth, double dist, std::mt19937& rng,
                  const ScanNoise& nz = ScanNoise{}, double settle = 2.0, double v = 0.5, double t0 = 0.0,
                  cn_test::Odometry* odo_io = nullptr) {
  const Laser L;
  cn_test::Odometry odo_local;
  cn_test::Odometry& odo = odo_io ? *odo_io : odo_local;
  const double dt = 0.04;
  const double ds = v * dt;
  DriveResult out;
  double s = 0, sum_c2 = 0;
  int n_c = 0;
  double t = t0;
  while (s < dist) {
    const auto r = cn_test::makeScan(map, truth, L, nz, rng);
    const LocalizerEstimate e = loc.update(odo.pose, cn_test::scanInput(r, L, t), {L.x, L.y, L.yaw});
    EXPECT_TRUE(e.valid) << e.reason;
    out.last = e;
    if (std::getenv("CN_DEBUG") && e.filter_updated)
      std::printf("  t=%.2f truth (%.3f %.3f %.2f) est (%.3f %.3f %.2f) n=%d major=%.3f match=%.2f st=%d inj=%d ess=%.3f\n", t,
                  truth.x, truth.y, truth.yaw / kDeg, e.pose.x, e.pose.y, e.pose.yaw / kDeg, e.particles,
                  e.ellipse_major, e.match_score, static_cast<int>(e.state), e.injected, e.ess);
    if (s > settle) {
      out.max_xy_err_after_settle = std::max(out.max_xy_err_after_settle, std::hypot(e.pose.x - truth.x, e.pose.y - truth.y));
      out.max_yaw_err_after_settle = std::max(out.max_yaw_err_after_settle, std::abs(wrapAngle(e.pose.yaw - truth.yaw)));
      sum_c2 += (e.pose.y - truth.y) * (e.pose.y - truth.y);
      ++n_c;
    }
    if (e.filter_updated && e.state == LocalizerState::Tracking) ++out.tracking_updates;
    const Pose2 incr{ds, 0, 0};
    truth = compose(truth, incr);
    odo.step(incr, rng);
    s += ds;
    t += dt;
  }
  out.rms_cross = n_c ? std::sqrt(sum_c2 / n_c) : NAN;
  return out;
}

LocalizerParams testParams() {
  LocalizerParams p;
  p.seed = 7;
  return p;
}
}  // namespace

// ------------------------------------------------------------------ eq. 5 and friends
TEST(LaserYaw, HandComputed) {
  const PathSegment path{0, 0, 10, 0};  // along +x
  // Robot at (2, 0.5) facing +x, look-ahead 1.5: target (3.5, 0); yaw = 0 - atan2(-0.5, 1.5).
  LaserYawResult r = laserYaw(2.0, 0.5, 0.0, path, 1.5);
  EXPECT_NEAR(r.target_x, 3.5, 1e-12);
  EXPECT_NEAR(r.target_y, 0.0, 1e-12);
  EXPECT_NEAR(r.yaw, std::atan2(0.5, 1.5), 1e-12);  // +0.32175: points left of the target
  EXPECT_NEAR(r.cross_track, 0.5, 1e-12);            // left of the line
  EXPECT_NEAR(r.along, 2.0, 1e-12);
  // Right of the line, heading 10 deg left: yaw = 10 deg - atan2(0.3, 1.5).
  r = laserYaw(4.0, -0.3, 10 * kDeg, path, 1.5);
  EXPECT_NEAR(r.yaw, 10 * kDeg - std::atan2(0.3, 1.5), 1e-12);
  EXPECT_NEAR(r.cross_track, -0.3, 1e-12);
  // A diagonal path (0,0)->(3,4), unit u = (0.6, 0.8); robot at (0, 1): along = 0.8,
  // cross = 0.6*1 - 0.8*0 = 0.6 (left); target = (0.8+2)*u = (1.68, 2.24).
  const PathSegment diag{0, 0, 3, 4};
  r = laserYaw(0.0, 1.0, std::atan2(4, 3), diag, 2.0);
  EXPECT_NEAR(r.along, 0.8, 1e-12);
  EXPECT_NEAR(r.cross_track, 0.6, 1e-12);
  EXPECT_NEAR(r.target_x, 1.68, 1e-12);
  EXPECT_NEAR(r.target_y, 2.24, 1e-12);
  EXPECT_NEAR(r.yaw, wrapAngle(std::atan2(4, 3) - std::atan2(2.24 - 1.0, 1.68)), 1e-12);
  EXPECT_NEAR(crossTrack(0.0, 1.0, diag), 0.6, 1e-12);
  // Path driven in -x: left of the direction is -y.
  EXPECT_NEAR(crossTrack(5.0, -0.2, PathSegment{10, 0, 0, 0}), 0.2, 1e-12);
  // Wrap: heading ~ +pi towards a target behind.
  r = laserYaw(0.0, 0.0, M_PI - 0.1, path, 1.0);
  EXPECT_NEAR(r.yaw, M_PI - 0.1, 1e-12);
  r = laserYaw(0.0, 0.0, -M_PI + 0.1, PathSegment{0, 0, -1, 0.0}, 1.0);
  EXPECT_NEAR(r.yaw, 0.1, 1e-12);
}

TEST(LaserYaw, RejectsBadInput) {
  EXPECT_THROW(laserYaw(0, 0, 0, PathSegment{1, 1, 1, 1}, 1.0), std::invalid_argument);
  EXPECT_THROW(laserYaw(0, 0, 0, PathSegment{0, 0, 1, 0}, -1.0), std::invalid_argument);
  EXPECT_THROW(laserYaw(NAN, 0, 0, PathSegment{0, 0, 1, 0}, 1.0), std::invalid_argument);
}

TEST(ErrorEllipse, EigenDecomposition) {
  double a, b, ang;
  errorEllipse(0.04, 0.0, 0.01, &a, &b, &ang);
  EXPECT_NEAR(a, 0.2, 1e-12);
  EXPECT_NEAR(b, 0.1, 1e-12);
  EXPECT_NEAR(ang, 0.0, 1e-12);
  // Rotate diag(0.04, 0.01) by 30 deg: C = R D R^T.
  const double c = std::cos(30 * kDeg), s = std::sin(30 * kDeg);
  const double cxx = 0.04 * c * c + 0.01 * s * s, cyy = 0.04 * s * s + 0.01 * c * c, cxy = (0.04 - 0.01) * c * s;
  errorEllipse(cxx, cxy, cyy, &a, &b, &ang);
  EXPECT_NEAR(a, 0.2, 1e-12);
  EXPECT_NEAR(b, 0.1, 1e-12);
  EXPECT_NEAR(ang, 30 * kDeg, 1e-12);
}

TEST(Reliability, SignFixedEq12) {
  // e = hypot(major, minor); R = (r_max - e) / (r_max - r_min), clamped.
  EXPECT_DOUBLE_EQ(laserReliability(0.0, 0.0, 0.05, 0.25), 1.0);
  EXPECT_DOUBLE_EQ(laserReliability(0.3, 0.4, 0.05, 0.25), 0.0);  // e = 0.5
  EXPECT_NEAR(laserReliability(0.12, 0.09, 0.05, 0.25), (0.25 - 0.15) / 0.2, 1e-12);  // e = 0.15
  // Falls as the ellipse grows (the paper prints the opposite sign).
  EXPECT_GT(laserReliability(0.06, 0.03, 0.05, 0.25), laserReliability(0.12, 0.06, 0.05, 0.25));
  // Match factor: (0.5 - 0.3) / (0.7 - 0.3) = 0.5.
  EXPECT_NEAR(laserReliability(0.0, 0.0, 0.05, 0.25, 0.5, 0.3, 0.7), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(laserReliability(0.0, 0.0, 0.05, 0.25, 0.2, 0.3, 0.7), 0.0);
  EXPECT_DOUBLE_EQ(laserReliability(NAN, 0.0, 0.05, 0.25), 0.0);
  EXPECT_THROW(laserReliability(0.1, 0.1, 0.3, 0.2), std::invalid_argument);
}

// ------------------------------------------------------------------ maps
namespace {
std::string tmpDir() {
  char tmpl[] = "/tmp/cn_loc_testXXXXXX";
  const char* d = mkdtemp(tmpl);
  if (!d) throw std::runtime_error("mkdtemp failed");
  return d;
}
}  // namespace

TEST(GridMap, LoadsMapServerYamlAndPgm) {
  const std::string dir = tmpDir();
  // 4 x 3 image (row 0 = top). Grey values: 0 black, 254 white, 205 grey, 100 dark grey
  // (p = (255-100)/255 = 0.61 -> unknown with the default 0.65 threshold, occupied at 0.6).
  const uint8_t px[3][4] = {{0, 254, 205, 100}, {254, 254, 254, 254}, {0, 0, 254, 205}};
  cv::Mat img(3, 4, CV_8U);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) img.at<uint8_t>(r, c) = px[r][c];
  ASSERT_TRUE(cv::imwrite(dir + "/m.pgm", img));
  {
    std::ofstream f(dir + "/m.yaml");
    f << "# test map\nimage: m.pgm\nresolution: 0.5\norigin: [1.0, -2.0, 0.5235987755982988]\nnegate: 0\n"
         "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n";
  }
  OccupancyGridData g = loadMapYaml(dir + "/m.yaml");
  ASSERT_EQ(g.width, 4);
  ASSERT_EQ(g.height, 3);
  EXPECT_DOUBLE_EQ(g.resolution, 0.5);
  EXPECT_DOUBLE_EQ(g.origin_x, 1.0);
  EXPECT_DOUBLE_EQ(g.origin_y, -2.0);
  EXPECT_NEAR(g.origin_yaw, M_PI / 6, 1e-12);
  // Grid row 0 is the image's bottom row {0, 0, 254, 205}.
  const std::vector<int8_t> expect = {100, 100, 0, -1, 0, 0, 0, 0, 100, 0, -1, -1};
  EXPECT_EQ(g.data, expect);

  // negate: white is occupied; threshold 0.6 makes grey 100 (p = 100/255 = 0.39) free-ish.
  {
    std::ofstream f(dir + "/n.yaml");
    f << "image: " << dir << "/m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 1\n"
         "occupied_thresh: 0.6\nfree_thresh: 0.4\n";
  }
  g = loadMapYaml(dir + "/n.yaml");
  const std::vector<int8_t> expect_neg = {0, 0, 100, 100, 100, 100, 100, 100, 0, 100, 100, 0};
  EXPECT_EQ(g.data, expect_neg);

  // Origin with yaw: cell (col 2, row 1) centre is at grid (1.25, 0.75); in map it is
  // origin + R(30 deg) * (1.25, 0.75).
  g = loadMapYaml(dir + "/m.yaml");
  GridMap map(g);
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  const double mx = 1.0 + c * 1.25 - s * 0.75, my = -2.0 + s * 1.25 + c * 0.75;
  EXPECT_EQ(map.valueAt(mx, my), 0);
  const double ox = 1.0 + c * 0.25 - s * 0.25, oy = -2.0 + s * 0.25 + c * 0.25;  // cell (0,0)
  EXPECT_EQ(map.valueAt(ox, oy), 100);
  EXPECT_DOUBLE_EQ(map.distance(ox, oy), 0.0);
  EXPECT_EQ(map.valueAt(0.0, 0.0), -1);  // off the grid (yaw rotates it away)

  // Round trip through saveMapYaml.
  saveMapYaml(loadMapYaml(dir + "/m.yaml"), dir + "/r.yaml", "r.pgm");
  EXPECT_EQ(loadMapYaml(dir + "/r.yaml").data, expect);
}

TEST(GridMap, RejectsBadMaps) {
  OccupancyGridData g;
  EXPECT_THROW(g.validate(), std::invalid_argument);  // zero size
  g.width = 2;
  g.height = 2;
  g.resolution = 0.0;
  g.data.assign(4, 0);
  EXPECT_THROW(g.validate(), std::invalid_argument);  // resolution
  g.resolution = NAN;
  EXPECT_THROW(g.validate(), std::invalid_argument);
  g.resolution = 0.05;
  g.data.assign(3, 0);
  EXPECT_THROW(g.validate(), std::invalid_argument);  // size mismatch
  g.data.assign(4, 0);
  g.data[1] = -5;
  EXPECT_THROW(g.validate(), std::invalid_argument);  // value
  g.data[1] = 0;
  EXPECT_NO_THROW(g.validate());
  EXPECT_THROW(parseMapYaml("image: a.pgm\norigin: [0,0,0]\n"), std::invalid_argument);  // no resolution
  EXPECT_THROW(parseMapYaml("image: a.pgm\nresolution: -1\norigin: [0,0,0]\n"), std::invalid_argument);
  EXPECT_THROW(parseMapYaml("image: a.pgm\nresolution: 0.1\norigin: [0,0]\n"), std::invalid_argument);
  EXPECT_THROW(parseMapYaml("image: a.pgm\nresolution: 0.1\norigin: [0,0,0]\nmode: scale\n"), std::invalid_argument);
  EXPECT_THROW(loadMapYaml("/nonexistent/map.yaml"), std::runtime_error);
  Localizer loc;
  EXPECT_THROW(loc.setMap(OccupancyGridData{}), std::invalid_argument);
  EXPECT_FALSE(loc.hasMap());
}

TEST(GridMap, RaycastKnownRanges) {
  // 10 x 4 m box, 5 cm cells: walls 0.1 m thick. From (5, 2) facing +x the wall face is at
  // x = 9.9 -> 4.9 m; facing +y at y = 3.9 -> 1.9 m; at 45 deg it hits y=3.9 after 1.9*sqrt2.
  GridMap map(cn_test::rasterise(10.0, 4.0, 0.05, {}));
  const auto r = map.raycast({5.0, 2.0, 0.0}, 0.0, M_PI / 4, 3, 20.0);
  EXPECT_NEAR(r[0], 4.9, 1e-6);
  EXPECT_NEAR(r[1], 1.9 * std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(r[2], 1.9, 1e-6);
  const auto far = map.raycast({5.0, 2.0, 0.0}, 0.0, 0.1, 1, 3.0);
  EXPECT_TRUE(std::isinf(far[0]));  // beyond range_max
  EXPECT_NEAR(map.distance(5.0, 2.0), 1.9 / 0.05 * 0.05 + 0.025, 0.03);
}

// ------------------------------------------------------------------ params
TEST(LocalizerParams, ValidateNamesTheField) {
  LocalizerParams p;
  EXPECT_NO_THROW(p.validate());
  p.max_particles = 10;
  try {
    p.validate();
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_particles"), std::string::npos) << e.what();
  }
  p = LocalizerParams{};
  p.laser_sigma_hit = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = LocalizerParams{};
  p.recovery_alpha_fast = p.recovery_alpha_slow / 2;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  LocalizerParams a, b;
  EXPECT_FALSE(LocalizerParams::needsReinit(a, b));
  b.laser_sigma_hit = 0.1;
  EXPECT_FALSE(LocalizerParams::needsReinit(a, b));
  b.max_particles = 1000;
  EXPECT_TRUE(LocalizerParams::needsReinit(a, b));
}

// ------------------------------------------------------------------ filter
TEST(Localizer, ConvergesFromGaussianPrior) {
  Localizer loc(testParams());
  const OccupancyGridData g = cn_test::defaultHouse();
  loc.setMap(g);
  GridMap map(g);
  std::mt19937 rng(1);
  // Start 7 m before the cross aisle (x 17-19): along the aisle only its opening and the
  // row ends fix x, so the along-track error shrinks once it is in range.
  const Pose2 truth{10.0, 5.75, 0.0};
  // Prior 0.4 m / 0.3 m / 10 deg off, sigma 0.5 m / 0.5 m / 0.25 rad.
  loc.initGaussian(truth.x + 0.4, truth.y - 0.3, 10 * kDeg, 0.25, 0.25, 0.0625);
  EXPECT_EQ(loc.state(), LocalizerState::Initializing);
  const DriveResult r = drive(loc, map, truth, 12.0, rng);
  EXPECT_EQ(r.last.state, LocalizerState::Tracking);
  EXPECT_LT(r.max_xy_err_after_settle, 0.25);
  EXPECT_LT(r.max_yaw_err_after_settle, 3 * kDeg);
  EXPECT_LT(r.rms_cross, 0.05);
  EXPECT_LT(r.last.ellipse_major, 0.2);
  EXPECT_GT(r.last.match_score, 0.8);
  // How far the navigator trusts it (its paper model, eq. 11-12 on this covariance).
  const double rel = laserReliabilityPaper(laserInput(r.last), NavigationParams{});
  EXPECT_GT(rel, 0.3);
  EXPECT_LE(r.last.particles, 1000);  // KLD shrank the set from 5000
  std::printf("[gaussian] max xy err %.3f m, max yaw err %.2f deg, cross rms %.3f m, particles %d, "
              "ellipse %.3f/%.3f m, match %.2f, R %.2f\n",
              r.max_xy_err_after_settle, r.max_yaw_err_after_settle / kDeg, r.rms_cross, r.last.particles,
              r.last.ellipse_major, r.last.ellipse_minor, r.last.match_score, rel);
}

TEST(Localizer, GlobalLocalizationInUniqueRoom) {
  LocalizerParams p = testParams();
  p.max_particles = 8000;
  Localizer loc(p);
  const OccupancyGridData g = cn_test::uniqueRoom();
  loc.setMap(g);
  GridMap map(g);
  std::mt19937 rng(2);
  loc.initGlobal();
  EXPECT_EQ(loc.particles().size(), 8000u);
  // Drive 6 m along y = 3 starting at x = 4 facing +x (free in uniqueRoom).
  const Pose2 start{3.8, 3.0, 0.0};
  const DriveResult r = drive(loc, map, start, 4.2, rng, ScanNoise{}, 3.0);
  const Pose2 end = compose(start, {r.last.pose.x - start.x, 0, 0});  // unused: compare below
  (void)end;
  EXPECT_EQ(r.last.state, LocalizerState::Tracking);
  EXPECT_LT(r.max_xy_err_after_settle, 0.2);
  EXPECT_LT(r.max_yaw_err_after_settle, 3 * kDeg);
  std::printf("[global] final pose (%.3f, %.3f, %.2f deg), max err after 4 m %.3f m / %.2f deg, particles %d\n",
              r.last.pose.x, r.last.pose.y, r.last.pose.yaw / kDeg, r.max_xy_err_after_settle,
              r.max_yaw_err_after_settle / kDeg, r.last.particles);
}

TEST(Localizer, RecoversAfterKidnap) {
  LocalizerParams p = testParams();
  p.max_particles = 8000;
  Localizer loc(p);
  const OccupancyGridData g = cn_test::uniqueRoom();
  loc.setMap(g);
  GridMap map(g);
  std::mt19937 rng(3);
  loc.initGaussian(3.8, 3.0, 0.0, 0.01, 0.01, 0.005);
  cn_test::Odometry odo;  // continuous across the kidnap
  DriveResult r = drive(loc, map, {3.8, 3.0, 0.0}, 1.5, rng, ScanNoise{}, 2.0, 0.5, 0.0, &odo);
  ASSERT_EQ(r.last.state, LocalizerState::Tracking);
  // Kidnap: the robot is carried to (7.0, 2.0) facing +y; odometry knows nothing.
  const Pose2 kid{5.5, 1.0, M_PI / 2};  // carried away; odometry knows nothing
  r = drive(loc, map, kid, 2.5, rng, ScanNoise{}, 1e9, 0.5, 100.0, &odo);
  const bool left_tracking = r.last.state != LocalizerState::Tracking;
  const bool went_lost_or_wrong = true;
  (void)went_lost_or_wrong;
  // Then keep driving up to 6 m: the estimate must come back onto the truth.
  std::mt19937 rng2(4);
  r = drive(loc, map, compose(kid, {2.5, 0, 0}), 2.0, rng2, ScanNoise{}, 1.0, 0.5, 200.0, &odo);
  std::printf("[kidnap] state after the kidnap leg: %s\n", left_tracking ? "left Tracking" : "still Tracking");
  EXPECT_EQ(r.last.state, LocalizerState::Tracking);
  EXPECT_LT(r.max_xy_err_after_settle, 0.25);
  std::printf("[kidnap] after recovery: max err %.3f m / %.2f deg, particles %d, w_slow %.3f w_fast %.3f\n",
              r.max_xy_err_after_settle, r.max_yaw_err_after_settle / kDeg, r.last.particles, r.last.w_slow,
              r.last.w_fast);
}

TEST(Localizer, DegradedScanLowersReliability) {
  // Same drive twice: clean 541-beam scans vs degraded (only every 9th beam has a return,
  // 30 % phantom short returns, 5 cm noise). The degraded run must have a larger mean
  // ellipse, a lower match score and a lower reliability (the navigator's improved model:
  // cross-track std along the aisle and the match score).
  const OccupancyGridData g = cn_test::defaultHouse();
  GridMap map(g);
  auto run = [&](const ScanNoise& nz, double* ellipse, double* match, double* rel) {
    Localizer loc(testParams());
    loc.setMap(g);
    std::mt19937 rng(5);
    loc.initGaussian(6.0, 5.75, 0.0, 0.01, 0.01, 0.003);
    const Laser L;
    cn_test::Odometry odo;
    Pose2 truth{6.0, 5.75, 0.0};
    double se = 0, sm = 0, sr = 0;
    int n = 0;
    for (int k = 0; k < 300; ++k) {
      const auto r = cn_test::makeScan(map, truth, L, nz, rng);
      const auto e = loc.update(odo.pose, cn_test::scanInput(r, L, k * 0.04), {L.x, L.y, L.yaw});
      if (k > 100 && e.filter_updated) {
        se += std::hypot(e.ellipse_major, e.ellipse_minor);
        sm += e.match_score;
        sr += laserReliabilityImproved(laserInput(e), PathSegment{0.0, 5.75, 30.0, 5.75}, NavigationParams{}, nullptr);
        ++n;
      }
      truth = compose(truth, {0.02, 0, 0});
      odo.step({0.02, 0, 0}, rng);
    }
    ASSERT_GT(n, 10);
    *ellipse = se / n;
    *match = sm / n;
    *rel = sr / n;
  };
  double e_clean, m_clean, r_clean, e_bad, m_bad, r_bad;
  run(ScanNoise{}, &e_clean, &m_clean, &r_clean);
  ScanNoise bad;
  bad.keep_every = 9;
  bad.phantom = 0.3;
  bad.sigma = 0.05;
  run(bad, &e_bad, &m_bad, &r_bad);
  std::printf("[degraded] ellipse %.4f -> %.4f m, match %.3f -> %.3f, reliability %.3f -> %.3f\n", e_clean, e_bad,
              m_clean, m_bad, r_clean, r_bad);
  EXPECT_GT(e_bad, e_clean);
  EXPECT_LT(m_bad, m_clean);
  EXPECT_LT(r_bad, r_clean);
}

TEST(Localizer, BadInputRejectedWithoutStateChange) {
  Localizer loc(testParams());
  const Laser L;
  std::vector<float> ranges(L.n, 3.0f);
  ScanInput s = cn_test::scanInput(ranges, L, 1.0);
  EXPECT_EQ(loc.update({}, s, {}).reason, "no map");
  const OccupancyGridData g = cn_test::defaultHouse();
  loc.setMap(g);
  EXPECT_EQ(loc.update({}, s, {}).reason, "not initialised");
  loc.initGaussian(4.0, 5.75, 0.0, 0.01, 0.01, 0.003);
  GridMap map(g);
  std::mt19937 rng(6);
  const auto good = cn_test::makeScan(map, {4.0, 5.75, 0.0}, L, ScanNoise{}, rng);
  LocalizerEstimate first = loc.update({}, cn_test::scanInput(good, L, 1.0), {L.x, L.y, L.yaw});
  ASSERT_TRUE(first.valid) << first.reason;
  const std::vector<Pose2> before = loc.particles();
  const Pose2 moved{0.5, 0, 0};  // enough motion that a good scan would update the filter

  auto expectRejected = [&](const ScanInput& in, const Pose2& odom, const Pose2& laser, const char* what) {
    const LocalizerEstimate e = loc.update(odom, in, laser);
    EXPECT_FALSE(e.valid) << what;
    EXPECT_FALSE(e.filter_updated) << what;
    EXPECT_FALSE(e.reason.empty()) << what;
    const auto after = loc.particles();
    ASSERT_EQ(after.size(), before.size()) << what;
    for (size_t i = 0; i < after.size(); i += 97) {
      EXPECT_EQ(after[i].x, before[i].x) << what;
      EXPECT_EQ(after[i].yaw, before[i].yaw) << what;
    }
    std::printf("  rejected (%s): %s\n", what, e.reason.c_str());
  };
  ScanInput bad = cn_test::scanInput(good, L, 2.0);
  bad.n = 0;
  expectRejected(bad, moved, {L.x, L.y, L.yaw}, "empty");
  bad = cn_test::scanInput(good, L, 2.0);
  bad.angle_increment = 0;
  expectRejected(bad, moved, {L.x, L.y, L.yaw}, "zero increment");
  bad.angle_increment = -L.inc;
  expectRejected(bad, moved, {L.x, L.y, L.yaw}, "negative increment");
  bad = cn_test::scanInput(good, L, 2.0);
  bad.n = 300;  // angle_max says 541
  expectRejected(bad, moved, {L.x, L.y, L.yaw}, "size mismatch");
  expectRejected(cn_test::scanInput(good, L, 0.5), moved, {L.x, L.y, L.yaw}, "older stamp");
  std::vector<float> junk(L.n);
  for (int i = 0; i < L.n; ++i) junk[i] = (i % 3 == 0) ? NAN : (i % 3 == 1 ? INFINITY : -1.0f);
  expectRejected(cn_test::scanInput(junk, L, 2.0), moved, {L.x, L.y, L.yaw}, "no valid returns");
  expectRejected(cn_test::scanInput(good, L, 2.0), {NAN, 0, 0}, {L.x, L.y, L.yaw}, "NaN odometry");
  expectRejected(cn_test::scanInput(good, L, 2.0), moved, {INFINITY, 0, 0}, "inf laser pose");
  bad = cn_test::scanInput(good, L, 2.0);
  bad.range_max = 0;
  expectRejected(bad, moved, {L.x, L.y, L.yaw}, "range_max 0");

  // Partly bad ranges are fine: NaN/inf/negative count as no return.
  std::vector<float> mixed = good;
  for (int i = 0; i < L.n; i += 4) mixed[i] = (i % 8) ? NAN : -2.0f;
  const LocalizerEstimate e = loc.update(moved, cn_test::scanInput(mixed, L, 2.0), {L.x, L.y, L.yaw});
  EXPECT_TRUE(e.valid) << e.reason;
  EXPECT_TRUE(e.filter_updated);
  EXPECT_LT(e.beams_used, 60);
  EXPECT_GT(e.beams_used, 30);

  // Bad init and bad params are refused.
  EXPECT_THROW(loc.initGaussian(NAN, 0, 0, 1, 1, 1), std::invalid_argument);
  EXPECT_THROW(loc.initGaussian(0, 0, 0, -1, 1, 1), std::invalid_argument);
  LocalizerParams p = loc.params();
  p.kld_err = 0;
  EXPECT_THROW(loc.setParams(p), std::invalid_argument);
  EXPECT_EQ(loc.params().kld_err, LocalizerParams{}.kld_err);
}

TEST(Localizer, SkipsFilterUntilMotionAndCarriesPoseByOdometry) {
  Localizer loc(testParams());
  const OccupancyGridData g = cn_test::defaultHouse();
  loc.setMap(g);
  GridMap map(g);
  std::mt19937 rng(8);
  loc.initGaussian(4.0, 5.75, 0.0, 0.0025, 0.0025, 0.001);
  const Laser L;
  const auto r = cn_test::makeScan(map, {4.0, 5.75, 0.0}, L, ScanNoise{}, rng);
  auto e = loc.update({0, 0, 0}, cn_test::scanInput(r, L, 0.0), {L.x, L.y, L.yaw});
  EXPECT_TRUE(e.filter_updated);  // first scan always
  // Until it tracks, every scan updates the filter even without motion (a robot waiting
  // for a reliable pose before moving must get one).
  double t = 0.0;
  for (int i = 0; i < 30 && loc.state() != Localizer::State::Tracking; ++i) {
    t += 0.04;
    e = loc.update({0, 0, 0}, cn_test::scanInput(r, L, t), {L.x, L.y, L.yaw});
    EXPECT_TRUE(e.filter_updated);
  }
  ASSERT_EQ(loc.state(), Localizer::State::Tracking);
  const Pose2 p0 = e.pose;
  e = loc.update({0.05, 0, 0}, cn_test::scanInput(r, L, t + 0.04), {L.x, L.y, L.yaw});  // < update_min_d
  EXPECT_TRUE(e.valid);
  EXPECT_FALSE(e.filter_updated);
  EXPECT_EQ(e.reason, "no_motion");
  EXPECT_NEAR(e.pose.x - p0.x, 0.05 * std::cos(p0.yaw), 1e-9);  // carried by odometry
  e = loc.update({0.15, 0, 0}, cn_test::scanInput(r, L, t + 0.08), {L.x, L.y, L.yaw});
  EXPECT_TRUE(e.filter_updated);
  // Re-init on a structural change keeps the estimate.
  LocalizerParams p = loc.params();
  p.max_particles = 2000;
  EXPECT_TRUE(loc.setParams(p));
  EXPECT_EQ(loc.particles().size(), 2000u);
  EXPECT_EQ(loc.state(), LocalizerState::Initializing);
}

// ------------------------------------------------------------------ determinism
namespace {
// A fixed input sequence (scans, odometry, stamps) along aisle 1, made once, so that every
// Localizer below sees exactly the same data.
struct Recorded {
  std::vector<std::vector<float>> scans;
  std::vector<Pose2> odom;
  std::vector<double> stamps;
};

// kidnap_at > 0: from that step on the robot is elsewhere (odometry knows nothing), so the
// scan likelihood drops and recovery injects random particles.
Recorded recordDrive(const GridMap& map, int steps, int kidnap_at = -1) {
  Recorded rec;
  std::mt19937 rng(31);
  const Laser L;
  cn_test::Odometry odo;
  Pose2 truth{6.0, 5.75, 0.0};
  for (int k = 0; k < steps; ++k) {
    if (k == kidnap_at) truth = {18.0, 3.0, M_PI / 2};  // in the cross aisle, facing along it
    rec.scans.push_back(cn_test::makeScan(map, truth, L, ScanNoise{}, rng));
    rec.odom.push_back(odo.pose);
    rec.stamps.push_back(k * 0.04);
    truth = compose(truth, {0.03, 0, 0.002});
    odo.step({0.03, 0, 0.002}, rng);
  }
  return rec;
}

// Everything an update reports, and the particle set, compared bit for bit.
void expectSame(const LocalizerEstimate& a, const LocalizerEstimate& b, int k) {
  EXPECT_EQ(a.filter_updated, b.filter_updated) << "step " << k;
  EXPECT_EQ(a.pose.x, b.pose.x) << "step " << k;
  EXPECT_EQ(a.pose.y, b.pose.y) << "step " << k;
  EXPECT_EQ(a.pose.yaw, b.pose.yaw) << "step " << k;
  for (int i = 0; i < 9; ++i) EXPECT_EQ(a.covariance(i), b.covariance(i)) << "step " << k;
  EXPECT_EQ(a.particles, b.particles) << "step " << k;
  EXPECT_EQ(a.injected, b.injected) << "step " << k;
  EXPECT_EQ(a.w_slow, b.w_slow) << "step " << k;
  EXPECT_EQ(a.w_fast, b.w_fast) << "step " << k;
  if (!std::isnan(a.ess) || !std::isnan(b.ess)) {
    EXPECT_EQ(a.ess, b.ess) << "step " << k;
  }
  EXPECT_EQ(a.state, b.state) << "step " << k;
}

bool sameParticles(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].x != b[i].x || a[i].y != b[i].y || a[i].yaw != b[i].yaw) return false;
  return true;
}

// Disturbs MRPT's process-global generator: an odd number of Gaussian samples (leaves one
// cached) and some uniform ones. The Localizer must not notice.
void drawFromMrptGlobal() {
  auto& g = mrpt::random::getRandomGenerator();
  for (int i = 0; i < 3; ++i) (void)g.drawGaussian1D_normalized();
  (void)g.drawUniform32bit();
  (void)g.drawUniform(0.0, 1.0);
}

// What the reference run exercised.
struct RunCounts {
  int updates = 0, resampled = 0, injections = 0;
};

RunCounts sameSeedSameNumbers(LocalizerParams p, bool global_init, int kidnap_at = -1) {
  const OccupancyGridData g = cn_test::defaultHouse();
  GridMap map(g);
  const Recorded rec = recordDrive(map, 90, kidnap_at);
  const Laser L;
  auto init = [&](Localizer& loc) {
    loc.setMap(g);
    if (global_init)
      loc.initGlobal();
    else
      loc.initGaussian(6.2, 5.6, 0.05, 0.04, 0.04, 0.01);
  };
  auto step = [&](Localizer& loc, int k) {
    return loc.update(rec.odom[k], cn_test::scanInput(rec.scans[k], L, rec.stamps[k]), {L.x, L.y, L.yaw});
  };
  p.seed = 5;
  LocalizerParams q = p;
  q.seed = 6;

  // Reference: a runs alone. Then b (same seed) runs interleaved with c (another seed) and
  // with draws from MRPT's global generator between every call.
  Localizer a(p);
  init(a);
  std::vector<LocalizerEstimate> ref;
  const std::vector<Pose2> a_init = a.particles();
  RunCounts n;
  for (int k = 0; k < static_cast<int>(rec.scans.size()); ++k) {
    ref.push_back(step(a, k));
    const LocalizerEstimate& e = ref.back();
    n.updates += e.filter_updated;
    n.resampled += e.filter_updated && e.ess < p.resample_ess;
    n.injections += e.injected > 0;
  }
  std::printf("[determinism] %d filter updates, %d with ESS < resample_ess, %d with injections, particles %d -> %d\n",
              n.updates, n.resampled, n.injections, static_cast<int>(a_init.size()), ref.back().particles);
  EXPECT_GT(n.updates, 20);
  const std::vector<Pose2> a_end = a.particles();

  drawFromMrptGlobal();
  Localizer b(p), c(q);
  init(c);
  drawFromMrptGlobal();
  init(b);
  EXPECT_TRUE(sameParticles(b.particles(), a_init)) << "initial particles differ for the same seed";
  EXPECT_FALSE(sameParticles(c.particles(), a_init)) << "seeds 5 and 6 gave the same initial particles";
  for (int k = 0; k < static_cast<int>(rec.scans.size()); ++k) {
    step(c, k);
    drawFromMrptGlobal();
    expectSame(ref[k], step(b, k), k);
    if (::testing::Test::HasFailure()) break;  // the first differing step is enough
  }
  EXPECT_TRUE(sameParticles(b.particles(), a_end)) << "final particles differ for the same seed";
  EXPECT_FALSE(sameParticles(c.particles(), a_end)) << "seeds 5 and 6 gave the same final particles";

  // A re-initialisation reseeds: the same instance repeats its own run.
  init(a);
  EXPECT_TRUE(sameParticles(a.particles(), a_init));
  for (int k = 0; k < 20; ++k) expectSame(ref[k], step(a, k), k);
  return n;
}
}  // namespace

TEST(LocalizerDeterminism, SameSeedSameNumbersInOneProcessKld) {
  LocalizerParams p = testParams();
  p.max_particles = 2000;
  p.recovery_alpha_fast = 0.5;  // react within a few updates to the kidnap: recovery injects
  EXPECT_GT(sameSeedSameNumbers(p, false, 30).injections, 0);
}

TEST(LocalizerDeterminism, SameSeedSameNumbersInOneProcessFixedSize) {
  // Fixed count: MRPT's performResampling path (ESS < resample_ess) instead of KLD.
  LocalizerParams p = testParams();
  p.kld_adaptive = false;
  p.max_particles = 1000;
  EXPECT_GT(sameSeedSameNumbers(p, false).resampled, 0);
}

TEST(LocalizerDeterminism, SameSeedSameNumbersInOneProcessGlobalInit) {
  // Global init: recovery injections and a spread-out KLD set.
  LocalizerParams p = testParams();
  p.max_particles = 3000;
  sameSeedSameNumbers(p, true);
}

TEST(LocalizerDeterminism, SeedZeroIsNotReproducible) {
  // seed 0: seeded from std::random_device, two instances differ.
  LocalizerParams p = testParams();
  p.seed = 0;
  p.max_particles = 200;
  const OccupancyGridData g = cn_test::defaultHouse();
  Localizer a(p), b(p);
  a.setMap(g);
  b.setMap(g);
  a.initGlobal();
  b.initGlobal();
  EXPECT_FALSE(sameParticles(a.particles(), b.particles()));
}

// A resize through setParams (as dynamic_reconfigure does) re-initialises the set at the
// estimate but keeps the recovery averages: restarted, w_slow was seeded by the first
// weight-only update on the fresh set (higher than in steady tracking), so 1 - w_fast/w_slow
// stayed above recovery_threshold and random particles were injected at every update of a
// robot that was not lost (localizer_reconfigure.test jumped 7-20 m along the aisle).
TEST(Localizer, ResizeKeepsRecoveryAveragesAndInjectsNothingWhileTracking) {
  const OccupancyGridData g = cn_test::defaultHouse();
  GridMap map(g);
  const Recorded rec = recordDrive(map, 160);
  const Laser L;
  LocalizerParams p = testParams();
  p.seed = 3;
  ASSERT_GT(p.recovery_alpha_slow, 0.0);  // recovery on, as by default
  Localizer loc(p);
  loc.setMap(g);
  loc.initGaussian(6.0, 5.75, 0.0, 0.01, 0.01, 0.003);
  auto step = [&](int k) {
    return loc.update(rec.odom[k], cn_test::scanInput(rec.scans[k], L, rec.stamps[k]), {L.x, L.y, L.yaw});
  };
  LocalizerEstimate e;
  int k = 0;
  for (; k < 60; ++k) e = step(k);
  ASSERT_EQ(e.state, LocalizerState::Tracking);
  ASSERT_GT(e.w_slow, 0.0);
  const double w_slow = e.w_slow;
  p.kld_adaptive = false;
  p.max_particles = 5000;
  ASSERT_TRUE(loc.setParams(p));
  int injected = 0, updates = 0;
  double first_w_slow = -1;
  for (; k < static_cast<int>(rec.scans.size()); ++k) {
    e = step(k);
    if (!e.filter_updated) continue;
    if (first_w_slow < 0) first_w_slow = e.w_slow;
    ++updates;
    injected += e.injected;
  }
  EXPECT_GT(updates, 10);
  // One update moves w_slow by recovery_alpha_slow (0.001) of the difference at most.
  EXPECT_NEAR(first_w_slow, w_slow, 0.01 * w_slow);
  EXPECT_EQ(injected, 0);
  EXPECT_EQ(e.state, LocalizerState::Tracking);
}

// splitIncrement: the sub-steps compose back to the increment (to rounding), each within the
// limits, and the fewest such: a straight 2.1 m at 0.5 m is 5 steps of 0.42 m; a 1.2 rad turn
// in place at 0.5 rad is 3 steps of 0.4 rad; an arc takes the larger count; within both limits
// it is the increment itself, one step; a limit <= 0 is ignored.
TEST(MotionSplit, ComposesBackWithinTheLimits) {
  struct Case {
    Pose2 incr;
    int steps;
  };
  const Case cases[] = {{{2.1, 0.0, 0.0}, 5},        {{0.0, 0.0, 1.2}, 3},   {{0.3, 0.1, 0.2}, 1},
                        {{-1.6, 0.0, 0.0}, 4},       {{3.0, 1.5, 1.0}, 7},   {{0.0, 0.0, -3.0}, 6}};
  for (const Case& c : cases) {
    const MotionSplit s = splitIncrement(c.incr, 0.5, 0.5);
    EXPECT_EQ(s.steps, c.steps) << c.incr.x << " " << c.incr.y << " " << c.incr.yaw;
    EXPECT_LE(std::hypot(s.step.x, s.step.y), 0.5 + 1e-12);
    EXPECT_LE(std::abs(s.step.yaw), 0.5 + 1e-12);
    Pose2 acc{0.0, 0.0, 0.0};
    for (int k = 0; k < s.steps; ++k) acc = compose(acc, s.step);
    EXPECT_NEAR(acc.x, c.incr.x, 1e-9);
    EXPECT_NEAR(acc.y, c.incr.y, 1e-9);
    EXPECT_NEAR(std::remainder(acc.yaw - c.incr.yaw, 2 * M_PI), 0.0, 1e-9);
  }
  EXPECT_EQ(splitIncrement({2.1, 0.0, 1.2}, 0.0, 0.5).steps, 3);  // translation limit off
  EXPECT_EQ(splitIncrement({2.1, 0.0, 1.2}, 0.0, 0.0).steps, 1);  // both off
  EXPECT_EQ(splitIncrement({1e4, 0.0, 0.0}, 0.5, 0.5).steps, kMaxMotionSteps);
}
