// Fusion (eq. 13) and reliability normalisation, against the paper's worked examples
// and hand-computed cases.
#include <gtest/gtest.h>

#include <cmath>

#include "composite_nav/angles.h"
#include "composite_nav/fusion.h"
#include "composite_nav/vision.h"

using namespace composite_nav;

namespace {
constexpr double kDeg = M_PI / 180.0;
YawSample sample(double yaw_deg, double r, double stamp = 10.0) {
  YawSample s;
  s.valid = true;
  s.yaw = yaw_deg * kDeg;
  s.reliability = r;
  s.stamp = stamp;
  return s;
}
}  // namespace

TEST(Fusion, PaperStrongLightPointM) {
  // phi_v = -24.12 deg, R_v ~ 0.045; phi_l = 1.46 deg, R_l = 0.95 -> 0.30 deg.
  EXPECT_NEAR(fuseEq13(-24.12, 0.045, 1.46, 0.95), 0.30, 0.01);
  const FusedYaw f = fuseYaw(sample(-24.12, 0.045), sample(1.46, 0.95), 10.0, FusionParams{});
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.yaw / kDeg, 0.30, 0.01);
  EXPECT_EQ(f.dominant, Source::Laser);
  // With the printed R_v = 0.05 the formula gives 0.18 deg (the paper's rounding).
  EXPECT_NEAR(fuseEq13(-24.12, 0.05, 1.46, 0.95), 0.181, 0.001);
}

TEST(Fusion, PaperWaterloggedPointN) {
  EXPECT_NEAR(fuseEq13(3.50, 0.84, 2.64, 0.16), 3.3624, 1e-3);
  const FusedYaw f = fuseYaw(sample(3.50, 0.84), sample(2.64, 0.16), 10.0, FusionParams{});
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.yaw / kDeg, 3.36, 0.005);
  EXPECT_EQ(f.dominant, Source::Vision);
}

TEST(Fusion, BothZeroIsInvalidNotNaN) {
  EXPECT_THROW(fuseEq13(1.0, 0.0, 2.0, 0.0), std::invalid_argument);
  const FusedYaw f = fuseYaw(sample(5, 0.0), sample(-5, 0.0), 10.0, FusionParams{});
  EXPECT_FALSE(f.valid);
  EXPECT_EQ(f.reason, "both_unreliable");
  EXPECT_TRUE(std::isfinite(f.yaw));
}

TEST(Fusion, StaleSourceGetsNoWeight) {
  FusionParams p;
  p.stale_timeout = 0.5;
  // Vision 0.8 s old: only the laser counts, even though vision is more reliable.
  const FusedYaw f = fuseYaw(sample(10, 0.9, 9.2), sample(2, 0.1, 10.0), 10.0, p);
  ASSERT_TRUE(f.valid);
  EXPECT_FALSE(f.vision_fresh);
  EXPECT_TRUE(f.laser_fresh);
  EXPECT_NEAR(f.yaw / kDeg, 2.0, 1e-9);
  EXPECT_EQ(f.reason, "vision_unavailable");
  // Both stale: invalid with its own reason.
  const FusedYaw g = fuseYaw(sample(10, 0.9, 9.0), sample(2, 0.9, 9.0), 10.0, p);
  EXPECT_FALSE(g.valid);
  EXPECT_EQ(g.reason, "both_stale_or_invalid");
}

TEST(Fusion, ModesSelectOneSource) {
  FusionParams p;
  p.mode = FusionMode::VisionOnly;
  FusedYaw f = fuseYaw(sample(4, 0.01), sample(-3, 0.99), 10.0, p);
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.yaw / kDeg, 4.0, 1e-9);
  p.mode = FusionMode::LaserOnly;
  f = fuseYaw(sample(4, 0.99), sample(-3, 0.01), 10.0, p);
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.yaw / kDeg, -3.0, 1e-9);
}

TEST(Fusion, AveragesOnTheCircle) {
  // 179 and -179 deg, equal weights: 180 deg, not 0.
  const FusedYaw f = fuseYaw(sample(179, 0.5), sample(-179, 0.5), 10.0, FusionParams{});
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(std::abs(wrapAngle(f.yaw)) / kDeg, 180.0, 1e-6);
}

TEST(Fusion, PrecisionScalesTheMixNotTheThreshold) {
  // Equal reliabilities, vision 4x as precise: share 0.8 (inverse-variance weighting).
  YawSample v = sample(1.0, 0.9), l = sample(0.0, 0.9);
  v.precision = 4.0;
  l.precision = 1.0;
  FusedYaw f = fuseYaw(v, l, 10.0, FusionParams{});
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.share_vision, 0.8, 1e-12);
  EXPECT_NEAR(f.yaw, 0.8 * M_PI / 180.0, 1e-12);
  EXPECT_EQ(f.dominant, Source::Vision);
  // Same precisions: exactly eq. 13.
  v.precision = l.precision = 7.0;
  f = fuseYaw(sample(-24.12, 0.045), sample(1.46, 0.95), 10.0, FusionParams{});
  const FusedYaw g = fuseYaw([&] { YawSample a = sample(-24.12, 0.045); a.precision = 7; return a; }(),
                             [&] { YawSample b = sample(1.46, 0.95); b.precision = 7; return b; }(), 10.0,
                             FusionParams{});
  EXPECT_NEAR(f.yaw, g.yaw, 1e-12);
  // A huge precision does not make an unreliable pair usable.
  YawSample a = sample(1.0, 0.0), b = sample(0.0, 0.0);
  a.precision = 1e6;
  EXPECT_FALSE(fuseYaw(a, b, 10.0, FusionParams{}).valid);
}

TEST(Reliability, NormalisationFallsWithError) {
  EXPECT_DOUBLE_EQ(normalizeDecreasing(0.0, 0.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(normalizeDecreasing(0.25, 0.0, 1.0), 0.75);
  EXPECT_DOUBLE_EQ(normalizeDecreasing(2.0, 0.0, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(normalizeDecreasing(-1.0, 0.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(normalizeDecreasing(NAN, 0.0, 1.0), 0.0);
}

TEST(Angles, Wrap) {
  EXPECT_NEAR(wrapAngle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(wrapAngle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(0.1), 0.1, 1e-12);
}
