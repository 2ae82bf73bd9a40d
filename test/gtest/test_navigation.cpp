// Navigation core: fusion + pure pursuit + route + safety, in a kinematic loop whose
// sensors are exact (or deliberately broken), so the right behaviour is known.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "composite_nav/angles.h"
#include "composite_nav/navigation.h"

using namespace composite_nav;

namespace {
constexpr double kDeg = M_PI / 180.0;

struct Robot {
  double x = 0, y = 0, yaw = 0;
  void move(double v, double w, double dt) {
    x += v * std::cos(yaw) * dt;
    y += v * std::sin(yaw) * dt;
    yaw = wrapAngle(yaw + w * dt);
  }
};

RouteLeg aisle(double length = 20.0, NavLine line = NavLine::Left) {
  RouteLeg l;
  l.x0 = 0;
  l.y0 = 0;
  l.x1 = length;
  l.y1 = 0;
  l.width = 1.2;
  l.line = line;
  return l;
}

// The aisle back along y = 3 (x 8 -> 0) on its right line, after aisle(8) and a transit.
RouteLeg returnAisle(double width) {
  RouteLeg l = aisle(8, NavLine::Right);
  l.x0 = 8;
  l.y0 = 3.0;
  l.x1 = 0;
  l.y1 = 3.0;
  l.width = width;
  return l;
}

RouteLeg transit(double x0, double y0, double x1, double y1) {
  RouteLeg l;
  l.kind = RouteLeg::Kind::Transit;
  l.x0 = x0;
  l.y0 = y0;
  l.x1 = x1;
  l.y1 = y1;
  return l;
}

// The exact vision of aisle `seen` (both navigation lines) from the robot's true pose.
VisionInput exactVision(const Robot& r, const RouteLeg& seen, const NavigationParams& p, double t,
                        double reliability = 0.9) {
  VisionInput v;
  v.valid = true;
  v.stamp = t;
  for (int k = 0; k < 2; ++k) {
    RouteLeg lk = seen;
    lk.line = static_cast<NavLine>(k);
    const LaserYawResult y = laserYaw(r.x, r.y, r.yaw, legPath(lk, p.nav_fraction), p.lookahead);
    v.yaw[k] = y.yaw;
    v.lateral[k] = y.cross_track;
  }
  v.reliability = v.reliability_paper = reliability;
  return v;
}

// An isotropic pose covariance whose improved laser reliability (default bounds: cross-track
// std 0.02 -> R = 1, 0.15 -> R = 0; match score unknown) is `reliability`.
void setCovarianceFor(double reliability, LaserInput* l) {
  const NavigationParams p;
  const double sd = p.laser_ct_std_max - reliability * (p.laser_ct_std_max - p.laser_ct_std_min);
  l->cov_xx = l->cov_yy = sd * sd;
  l->cov_xy = 0.0;
}

// A laser pose (x, y, yaw) at time t whose improved reliability is `reliability`.
LaserInput laserAt(double x, double y, double yaw, double t, double reliability = 0.9) {
  LaserInput l;
  l.valid = true;
  l.stamp = t;
  l.x = x;
  l.y = y;
  l.yaw = yaw;
  setCovarianceFor(reliability, &l);
  return l;
}

// Exact sensors for the robot's true pose.
void feed(Navigator& nav, const Robot& r, double t, bool vision_ok = true, bool laser_ok = true) {
  const RouteLeg& leg = nav.route()[std::min<size_t>(nav.leg(), nav.route().size() - 1)];
  if (vision_ok) nav.setVision(exactVision(r, leg, nav.params(), t));
  if (laser_ok) nav.setLaser(laserAt(r.x, r.y, r.yaw, t));
}
}  // namespace

TEST(Navigation, LegPathIsTheNavigationLine) {
  const PathSegment l = legPath(aisle(10, NavLine::Left), 1.0 / 3.0);
  EXPECT_NEAR(l.y0, 0.2, 1e-12);
  const PathSegment r = legPath(aisle(10, NavLine::Right), 1.0 / 3.0);
  EXPECT_NEAR(r.y1, -0.2, 1e-12);
}

class Convergence : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(Convergence, ReachesTheLineWithoutOscillation) {
  const auto [y0, yaw0_deg] = GetParam();
  NavigationParams p;
  Navigator nav(p, {aisle(30)});
  Robot r;
  r.y = 0.2 + y0;
  r.yaw = yaw0_deg * kDeg;
  const double dt = 0.05;
  double max_v = 0, max_w = 0, max_dv = 0, max_dw = 0, pv = 0, pw = 0;
  double overshoot = 0;
  const double e0 = r.y - 0.2;
  int sign_changes = 0;
  double prev_e = e0;
  for (int i = 0; i < 600 && !nav.done(); ++i) {
    const double t = i * dt;
    feed(nav, r, t);
    nav.setYawRate(pw);
    const NavOutput o = nav.step(t, dt);
    max_v = std::max(max_v, std::abs(o.v));
    max_w = std::max(max_w, std::abs(o.w));
    max_dv = std::max(max_dv, std::abs(o.v - pv) / dt);
    max_dw = std::max(max_dw, std::abs(o.w - pw) / dt);
    pv = o.v;
    pw = o.w;
    r.move(o.v, o.w, dt);
    const double e = r.y - 0.2;
    if (e * e0 < 0) overshoot = std::max(overshoot, std::abs(e));
    if (e * prev_e < 0 && std::abs(e) > 0.005) ++sign_changes;
    prev_e = e;
  }
  EXPECT_LT(std::abs(r.y - 0.2), 0.01) << "final lateral error";
  EXPECT_LT(std::abs(wrapAngle(r.yaw)), 1.0 * kDeg);
  // From a pure offset (pure pursuit, zeta ~ 0.7: ~4 % in theory) the overshoot stays
  // within 15 % of the offset or 2 cm. A start already heading towards the line carries
  // lateral speed (up to v sin 15 deg = 0.1 m/s) that the limited turn rate cannot cancel
  // at once; its bound is 5 cm. No ringing in either case.
  const double bound = yaw0_deg == 0.0 ? std::max(0.02, 0.15 * std::abs(e0)) : 0.05;
  EXPECT_LE(overshoot, bound);
  EXPECT_LE(sign_changes, 1);
  EXPECT_LE(max_v, p.max_vel_x + 1e-9);
  EXPECT_LE(max_w, p.max_vel_theta + 1e-9);
  EXPECT_LE(max_dv, p.acc_lim_x + 1e-6);
  EXPECT_LE(max_dw, p.acc_lim_theta + 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Offsets, Convergence,
                         ::testing::Combine(::testing::Values(-0.3, -0.1, 0.0, 0.15, 0.3),
                                            ::testing::Values(-15.0, 0.0, 10.0)));

TEST(Navigation, StopsWhenBothSourcesGoAndResumes) {
  NavigationParams p;
  Navigator nav(p, {aisle(40)});
  Robot r;
  r.y = 0.2;
  const double dt = 0.05;
  double t = 0;
  for (int i = 0; i < 100; ++i, t += dt) {
    feed(nav, r, t);
    const NavOutput o = nav.step(t, dt);
    r.move(o.v, o.w, dt);
  }
  NavOutput o = nav.step(t, dt);
  EXPECT_NEAR(o.v, p.max_vel_x, 0.05);
  // Both sensors cut: after the stale timeout the command ramps down at acc_lim_x.
  double prev_v = o.v;
  bool stopped = false;
  for (int i = 0; i < 60; ++i, t += dt) {
    o = nav.step(t, dt);
    EXPECT_LE(prev_v - o.v, p.acc_lim_x * dt + 1e-9);
    prev_v = o.v;
    r.move(o.v, o.w, dt);
    if (o.v == 0.0) stopped = true;
  }
  EXPECT_TRUE(stopped);
  EXPECT_EQ(o.phase, NavPhase::Stopping);
  EXPECT_NE(o.reason.find("no usable source"), std::string::npos) << o.reason;
  // The laser returns alone: the robot continues on it.
  for (int i = 0; i < 40; ++i, t += dt) {
    feed(nav, r, t, false, true);
    o = nav.step(t, dt);
    r.move(o.v, o.w, dt);
  }
  EXPECT_EQ(o.phase, NavPhase::Following);
  EXPECT_GT(o.v, 0.3);
  EXPECT_FALSE(o.vision_fresh);
  EXPECT_EQ(o.dominant, Source::Laser);
}

TEST(Navigation, GatingRejectsAnOutlierWhenTheOtherSourceAgrees) {
  NavigationParams p;
  Navigator nav(p, {aisle(40)});
  Robot r;
  r.y = 0.2;
  const double dt = 0.05;
  double t = 0;
  for (int i = 0; i < 40; ++i, t += dt) {
    feed(nav, r, t);
    nav.step(t, dt);
  }
  // Vision suddenly claims 25 deg (glare line): gated, fused stays near the truth.
  feed(nav, r, t);
  VisionInput bad;
  bad.valid = true;
  bad.stamp = t;
  bad.yaw = {{25 * kDeg, 25 * kDeg}};
  bad.reliability = bad.reliability_paper = 0.9;
  nav.setVision(bad);
  NavOutput o = nav.step(t, dt);
  EXPECT_TRUE(o.vision_gated);
  EXPECT_LT(std::abs(o.yaw_fused), 1 * kDeg);
  // Without gating (the paper's variant) the same outlier pulls the fused yaw by half.
  NavigationParams paper = p;
  paper.gating = false;
  paper.smoothing_tau = 0;
  paper.reliability_model = VisionReliabilityModel::Paper;
  nav.setParams(paper);
  o = nav.step(t + dt, dt);
  EXPECT_FALSE(o.vision_gated);
  EXPECT_NEAR(o.yaw_fused, 12.5 * kDeg, 0.5 * kDeg);
}

TEST(Navigation, VisionLateralVarianceFromTheWidthByConstruction) {
  NavigationParams p;  // vision_lateral_std 5 mm, nav_fraction 1/3
  const double s0 = p.vision_lateral_std * p.vision_lateral_std;
  EXPECT_DOUBLE_EQ(visionLateralVariance(1.2, 1.2, p), s0);
  // 6 cm too wide: one edge 6 cm off moves the line by 2/3 of it at most, 4 cm.
  EXPECT_NEAR(visionLateralVariance(1.26, 1.2, p), s0 + 0.04 * 0.04, 1e-12);
  EXPECT_NEAR(visionLateralVariance(1.14, 1.2, p), s0 + 0.04 * 0.04, 1e-12);
  p.nav_fraction = 0.25;  // the larger share is 3/4
  EXPECT_NEAR(visionLateralVariance(1.28, 1.2, p), s0 + 0.06 * 0.06, 1e-12);
  // No width measured, no leg width, or the check off: the constant.
  EXPECT_DOUBLE_EQ(visionLateralVariance(NAN, 1.2, p), s0);
  EXPECT_DOUBLE_EQ(visionLateralVariance(1.3, 0.0, p), s0);
  p.vision_width_check = false;
  EXPECT_DOUBLE_EQ(visionLateralVariance(1.3, 1.2, p), s0);
}

// A wrong edge pick that the pairwise gate cannot see (a glare stripe 6 cm inside the right
// cage base: the line reads 2 cm off, its yaw a little): with the width check the laser,
// which is right, carries the fused offset; without it the vision's fixed 16:1 precision
// keeps the fused offset on the wrong line. Both sources keep their reliability.
TEST(Navigation, AWrongEdgePickShownByTheWidthHandsTheLineToTheLaser) {
  for (bool check : {true, false}) {
    NavigationParams p;
    p.vision_width_check = check;
    const RouteLeg leg = aisle(40);
    Navigator nav(p, {leg});
    Robot r;
    r.y = legPath(leg, p.nav_fraction).y0;  // on the left navigation line
    const double dt = 0.05;
    double t = 0;
    double fused = 0;
    int n = 0;
    for (int i = 0; i < 60; ++i, t += dt) {
      VisionInput v = exactVision(r, leg, p, t);
      v.aisle_width = leg.width;
      if (i >= 20) {
        // the right edge 6 cm inside: width 6 cm short, the left line (1 - f) e + f e' ...
        // with f = 1/3 the left line moves by 1/3 of the right edge's error, the right
        // line by 2/3 of it; both read to the left of the truth.
        v.aisle_width = leg.width - 0.06;
        v.lateral[0] -= 0.02;
        v.lateral[1] -= 0.04;
      }
      nav.setVision(v);
      nav.setLaser(laserAt(r.x, r.y, r.yaw, t, 1.0));  // cross-track std 2 cm, the floor
      const NavOutput o = nav.step(t, dt);
      EXPECT_FALSE(o.vision_gated) << i;
      if (i >= 30) {
        fused += o.lateral_fused;
        ++n;
      }
    }
    // The truth is 0; the wrong pick says -0.02 m (lateral of the left line). With the check
    // the vision's variance is 5^2 + 40^2 mm^2 against the laser's 20^2: the laser's share
    // is 0.8. Without it 5^2 against 20^2: the vision's share is 0.94.
    if (check)
      EXPECT_LT(std::abs(fused / n), 0.3 * 0.02) << "the laser carries the line";
    else
      EXPECT_GT(std::abs(fused / n), 0.75 * 0.02) << "without the check the wrong line wins";
  }
}

// One source left (the laser lost, as in a waterlogged aisle): a wrong edge pick on every
// other frame has no second source to disagree with, so only the history (the odometry-
// predicted state) can reject it. A change that persists beyond gate_max_coast is accepted.
TEST(Navigation, HistoryGateRejectsASingleSourceSpikeButNotAPersistentChange) {
  auto run = [](FusionMode mode, int spike_every, int steps, double* max_fused, int* gated, double* last) {
    NavigationParams p;
    p.mode = mode;
    Navigator nav(p, {aisle(40)});
    Robot r;
    r.y = 0.2;  // on the left navigation line, facing along it: the true yaw is 0
    const double dt = 0.05;
    double t = 0;
    for (int i = 0; i < 40; ++i, t += dt) {
      feed(nav, r, t, true, false);
      nav.step(t, dt);
    }
    *max_fused = 0;
    *gated = 0;
    for (int i = 0; i < steps; ++i, t += dt) {
      VisionInput v = exactVision(r, nav.route()[0], p, t);
      if (i % spike_every == 0) {
        v.yaw = {{0.3, 0.3}};
        v.reliability = 0.55;
      }
      nav.setVision(v);
      const NavOutput o = nav.step(t, dt);
      *max_fused = std::max(*max_fused, std::abs(o.yaw_fused));
      *gated += o.vision_gated ? 1 : 0;
      *last = o.yaw_fused;
    }
  };
  double mx, last;
  int gated;
  run(FusionMode::Fusion, 2, 20, &mx, &gated, &last);  // 0.3 rad on every other frame
  EXPECT_LT(mx, 0.02);
  EXPECT_EQ(gated, 10);
  run(FusionMode::Fusion, 1, 20, &mx, &gated, &last);  // 0.3 rad for 1 s: accepted after 0.3 s
  EXPECT_GT(last, 0.25);
  EXPECT_GE(gated, 5);
  EXPECT_LE(gated, 7);
  run(FusionMode::VisionOnly, 2, 20, &mx, &gated, &last);  // the baseline steers by its sensor alone
  EXPECT_GT(mx, 0.05);
  EXPECT_EQ(gated, 0);
}

TEST(Navigation, LaserPoseInsideACageRowIsNotUsed) {
  // The filter jumps 2.7 m sideways (the neighbouring aisle of the same width): that pose
  // lies outside this aisle, so the laser must not steer. Fusion continues on the vision;
  // laser_only stops; a pose back in the aisle is used again.
  for (FusionMode mode : {FusionMode::Fusion, FusionMode::LaserOnly}) {
    NavigationParams p;
    p.mode = mode;
    Navigator nav(p, {aisle(40)});
    Robot r;
    r.y = 0.2;  // on the left line (width 1.2, nav_fraction 1/3)
    const double dt = 0.05;
    double t = 0;
    NavOutput o;
    for (int i = 0; i < 40; ++i, t += dt) {
      feed(nav, r, t);
      o = nav.step(t, dt);
      r.move(o.v, o.w, dt);
    }
    EXPECT_FALSE(o.laser_outside_aisle);
    for (int i = 0; i < 60; ++i, t += dt) {
      feed(nav, r, t);
      LaserInput jumped;
      jumped.valid = true;
      jumped.stamp = t;
      jumped.x = r.x;
      jumped.y = r.y - 2.7;
      jumped.yaw = r.yaw;
      setCovarianceFor(0.9, &jumped);
      nav.setLaser(jumped);
      o = nav.step(t, dt);
      r.move(o.v, o.w, dt);
      ASSERT_TRUE(o.laser_outside_aisle);
      EXPECT_FALSE(o.laser_fresh);
      EXPECT_EQ(o.weight_laser, 0.0);
    }
    // The robot itself never left its line (the jumped pose would have turned it hard).
    EXPECT_NEAR(r.y, 0.2, 0.02);
    if (mode == FusionMode::Fusion) {
      EXPECT_EQ(o.phase, NavPhase::Following);
      EXPECT_EQ(o.dominant, Source::Vision);
    } else {
      EXPECT_EQ(o.v, 0.0);
      EXPECT_EQ(o.phase, NavPhase::Stopping);
    }
    // Just inside the aisle (0.55 m from its centre line) counts as inside.
    LaserInput edge;
    edge.valid = true;
    edge.stamp = t;
    edge.x = r.x;
    edge.y = 0.55;
    edge.yaw = r.yaw;
    setCovarianceFor(0.9, &edge);
    nav.setLaser(edge);
    o = nav.step(t, dt);
    EXPECT_FALSE(o.laser_outside_aisle);
    // (In fusion mode the gate may still reject it against the vision; alone it is used.)
    if (mode == FusionMode::LaserOnly) EXPECT_TRUE(o.laser_fresh);
  }
}

TEST(Navigation, VisionOnlyStartsWhenTheLaserPutsItJustBeforeTheLeg) {
  // The first laser pose lands 1 cm behind the leg start (filter noise): a vision_only
  // robot standing there must still start on its vision.
  NavigationParams p;
  p.mode = FusionMode::VisionOnly;
  Navigator nav(p, {aisle(40)});
  Robot r;
  r.y = 0.2;
  const double dt = 0.05;
  double t = 0;
  NavOutput o;
  for (int i = 0; i < 40; ++i, t += dt) {
    feed(nav, r, t, true, false);
    nav.setLaser(laserAt(r.x - 0.01, r.y, r.yaw, t));
    o = nav.step(t, dt);
    r.move(o.v, o.w, dt);
  }
  EXPECT_EQ(o.phase, NavPhase::Following) << o.reason;
  EXPECT_GT(r.x, 0.3);
}

TEST(Navigation, VisionFinishesTheAisleWhenTheLaserIsUnusableInTheEndZone) {
  // The laser pose has jumped to the neighbouring aisle (outside this one) from the start:
  // fusion drives on the vision; in the aisle-end zone it used to switch to the laser
  // alone and stop a metre before the end (mixed_house, aisle 2).
  NavigationParams p;
  Navigator nav(p, {aisle(6)});
  Robot r;
  r.y = 0.2;
  const double dt = 0.05;
  double t = 0;
  NavOutput o;
  bool in_end_zone = false;
  for (int i = 0; i < 600 && !nav.done(); ++i, t += dt) {
    feed(nav, r, t, true, false);
    nav.setLaser(laserAt(r.x, r.y - 2.7, r.yaw, t));
    o = nav.step(t, dt);
    if (o.along > 6 - p.aisle_end_zone + 0.1 && !nav.done()) {
      in_end_zone = true;
      EXPECT_EQ(o.phase, NavPhase::Following) << o.reason;
      EXPECT_EQ(o.dominant, Source::Vision);
    }
    r.move(o.v, o.w, dt);
  }
  EXPECT_TRUE(in_end_zone);
  EXPECT_TRUE(nav.done());
  EXPECT_NEAR(r.y, 0.2, 0.02);
}

// A transit that ends at the start of the next aisle's line and points along it: the
// camera looks down that aisle, its vision steers (the laser, 0.25 m off here, would bring
// the robot into the aisle off its line). In laser_only the laser alone drives.
struct ApproachCase {
  FusionMode mode;
  bool vision_expected;
};
class Approach : public ::testing::TestWithParam<ApproachCase> {};

TEST_P(Approach, VisionOfTheNextAisleOnAStraightTransitIntoIt) {
  NavigationParams p;
  p.mode = GetParam().mode;
  p.precision_weighting = false;  // shares by reliability alone: 0.9 / 0.9
  // The transit ends at the start of aisle(20)'s left line (y = 0.6 - 0.4).
  Navigator nav(p, {transit(-4, 0.2, 0, 0.2), aisle(20)});
  Robot r;
  r.x = -4;
  r.y = 0.2;
  const double dt = 0.05;
  int transit_steps = 0, approach_steps = 0, vision_steps = 0;
  double y_at_aisle = NAN;
  for (int i = 0; i < 400 && !nav.done(); ++i) {
    const double t = i * dt;
    // The vision sees the aisle (exact, for aisle(20)); the laser is 0.25 m off: it says
    // the robot is 0.25 m further right than it is.
    nav.setVision(exactVision(r, aisle(20), p, t));
    nav.setLaser(laserAt(r.x, r.y - 0.25, r.yaw, t));
    const int leg = nav.leg();
    const NavOutput o = nav.step(t, dt);
    if (leg == 0 && o.leg == 0) {  // not the step that finishes the transit
      ++transit_steps;
      approach_steps += o.approach;
      vision_steps += o.weight_vision > 0;
    } else if (leg == 1 && std::isnan(y_at_aisle)) {
      y_at_aisle = r.y;
    }
    r.move(o.v, o.w, dt);
  }
  EXPECT_GT(transit_steps, 100);
  EXPECT_EQ(approach_steps, transit_steps);
  EXPECT_EQ(vision_steps, GetParam().vision_expected ? transit_steps : 0);
  ASSERT_FALSE(std::isnan(y_at_aisle));
  // The laser alone pulls the robot 0.25 m towards +y on the 4 m transit (to 0.45); the
  // vision alone keeps it on its line; fusion with equal shares ends in between.
  if (GetParam().mode == FusionMode::LaserOnly) {
    EXPECT_GT(y_at_aisle, 0.2 + 0.18);
  } else if (GetParam().mode == FusionMode::VisionOnly) {
    EXPECT_NEAR(y_at_aisle, 0.2, 0.02);
  } else {
    EXPECT_GT(y_at_aisle, 0.2 + 0.05);
    EXPECT_LT(y_at_aisle, 0.2 + 0.18);
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, Approach,
                         ::testing::Values(ApproachCase{FusionMode::Fusion, true},
                                           ApproachCase{FusionMode::VisionOnly, true},
                                           ApproachCase{FusionMode::LaserOnly, false}));

// Right after the corner onto the approach the camera still faces the cross aisle; what it
// takes for aisle edges there (valid, but nonsense) must not steer: the approach vision
// waits until the robot faces along the aisle.
TEST(Navigation, ApproachVisionWaitsUntilTheRobotFacesTheAisle) {
  NavigationParams p;
  Navigator nav(p, {transit(-3, -3, -3, 0.2), transit(-3, 0.2, 0, 0.2), aisle(20)});
  Robot r;
  r.x = -3;
  r.y = -3;
  r.yaw = M_PI / 2;
  const double dt = 0.05;
  int facing_away = 0, used_facing_away = 0, turning = 0, used_facing = 0;
  double y_at_aisle = NAN;
  for (int i = 0; i < 1200 && !nav.done(); ++i) {
    const double t = i * dt;
    feed(nav, r, t, false, true);
    VisionInput v = exactVision(r, aisle(20), p, t);
    if (std::abs(r.yaw) > 0.5) {
      v.yaw = {{-0.19, -0.19}};  // the cross aisle's clutter, seen as an aisle
      v.lateral = {{0, 0}};
      v.reliability = v.reliability_paper = 0.4;
    }
    nav.setVision(v);
    const int leg = nav.leg();
    const NavOutput o = nav.step(t, dt);
    if (leg == 1 && o.leg == 1) {
      turning += o.phase == NavPhase::Turning;
      if (std::abs(r.yaw) > 25 * kDeg) {
        ++facing_away;
        used_facing_away += o.weight_vision > 0;
      } else {
        used_facing += o.weight_vision > 0;
      }
    }
    if (leg == 2 && std::isnan(y_at_aisle)) y_at_aisle = r.y;
    r.move(o.v, o.w, dt);
  }
  EXPECT_GT(turning, 10);
  EXPECT_GT(facing_away, 10);
  EXPECT_EQ(used_facing_away, 0);
  EXPECT_GT(used_facing, 10);
  EXPECT_NEAR(y_at_aisle, 0.2, 0.05);
}

// A transit that does not lead along the next aisle (it joins it at a right angle) never
// uses the vision, also in its last look-ahead.
TEST(Navigation, NoApproachVisionOnATransitAtAnAngle) {
  NavigationParams p;
  Navigator nav(p, {transit(0, -4, 0, 0.2), aisle(20)});
  Robot r;
  r.y = -4;
  r.yaw = M_PI / 2;
  const double dt = 0.05;
  int approach_steps = 0, vision_steps = 0, transit_steps = 0;
  for (int i = 0; i < 400 && nav.leg() == 0; ++i) {
    const double t = i * dt;
    feed(nav, r, t);
    const NavOutput o = nav.step(t, dt);
    ++transit_steps;
    approach_steps += o.approach;
    vision_steps += o.weight_vision > 0;
    r.move(o.v, o.w, dt);
  }
  EXPECT_GT(transit_steps, 50);
  EXPECT_EQ(approach_steps, 0);
  EXPECT_EQ(vision_steps, 0);
}

// A right-angle corner from a transit into an aisle: the turn in place goes on until the
// heading error is below turn_in_place_exit_yaw, so the robot enters the aisle on its line.
// (Leaving the turn at turn_in_place_yaw, 0.8 rad, pure pursuit drove the rest of the
// corner as an arc of radius lookahead / (2 sin yaw) = 1.1 m and overshot the line by
// ~0.2 m.)
TEST(Navigation, TurnInPlaceEndsNearTheNewHeadingSoTheCornerDoesNotOvershoot) {
  NavigationParams p;
  p.mode = FusionMode::LaserOnly;
  Navigator nav(p, {transit(0, -4, 0, 0.2), aisle(20)});
  Robot r;
  r.y = -4;
  r.yaw = M_PI / 2;
  const double dt = 0.05;
  double max_y = -1e9, min_turn_exit = 1e9;
  bool was_turning = false;
  for (int i = 0; i < 1200 && !nav.done(); ++i) {
    const double t = i * dt;
    feed(nav, r, t);
    const NavOutput o = nav.step(t, dt);
    if (nav.leg() == 1) {
      if (was_turning && o.phase != NavPhase::Turning) min_turn_exit = std::min(min_turn_exit, std::abs(o.yaw_fused));
      was_turning = o.phase == NavPhase::Turning;
      if (r.x < 5) max_y = std::max(max_y, r.y);
    }
    r.move(o.v, o.w, dt);
  }
  ASSERT_LT(min_turn_exit, 1e9) << "never turned in place";
  EXPECT_LE(min_turn_exit, p.turn_in_place_exit_yaw + 0.02);
  // The line is y = 0.2; the corner itself overshoots by the stopping distance after the
  // goal tolerance (v^2 / 2a - 0.15 = 0.01 m) and the turn's own drift.
  EXPECT_LT(max_y, 0.2 + 0.08);
}

// The laser is lost (reliability 0) and its pose runs 2 m ahead of the robot: the progress
// along the aisle must not come from it, or the robot declares the aisle done 2 m short.
TEST(Navigation, ProgressIsNotTakenFromAnUnusableLaser) {
  for (const FusionMode mode : {FusionMode::Fusion, FusionMode::VisionOnly}) {
    NavigationParams p;
    p.mode = mode;
    Navigator nav(p, {aisle(8)});
    Robot r;
    r.y = 0.2;
    const double dt = 0.05;
    int i = 0;
    for (; i < 1000 && !nav.done(); ++i) {
      const double t = i * dt;
      feed(nav, r, t, true, false);
      nav.setLaser(laserAt(r.x + 2.0, r.y, r.yaw, t, 0.0));
      const NavOutput o = nav.step(t, dt);
      r.move(o.v, o.w, dt);
    }
    ASSERT_TRUE(nav.done()) << "mode " << static_cast<int>(mode);
    // Dead reckoning by the commanded speed on an exact robot: within the goal tolerance.
    EXPECT_NEAR(r.x, 8.0 - p.goal_tolerance, 0.05) << "mode " << static_cast<int>(mode);
  }
}

// A row of evenly spaced posts fits the scan as well one post pair further on: the laser pose
// jumps 4.5 m back along the aisle with its covariance as tight as before, while the wheels
// say the robot moved on. The progress gate keeps the dead-reckoned progress (the robot
// stops at the aisle's end); with the gate off the progress jumps back and the robot drives
// on 4.5 m past the end. A jump within the gate (a pose correction of 5 cm) is taken.
TEST(Navigation, ProgressGateIgnoresALaserJumpOnePostPairAlong) {
  for (const double gate : {4.0, 0.0}) {
    NavigationParams p;
    p.progress_gate_sigmas = gate;
    Navigator nav(p, {aisle(12)});
    Robot r;
    r.y = 0.2;
    const double dt = 0.05;
    double max_err = 0, err_at_5cm = NAN;
    int gated = 0;
    for (int i = 0; i < 2000 && !nav.done(); ++i) {
      const double t = i * dt;
      feed(nav, r, t, true, false);
      const double shift = t > 12.0 ? -4.5 : (t > 6.0 ? 0.05 : 0.0);
      nav.setLaser(laserAt(r.x + shift, r.y, r.yaw, t));
      const NavOutput o = nav.step(t, dt);
      if (o.leg != 0) break;
      gated += o.progress_gated;
      if (t > 12.0) max_err = std::max(max_err, std::abs(o.along - r.x));
      if (t > 10.0 && std::isnan(err_at_5cm)) err_at_5cm = o.along - r.x;
      r.move(o.v, o.w, dt);
    }
    if (gate > 0) {
      EXPECT_TRUE(nav.done());
      EXPECT_LT(max_err, 0.1);
      EXPECT_GT(gated, 10);
      EXPECT_NEAR(r.x, 12.0 - p.goal_tolerance, 0.1);
      // The 5 cm correction before the jump was taken.
      EXPECT_NEAR(err_at_5cm, 0.05, 0.01);
    } else {
      EXPECT_GT(max_err, 4.0);
      EXPECT_EQ(gated, 0);
      EXPECT_GT(r.x, 12.0 + 4.0);
    }
  }
}

// In the aisle-end zone the vision ends by design; with the laser unusable as well the
// robot drives the rest of the zone straight on odometry (half speed) and finishes the
// aisle. Before the zone, or with end_zone_dead_reckoning off, it stops.
TEST(Navigation, BothSourcesGoneInTheAisleEndZoneDrivesToTheEndOnOdometry) {
  for (const bool dead_reckoning : {true, false}) {
    for (const double cut_at : {8.0 - 0.6, 8.0 - 2.0}) {
      NavigationParams p;
      p.end_zone_dead_reckoning = dead_reckoning;
      Navigator nav(p, {aisle(8)});
      Robot r;
      r.y = 0.2;
      const double dt = 0.05;
      NavOutput o;
      bool blind = false;
      double max_blind_v = 0;
      for (int i = 0; i < 1000 && !nav.done(); ++i) {
        const double t = i * dt;
        if (r.x < cut_at) {
          feed(nav, r, t);
        } else {
          blind = true;
        }
        o = nav.step(t, dt);
        if (blind && t > 0) max_blind_v = std::max(max_blind_v, o.v);
        r.move(o.v, o.w, dt);
      }
      const std::string what = std::string(dead_reckoning ? "on" : "off") + ", cut at " + std::to_string(cut_at);
      ASSERT_TRUE(blind) << what;
      if (dead_reckoning && cut_at > 8.0 - p.aisle_end_zone) {
        EXPECT_TRUE(nav.done()) << what;
        EXPECT_NEAR(r.x, 8.0 - p.goal_tolerance, 0.05) << what;
        EXPECT_NEAR(r.y, 0.2, 0.01) << what;  // straight on
        EXPECT_LE(max_blind_v, p.max_vel_x + 1e-9) << what;
      } else {
        EXPECT_FALSE(nav.done()) << what;
        EXPECT_EQ(o.phase, NavPhase::Stopping) << what;
        EXPECT_EQ(o.v, 0.0) << what;
        EXPECT_LT(r.x, 8.0 - p.goal_tolerance) << what;
      }
    }
  }
}

// vision_only in a wide aisle: the far edge leaves the camera's view before the aisle-end
// zone. A vision lost within vision_end_range of the end, while the laser still measures the
// progress, is the aisle end coming into view: the robot drives the rest straight at half
// speed and finishes where the laser says the end is. Lost further back, or with the laser
// gone as well before the end zone, or with dead reckoning off, it stops.
TEST(Navigation, VisionLostNearTheEndWithTheLaserMeasuringProgressFinishesTheAisle) {
  struct Case {
    double cut_from_end;
    bool laser;
    bool dead_reckoning;
    bool finishes;
  };
  NavigationParams base;
  base.mode = FusionMode::VisionOnly;
  ASSERT_GT(base.vision_end_range, base.aisle_end_zone + 0.5);
  const double inside = 0.5 * (base.aisle_end_zone + base.vision_end_range);
  const Case cases[] = {{inside, true, true, true},
                        {base.vision_end_range + 0.5, true, true, false},
                        {inside, false, true, false},
                        {inside, true, false, false}};
  for (const Case& c : cases) {
    NavigationParams p = base;
    p.end_zone_dead_reckoning = c.dead_reckoning;
    Navigator nav(p, {aisle(8)});
    Robot r;
    r.y = 0.2;
    const double dt = 0.05;
    NavOutput o;
    bool blind = false;
    double max_blind_v = 0;
    for (int i = 0; i < 1000 && !nav.done(); ++i) {
      const double t = i * dt;
      const bool vision = r.x < 8.0 - c.cut_from_end;
      blind = blind || !vision;
      feed(nav, r, t, vision, vision || c.laser);
      o = nav.step(t, dt);
      // blind before the end zone (where the laser steers): half speed once the last vision
      // has gone stale (stale_timeout) and the command has ramped down
      if (r.x > 8.0 - c.cut_from_end + 0.5 && r.x < 8.0 - p.aisle_end_zone) max_blind_v = std::max(max_blind_v, o.v);
      r.move(o.v, o.w, dt);
    }
    const std::string what = "cut " + std::to_string(c.cut_from_end) + " m from the end, laser " +
                             (c.laser ? "on" : "off") + ", dead reckoning " + (c.dead_reckoning ? "on" : "off");
    ASSERT_TRUE(blind) << what;
    if (c.finishes) {
      EXPECT_TRUE(nav.done()) << what;
      EXPECT_NEAR(r.x, 8.0 - p.goal_tolerance, 0.05) << what;
      EXPECT_NEAR(r.y, 0.2, 0.01) << what;  // straight on
      EXPECT_GT(max_blind_v, 0.0) << what;
      EXPECT_LE(max_blind_v, 0.5 * p.max_vel_x + 1e-9) << what;
    } else {
      EXPECT_FALSE(nav.done()) << what;
      EXPECT_EQ(o.phase, NavPhase::Stopping) << what;
      EXPECT_EQ(o.v, 0.0) << what;
      EXPECT_LT(r.x, 8.0 - p.goal_tolerance) << what;
    }
  }
}

TEST(Navigation, DwellsAtMonitoringPointsAndFollowsTheRoute) {
  NavigationParams p;
  RouteLeg a1 = aisle(8);
  a1.stops = {{4.0, 2.0}};
  Navigator nav(p, {a1, transit(8, 0.2, 8, 3.2), returnAisle(1.2)});
  Robot r;
  r.y = 0.2;
  const double dt = 0.05;
  double dwell = 0;
  bool vision_on_transit = false;
  int turning = 0;
  for (int i = 0; i < 3000 && !nav.done(); ++i) {
    const double t = i * dt;
    feed(nav, r, t);
    const int leg = nav.leg();
    const NavOutput o = nav.step(t, dt);
    if (o.phase == NavPhase::Dwelling) {
      dwell += dt;
      // A stop is a stop, and not a lost source: the fusion goes on while the robot stands.
      EXPECT_TRUE(o.fused_valid) << "t " << t << ": " << o.reason;
      if (dwell > 1.0) EXPECT_NEAR(o.v, 0.0, 1e-12);  // ramped down by acc_lim_x
    }
    if (o.phase == NavPhase::Turning) ++turning;
    if (leg == 1 && o.weight_vision > 0) vision_on_transit = true;
    r.move(o.v, o.w, dt);
  }
  ASSERT_TRUE(nav.done());
  EXPECT_NEAR(dwell, 2.0, 0.15);
  EXPECT_FALSE(vision_on_transit);
  EXPECT_GT(turning, 0);
  // Ended near the end of the last aisle's right navigation line (y = 3.0 - 0.2 seen
  // driving -x: the right line is at +y).
  EXPECT_NEAR(r.x, 0.0, 0.3);
  EXPECT_NEAR(r.y, 3.2, 0.05);
}

TEST(Navigation, AisleAheadIsTheCurrentAisleOrTheOneTheTransitLeadsTo) {
  NavigationParams p;
  RouteLeg a1 = aisle(8);
  Navigator nav(p, {a1, transit(8, 0.2, 8, 3.2), returnAisle(1.6)});
  Robot r;
  r.y = 0.2;
  const double dt = 0.05;
  std::vector<int> seen(3, -2);  // aisleAhead on each leg (one value per leg)
  for (int i = 0; i < 3000 && !nav.done(); ++i) {
    const double t = i * dt;
    feed(nav, r, t);
    const int leg = nav.leg();
    const int ahead = nav.aisleAhead();
    if (seen[leg] == -2) seen[leg] = ahead;
    EXPECT_EQ(ahead, seen[leg]) << "changed within leg " << leg << " at t " << t;
    const NavOutput o = nav.step(t, dt);
    r.move(o.v, o.w, dt);
  }
  ASSERT_TRUE(nav.done());
  EXPECT_EQ(seen, (std::vector<int>{0, 2, 2}));
  EXPECT_EQ(nav.aisleAhead(), -1);
  EXPECT_DOUBLE_EQ(nav.route()[2].width, 1.6);
  // A route that starts on a transit: the aisle it leads to.
  Navigator from_transit(p, {transit(-2, 0.2, 0, 0.2), aisle(8)});
  EXPECT_EQ(from_transit.aisleAhead(), 1);
}

TEST(Navigation, ImprovedLaserReliabilityIgnoresAlongTrackSpread) {
  // A tall ellipse along the aisle (0.4 m along, 1 cm across): the paper's ellipse-size
  // reliability is ~0, the cross-track one is 1, so the laser steers alone.
  NavigationParams p;
  Navigator nav(p, {aisle(40)});
  Robot r;
  r.y = 0.2;
  LaserInput l;
  l.valid = true;
  l.stamp = 1.0;
  l.x = r.x;
  l.y = r.y;
  l.cov_xx = 0.4 * 0.4;
  l.cov_yy = 0.01 * 0.01;
  l.match_score = 0.9;
  nav.setLaser(l);
  NavOutput o = nav.step(1.0, 0.05);
  EXPECT_TRUE(o.fused_valid) << o.reason;
  EXPECT_NEAR(o.weight_laser, 1.0, 1e-9);
  // The same spread across the aisle: unreliable, nothing to steer by.
  l.cov_xx = 0.01 * 0.01;
  l.cov_yy = 0.4 * 0.4;
  nav.setLaser(l);
  o = nav.step(1.05, 0.05);
  EXPECT_FALSE(o.fused_valid);
  EXPECT_EQ(o.phase, NavPhase::Stopping);
  // A poor scan match lowers it too.
  l.cov_yy = 0.01 * 0.01;
  l.match_score = 0.5;
  nav.setLaser(l);
  o = nav.step(1.1, 0.05);
  EXPECT_NEAR(o.weight_laser, 0.5, 1e-9);
}

TEST(Navigation, WrapperCorrectionSignAndLimits) {
  NavigationParams p;
  double v, w;
  correctCommand(0.4, 0.1, 5 * kDeg, true, p, &v, &w);
  EXPECT_DOUBLE_EQ(v, 0.4);
  EXPECT_LT(w, 0.1);  // pointing left of the target: turn right
  EXPECT_NEAR(w, 0.1 - 2 * 0.4 * std::sin(5 * kDeg) / p.lookahead, 1e-12);
  correctCommand(0.4, 0.9, -80 * kDeg, true, p, &v, &w);
  EXPECT_DOUBLE_EQ(w, p.max_vel_theta);
  correctCommand(0.4, 0.3, 30 * kDeg, false, p, &v, &w);
  EXPECT_DOUBLE_EQ(w, 0.3);  // no fused value: pass through
}

TEST(Navigation, RejectsBadParamsAndRoutes) {
  NavigationParams p;
  p.max_vel_x = -1;
  EXPECT_THROW(Navigator(p, {aisle()}), std::invalid_argument);
  EXPECT_THROW(Navigator(NavigationParams{}, {}), std::invalid_argument);
  RouteLeg zero = aisle();
  zero.x1 = 0;
  EXPECT_THROW(Navigator(NavigationParams{}, {zero}), std::invalid_argument);
}

TEST(FusedLinePlan, TheLineInTheRobotFrameByConstruction) {
  // Robot 0.1 m left of the line, heading 0.2 rad left of it: the line's direction in
  // base_link is -0.2 rad, and the robot's projection onto the line lies 0.1 m to its right
  // in the line's frame.
  const auto plan = fusedLinePlan(0.2, 0.1, 1.0, 0.25);
  ASSERT_EQ(plan.size(), 5u);
  for (size_t i = 0; i < plan.size(); ++i) {
    const double s = 0.25 * i;
    // line point (s, 0) seen from the robot at (0, 0.1) heading 0.2
    const double dx = s, dy = -0.1;
    EXPECT_NEAR(plan[i].x, std::cos(0.2) * dx + std::sin(0.2) * dy, 1e-12);
    EXPECT_NEAR(plan[i].y, -std::sin(0.2) * dx + std::cos(0.2) * dy, 1e-12);
    EXPECT_NEAR(plan[i].yaw, -0.2, 1e-12);
  }
  // Last point exactly at the length, even when it is no multiple of the spacing.
  const auto p2 = fusedLinePlan(0.0, 0.0, 1.05, 0.25);
  ASSERT_EQ(p2.size(), 6u);
  EXPECT_NEAR(p2.back().x, 1.05, 1e-12);
  EXPECT_THROW(fusedLinePlan(NAN, 0, 1, 0.1), std::invalid_argument);
  EXPECT_THROW(fusedLinePlan(0, 0, 1, 0), std::invalid_argument);
}

TEST(Navigation, HeadingErrorAndRemainingAreReported) {
  NavigationParams p;
  Navigator nav(p, {aisle(20)});
  Robot r;
  r.x = 2.0;
  r.y = 0.2 + 0.05;  // 5 cm left of the left line (y = 0.2 for a 1.2 m aisle)
  r.yaw = 0.1;
  nav.setLaser(laserAt(r.x, r.y, r.yaw, 1.0));
  nav.setVision(exactVision(r, aisle(20), p, 1.0));
  const NavOutput o = nav.step(1.0, 0.05);
  ASSERT_TRUE(o.fused_valid) << o.reason;
  EXPECT_TRUE(o.on_aisle);
  EXPECT_NEAR(o.remaining, 20.0 - o.along, 1e-9);
  EXPECT_NEAR(o.heading_error, 0.1, 0.02);  // the fused yaw and lateral imply the true heading
}

TEST(LimitedCommand, BoundsAndRampsFromStandstillHoldSetsTheState) {
  NavigationParams p;  // max_vel_x 0.4, acc_lim_x 0.5, max_vel_theta 1.0, acc_lim_theta 2.0
  LimitedCommand c;
  double v = 0, w = 0;
  c.apply(5.0, -100.0, 0.1, p, &v, &w);  // from a stop: at most acc x dt, towards the bound
  EXPECT_NEAR(v, 0.05, 1e-12);
  EXPECT_NEAR(w, -0.2, 1e-12);
  for (int i = 0; i < 20; ++i) c.apply(5.0, -100.0, 0.1, p, &v, &w);
  EXPECT_EQ(v, 0.4);
  EXPECT_EQ(w, -1.0);
  c.hold(0.2, 0.0);
  c.apply(-50.0, 0.0, 0.1, p, &v, &w);  // from the held 0.2 at most acc_lim_x * dt = 0.05 down
  EXPECT_NEAR(v, 0.15, 1e-12);
}
