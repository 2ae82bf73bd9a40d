// The nav_core adapter's correction (src/plugin/fused_yaw_corrector.h) against a fake inner
// planner derived from nav_core::BaseLocalPlanner (the real one, or test/nav_core_double).
#include <gtest/gtest.h>
#include <nav_core/base_local_planner.h>

#include <cmath>

#include "composite_nav/navigation.h"
#include "fused_yaw_corrector.h"

using composite_nav::CorrectedPlanner;
using composite_nav::FusedYawCorrector;
using composite_nav::NavigationParams;

namespace {
class FakeInner : public nav_core::BaseLocalPlanner {
 public:
  bool computeVelocityCommands(geometry_msgs::Twist& cmd) override {
    ++calls;
    cmd.linear.x = v;
    cmd.angular.z = w;
    return ok;
  }
  bool isGoalReached() override { return false; }
  bool setPlan(const std::vector<geometry_msgs::PoseStamped>&) override { return true; }
  void initialize(std::string, tf2_ros::Buffer*, costmap_2d::Costmap2DROS*) override {}
  double v = 0.3, w = 0.1;
  bool ok = true;
  int calls = 0;
};

struct Fixture : ::testing::Test {
  void SetUp() override { corr.setParams(p, 0.5); }
  NavigationParams p;  // steer_gain 1, lookahead 1.5, max_vel_theta 1.0
  FusedYawCorrector corr;
  FakeInner inner;
  CorrectedPlanner<nav_core::BaseLocalPlanner> planner{&inner, &corr};
};
}  // namespace

TEST_F(Fixture, OutputEqualsCorrectCommand) {
  for (double yaw : {-0.3, -0.05, 0.0, 0.1, 0.4}) {
    corr.update(yaw, true, 100.0);
    geometry_msgs::Twist cmd;
    bool corrected = false;
    ASSERT_TRUE(planner.computeVelocityCommands(cmd, 100.2, &corrected));
    EXPECT_TRUE(corrected);
    double v, w;
    composite_nav::correctCommand(inner.v, inner.w, yaw, true, p, &v, &w);
    EXPECT_DOUBLE_EQ(cmd.linear.x, v);
    EXPECT_DOUBLE_EQ(cmd.angular.z, w);
  }
}

TEST_F(Fixture, HandComputedCorrection) {
  // w = 0.1 - 1 * 2 * 0.3 * sin(0.1) / 1.5 = 0.1 - 0.4 * 0.0998334 = 0.06006664
  corr.update(0.1, true, 10.0);
  geometry_msgs::Twist cmd;
  ASSERT_TRUE(planner.computeVelocityCommands(cmd, 10.0));
  EXPECT_NEAR(cmd.angular.z, 0.1 - 0.4 * std::sin(0.1), 1e-12);
  EXPECT_DOUBLE_EQ(cmd.linear.x, 0.3);
}

TEST_F(Fixture, CorrectionLimitedToMaxVelTheta) {
  inner.w = 0.95;
  corr.update(-1.2, true, 10.0);  // asks for a strong left turn on top
  geometry_msgs::Twist cmd;
  ASSERT_TRUE(planner.computeVelocityCommands(cmd, 10.0));
  EXPECT_DOUBLE_EQ(cmd.angular.z, p.max_vel_theta);
}

TEST_F(Fixture, StaleFusionPassesThrough) {
  corr.update(0.3, true, 10.0);
  geometry_msgs::Twist cmd;
  bool corrected = true;
  ASSERT_TRUE(planner.computeVelocityCommands(cmd, 10.51, &corrected));
  EXPECT_FALSE(corrected);
  EXPECT_DOUBLE_EQ(cmd.linear.x, inner.v);
  EXPECT_DOUBLE_EQ(cmd.angular.z, inner.w);
}

TEST_F(Fixture, FutureStampedFusionPassesThrough) {
  corr.update(0.3, true, 20.0);
  geometry_msgs::Twist cmd;
  bool corrected = true;
  ASSERT_TRUE(planner.computeVelocityCommands(cmd, 10.0, &corrected));
  EXPECT_FALSE(corrected);
  EXPECT_DOUBLE_EQ(cmd.angular.z, inner.w);
}

TEST_F(Fixture, NoOrInvalidFusionPassesThrough) {
  geometry_msgs::Twist cmd;
  bool corrected = true;
  ASSERT_TRUE(planner.computeVelocityCommands(cmd, 1.0, &corrected));  // nothing received yet
  EXPECT_FALSE(corrected);
  EXPECT_DOUBLE_EQ(cmd.angular.z, inner.w);
  corr.update(0.3, false, 1.0);
  ASSERT_TRUE(planner.computeVelocityCommands(cmd, 1.0, &corrected));
  EXPECT_FALSE(corrected);
  corr.update(std::nan(""), true, 1.0);
  ASSERT_TRUE(planner.computeVelocityCommands(cmd, 1.0, &corrected));
  EXPECT_FALSE(corrected);
  EXPECT_DOUBLE_EQ(cmd.angular.z, inner.w);
}

TEST_F(Fixture, InnerFailurePropagated) {
  inner.ok = false;
  inner.w = 0.2;
  corr.update(0.3, true, 1.0);
  geometry_msgs::Twist cmd;
  bool corrected = true;
  EXPECT_FALSE(planner.computeVelocityCommands(cmd, 1.0, &corrected));
  EXPECT_FALSE(corrected);
  EXPECT_EQ(inner.calls, 1);
  EXPECT_DOUBLE_EQ(cmd.angular.z, 0.2);  // left as the inner planner set it, not corrected
}

TEST(FusedYawCorrector, RejectsBadParams) {
  FusedYawCorrector c;
  NavigationParams p;
  EXPECT_THROW(c.setParams(p, 0.0), std::invalid_argument);
  p.lookahead = -1;
  EXPECT_THROW(c.setParams(p, 0.5), std::invalid_argument);
}

TEST(CorrectedPlanner, NullInnerFails) {
  FusedYawCorrector c;
  CorrectedPlanner<nav_core::BaseLocalPlanner> planner(nullptr, &c);
  geometry_msgs::Twist cmd;
  EXPECT_FALSE(planner.computeVelocityCommands(cmd, 0.0));
}
