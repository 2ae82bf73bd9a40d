// The nav_core adapter (src/plugin/plan_feeder.h) against a fake inner planner derived from
// nav_core::BaseLocalPlanner (the real one, or test/nav_core_double).
#include <gtest/gtest.h>
#include <nav_core/base_local_planner.h>

#include <cmath>

#include "composite_nav/navigation.h"
#include "plan_feeder.h"

namespace {
class FakeInner : public nav_core::BaseLocalPlanner {
 public:
  bool computeVelocityCommands(geometry_msgs::Twist& cmd) override {
    ++calls;
    cmd.linear.x = v;
    cmd.angular.z = w;
    return ok;
  }
  bool isGoalReached() override { return reached; }
  bool setPlan(const std::vector<geometry_msgs::PoseStamped>& p) override {
    plan = p;
    ++plans;
    return true;
  }
  void initialize(std::string, tf2_ros::Buffer*, costmap_2d::Costmap2DROS*) override {}
  double v = 0.3, w = 0.1;
  bool ok = true, reached = false;
  int calls = 0, plans = 0;
  std::vector<geometry_msgs::PoseStamped> plan;
};

}  // namespace

namespace {
using composite_nav::CycleDecision;
using composite_nav::FusionLatest;
using composite_nav::FusionSnapshot;
using composite_nav::NavPhase;
using composite_nav::PlanFeeder;
using composite_nav::PlanFeederParams;
using composite_nav::PlanPose;

// "Global" frame = base_link shifted by (10, 20), no rotation: a transform the test can check.
bool shiftTransform(const std::vector<PlanPose>& plan, double stamp, std::vector<geometry_msgs::PoseStamped>* out) {
  out->clear();
  for (const PlanPose& p : plan) {
    geometry_msgs::PoseStamped ps;
    ps.header.stamp.fromSec(stamp);
    ps.pose.position.x = 10.0 + p.x;
    ps.pose.position.y = 20.0 + p.y;
    out->push_back(ps);
  }
  return true;
}

FusionSnapshot following(double stamp, double lateral = 0.05, double remaining = 3.0) {
  FusionSnapshot s;
  s.stamp = stamp;
  s.valid = true;
  s.phase = NavPhase::Following;
  s.on_aisle = true;
  s.lateral = lateral;
  s.heading_error = 0.0;
  s.remaining = remaining;
  return s;
}

struct FeederFixture : ::testing::Test {
  FakeInner inner;
  FusionLatest fusion;
  PlanFeeder<nav_core::BaseLocalPlanner> feeder{&inner, &fusion, PlanFeederParams{}, shiftTransform};
  std::vector<geometry_msgs::PoseStamped> global = std::vector<geometry_msgs::PoseStamped>(7);
};
}  // namespace

TEST_F(FeederFixture, InAnAisleTheInnerPlannerGetsTheFusedLine) {
  feeder.setPlan(global);
  EXPECT_EQ(inner.plan.size(), 7u);
  fusion.update(following(5.0, 0.05, 3.0));  // 5 cm left of the line, 3 m to the aisle's end
  geometry_msgs::Twist cmd;
  ASSERT_TRUE(feeder.computeVelocityCommands(cmd, 5.02));
  EXPECT_TRUE(feeder.feeding());
  EXPECT_EQ(inner.calls, 1);
  ASSERT_EQ(inner.plan.size(), 31u);  // 0 .. 3 m every 0.1 m
  // The line lies 5 cm to the robot's right: y = -0.05 in base_link, shifted by the transform.
  EXPECT_NEAR(inner.plan.front().pose.position.x, 10.0, 1e-12);
  EXPECT_NEAR(inner.plan.front().pose.position.y, 19.95, 1e-12);
  EXPECT_NEAR(inner.plan.back().pose.position.x, 13.0, 1e-12);
  EXPECT_NEAR(inner.plan.back().pose.position.y, 19.95, 1e-12);
  EXPECT_DOUBLE_EQ(inner.plan.front().header.stamp.toSec(), 5.0);  // stamped at the fusion's measurement
  // The plan stops at the leg's end (remaining), and at plan_max_length.
  fusion.update(following(5.1, 0.0, 10.0));
  feeder.computeVelocityCommands(cmd, 5.1);
  EXPECT_NEAR(inner.plan.back().pose.position.x, 14.0, 1e-12);
  // A new global plan while the fused line is fed is kept for later, not passed on.
  inner.reached = true;
  EXPECT_FALSE(feeder.isGoalReached());  // the aisle's end is not move_base's goal
  feeder.setPlan(std::vector<geometry_msgs::PoseStamped>(9));
  EXPECT_EQ(inner.plan.size(), 41u);
}

TEST_F(FeederFixture, OnTransitsAndWithoutFusionTheGlobalPlanIsRestored) {
  feeder.setPlan(global);
  fusion.update(following(5.0));
  geometry_msgs::Twist cmd;
  feeder.computeVelocityCommands(cmd, 5.0);
  ASSERT_TRUE(feeder.feeding());
  FusionSnapshot t = following(5.1);
  t.on_aisle = false;  // a transit
  fusion.update(t);
  ASSERT_TRUE(feeder.computeVelocityCommands(cmd, 5.1));
  EXPECT_FALSE(feeder.feeding());
  EXPECT_EQ(inner.plan.size(), 7u);  // move_base's plan again
  const int plans = inner.plans;
  feeder.computeVelocityCommands(cmd, 5.15);
  EXPECT_EQ(inner.plans, plans);  // restored once, not every cycle
  // Stale fusion: the global plan too.
  fusion.update(following(5.2));
  feeder.computeVelocityCommands(cmd, 5.2);
  EXPECT_TRUE(feeder.feeding());
  feeder.computeVelocityCommands(cmd, 6.0);  // 0.8 s later, timeout 0.5 s
  EXPECT_FALSE(feeder.feeding());
  EXPECT_EQ(feeder.lastDecision().why, "fusion stale");
  inner.reached = true;
  EXPECT_TRUE(feeder.isGoalReached());
}

TEST_F(FeederFixture, DwellingIsAZeroCommandAndNotTheGoal) {
  feeder.setPlan(global);
  FusionSnapshot d = following(5.0);
  d.phase = NavPhase::Dwelling;
  d.valid = true;
  fusion.update(d);
  geometry_msgs::Twist cmd;
  cmd.linear.x = 0.4;
  cmd.angular.z = 0.2;
  inner.reached = true;
  ASSERT_TRUE(feeder.computeVelocityCommands(cmd, 5.0));  // success: no recovery
  EXPECT_EQ(cmd.linear.x, 0.0);
  EXPECT_EQ(cmd.angular.z, 0.0);
  EXPECT_EQ(inner.calls, 0);  // the inner planner does not drive during a stop
  EXPECT_FALSE(feeder.isGoalReached());
}

TEST(PlanFeeder, FailedTransformFallsBackToTheGlobalPlan) {
  FakeInner inner;
  FusionLatest fusion;
  PlanFeeder<nav_core::BaseLocalPlanner> feeder(
      &inner, &fusion, PlanFeederParams{},
      [](const std::vector<PlanPose>&, double, std::vector<geometry_msgs::PoseStamped>*) { return false; });
  feeder.setPlan(std::vector<geometry_msgs::PoseStamped>(3));
  fusion.update(following(1.0));
  geometry_msgs::Twist cmd;
  EXPECT_TRUE(feeder.computeVelocityCommands(cmd, 1.0));
  EXPECT_FALSE(feeder.feeding());
  EXPECT_EQ(inner.plan.size(), 3u);
  EXPECT_EQ(feeder.lastDecision().kind, CycleDecision::Kind::GlobalPlan);
}

TEST(PlanFeeder, NonFiniteFusionIsNotUsedAndBadParamsAreRefused) {
  FusionLatest fusion;
  FusionSnapshot s = following(1.0);
  s.lateral = std::nan("");
  fusion.update(s);
  EXPECT_FALSE(fusion.get().have);
  PlanFeederParams p;
  p.spacing = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = PlanFeederParams{};
  p.max_length = 0.05;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

TEST_F(FeederFixture, InnerFailureIsPropagated) {
  feeder.setPlan(global);
  fusion.update(following(5.0));
  inner.ok = false;
  geometry_msgs::Twist cmd;
  EXPECT_FALSE(feeder.computeVelocityCommands(cmd, 5.0));  // move_base then runs its own logic
  EXPECT_EQ(inner.calls, 1);
}
