// ROS glue that is not a nodelet: routes from the parameter server (the same parser as the
// files), and the message <-> core round trips the fusion nodelet relies on.
#include <gtest/gtest.h>

#include <cmath>

#include "composite_nav/navigator_inputs.h"
#include "composite_nav/ros/messages.h"
#include "composite_nav/ros/route_io.h"

using namespace composite_nav;
using XmlRpc::XmlRpcValue;

namespace {
XmlRpcValue pt(double x, double y) {
  XmlRpcValue v;
  v[0] = x;
  v[1] = y;
  return v;
}
XmlRpcValue aisleLeg() {
  XmlRpcValue l;
  l["kind"] = std::string("aisle");
  l["start"] = pt(3.0, 5.75);
  l["end"] = pt(16.0, 5.75);
  l["width"] = 1.3;
  l["line"] = std::string("right");
  XmlRpcValue s0;
  s0[0] = 2;  // an int where a double is expected
  s0[1] = 1.5;
  l["stops"][0] = s0;
  return l;
}
std::string errorOf(const XmlRpcValue& v) {
  try {
    ros_conv::routeFromXmlRpc(v);
  } catch (const RouteError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(RouteParam, SameLegsAsTheFileParser) {
  XmlRpcValue r;
  r[0] = aisleLeg();
  XmlRpcValue t;
  t["kind"] = std::string("transit");
  t["via"][0] = pt(18.0, 5.533);
  r[1] = t;
  r[2] = aisleLeg();
  const auto from_param = ros_conv::routeFromXmlRpc(r);
  const auto from_file = parseRoute(
      "- {kind: aisle, start: [3.0, 5.75], end: [16.0, 5.75], width: 1.3, line: right, stops: [[2, 1.5]]}\n"
      "- {kind: transit, via: [[18.0, 5.533]]}\n"
      "- {kind: aisle, start: [3.0, 5.75], end: [16.0, 5.75], width: 1.3, line: right, stops: [[2, 1.5]]}\n",
      "f");
  ASSERT_EQ(from_param.size(), from_file.size());
  for (size_t i = 0; i < from_file.size(); ++i) {
    EXPECT_EQ(from_param[i].kind, from_file[i].kind);
    EXPECT_EQ(from_param[i].x0, from_file[i].x0);
    EXPECT_EQ(from_param[i].y1, from_file[i].y1);
    EXPECT_EQ(from_param[i].width, from_file[i].width);
    EXPECT_EQ(from_param[i].line, from_file[i].line);
    EXPECT_EQ(from_param[i].stops, from_file[i].stops);
    EXPECT_EQ(from_param[i].via, from_file[i].via);
    EXPECT_EQ(from_param[i].connect, from_file[i].connect);
  }
}

TEST(RouteParam, ErrorsNameTheParameterTheLegAndTheKey) {
  XmlRpcValue r;
  r[0] = aisleLeg();
  r[0]["width"] = -1.0;
  EXPECT_NE(errorOf(r).find("~route: leg 0 'width': must be > 0"), std::string::npos) << errorOf(r);
  r[0] = aisleLeg();
  r[0]["widht"] = 1.0;
  EXPECT_NE(errorOf(r).find("leg 0 'widht': unknown key"), std::string::npos) << errorOf(r);
  r[0] = aisleLeg();
  r[0]["width"] = std::string("1.3");  // a string where a number is expected
  EXPECT_NE(errorOf(r).find("'width': must be a number"), std::string::npos) << errorOf(r);
  EXPECT_NE(errorOf(XmlRpcValue(3)).find("must be a list of legs"), std::string::npos);
}

TEST(Messages, VisionRoundTripGivesTheSameNavigatorInput) {
  VisionResult r;
  r.valid = true;
  r.nav_line = NavLine::Right;
  r.yaw = 0.0123456789012345;
  r.yaw_line = -0.0212345678901234;
  r.yaw_lookaheads = {{0.031234567890123, -0.041234567890123}};
  r.lateral_offsets = {{0.101234567890123, -0.301234567890123}};
  r.reliability_improved = 0.734567890123456;
  r.reliability_paper = 0.234567890123456;
  for (YawMode mode : {YawMode::LookAhead, YawMode::Line}) {
    AisleObservation obs;
    ros_conv::toMsg(r, mode, &obs);
    YawMode back_mode;
    const VisionResult back = ros_conv::fromMsg(obs, &back_mode);
    EXPECT_EQ(back_mode, mode);
    const VisionInput a = visionInput(r, 12.5, mode), b = visionInput(back, 12.5, back_mode);
    EXPECT_EQ(a.valid, b.valid);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(a.yaw[k], b.yaw[k]);  // exact: float64 all the way
      EXPECT_EQ(a.lateral[k], b.lateral[k]);
    }
    EXPECT_EQ(a.reliability, b.reliability);
    EXPECT_EQ(a.reliability_paper, b.reliability_paper);
    // The yaw mode decides the yaw: eq. 7 for both lines, or each line's look-ahead yaw.
    EXPECT_EQ(b.yaw[1], mode == YawMode::Line ? r.yaw_line : r.yaw_lookaheads[1]);
  }
}

TEST(Messages, LocalizerRoundTripGivesTheSameNavigatorInput) {
  LocalizerEstimate e;
  e.valid = true;
  e.state = LocalizerState::Tracking;
  e.stamp = 101.25;
  e.pose = Pose2{3.1234567890123, 5.51234567890123, 0.0123456789012};
  e.covariance << 0.0011, 0.0002, 0.00001, 0.0002, 0.0007, 0.00002, 0.00001, 0.00002, 0.0009;
  e.match_score = 0.8123456789;
  e.particles = 420;
  LocalizerStatus st;
  st.header.stamp.fromSec(e.stamp);
  ros_conv::toMsg(e, &st);
  EXPECT_EQ(ros_conv::checkStatus(st), "");
  const LaserInput a = laserInput(e), b = laserInput(ros_conv::fromMsg(st));
  EXPECT_EQ(a.valid, b.valid);
  EXPECT_EQ(a.stamp, b.stamp);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.yaw, b.yaw);
  EXPECT_EQ(a.cov_xx, b.cov_xx);
  EXPECT_EQ(a.cov_xy, b.cov_xy);
  EXPECT_EQ(a.cov_yy, b.cov_yy);
  EXPECT_EQ(a.match_score, b.match_score);
  // The match score counts only while Tracking.
  e.state = LocalizerState::Lost;
  EXPECT_EQ(laserInput(e).match_score, 0.0);
  // Bad numbers are named.
  st.covariance[4] = -1e6;
  EXPECT_NE(ros_conv::checkStatus(st).find("negative"), std::string::npos);
  st.covariance[4] = NAN;
  EXPECT_NE(ros_conv::checkStatus(st).find("non-finite"), std::string::npos);
}

TEST(Messages, AmclPoseAsAnEstimate) {
  geometry_msgs::PoseWithCovarianceStamped m;
  m.header.stamp.fromSec(7.0);
  m.pose.pose.position.x = 2.0;
  m.pose.pose.position.y = -1.0;
  m.pose.pose.orientation.z = std::sin(0.25);
  m.pose.pose.orientation.w = std::cos(0.25);
  m.pose.covariance[0] = 0.04;
  m.pose.covariance[1] = m.pose.covariance[6] = 0.01;
  m.pose.covariance[7] = 0.09;
  m.pose.covariance[35] = 0.002;
  const LocalizerEstimate e = ros_conv::fromAmclPose(m);
  EXPECT_NEAR(e.pose.yaw, 0.5, 1e-12);
  EXPECT_EQ(e.covariance(0, 0), 0.04);
  EXPECT_EQ(e.covariance(0, 1), 0.01);
  EXPECT_EQ(e.covariance(1, 1), 0.09);
  EXPECT_EQ(e.covariance(2, 2), 0.002);
  const LaserInput in = laserInput(e);
  EXPECT_TRUE(in.valid);
  EXPECT_TRUE(std::isnan(in.match_score));  // amcl does not say: no match factor
  NavigationParams p;
  PathSegment path{0, 0, 10, 0};
  // Across a path along x the std is sqrt(0.09) = 0.3 m >= laser_ct_std_max: R = 0.
  EXPECT_EQ(laserReliabilityImproved(in, path, p, nullptr), 0.0);
}
