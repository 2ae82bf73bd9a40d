// ROS glue that is not a nodelet: routes from the parameter server (the same parser as the
// files), and the message <-> core round trips the fusion nodelet relies on.
#include <gtest/gtest.h>

#include <cmath>

#include "composite_nav/navigator_inputs.h"
#include "composite_nav/ros/conversions.h"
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
  EXPECT_TRUE(ros_conv::checkStatus(st).ok());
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
  EXPECT_NE(ros_conv::checkStatus(st).text().find("negative"), std::string::npos);
  st.covariance[4] = NAN;
  EXPECT_NE(ros_conv::checkStatus(st).text().find("non-finite"), std::string::npos);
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

// ---- input checks: what the nodelets refuse ---------------------------------------------
namespace {
// The problem text of a check ("" = accepted).
std::string problem(const LocalizerStatus& st) { return ros_conv::checkStatus(st).text(); }
std::string problem(const AisleObservation& o) { return ros_conv::checkObservation(o).text(); }
std::string problem(const sensor_msgs::CameraInfo& m) { return ros_conv::checkCameraInfo(m).text(); }

LocalizerStatus goodStatus() {
  LocalizerStatus st;
  st.header.stamp.fromSec(5.0);
  st.valid = true;
  st.state = LocalizerStatus::STATE_TRACKING;
  st.pose.x = 3.0;
  st.pose.y = 1.0;
  st.covariance = {0.0011, 0.0002, 0.00001, 0.0002, 0.0007, 0.00002, 0.00001, 0.00002, 0.0009};
  st.match_score = 0.8;
  return st;
}

AisleObservation goodObservation() {
  AisleObservation o;
  o.valid = true;
  o.yaw_mode = AisleObservation::YAW_LOOKAHEAD;
  o.yaw_lookaheads = {{0.02, -0.01}};
  o.lateral_offsets = {{0.05, -0.75}};
  o.yaw_line = 0.01;
  o.reliability_improved = 0.8;
  o.reliability_paper = 0.6;
  return o;
}

sensor_msgs::CameraInfo goodInfo() {
  sensor_msgs::CameraInfo m;
  m.width = 640;
  m.height = 480;
  m.distortion_model = "plumb_bob";
  m.D = {0, 0, 0, 0, 0};
  m.K = {{525.0, 0, 319.5, 0, 525.0, 239.5, 0, 0, 1}};
  return m;
}
}  // namespace

TEST(InputChecks, StatusCovarianceMustBeSymmetricPositiveSemiDefiniteAndBounded) {
  EXPECT_EQ(problem(goodStatus()), "");
  LocalizerStatus st = goodStatus();
  // Rounding-level asymmetry (a covariance rotated into the map frame) is not a fault.
  st.covariance[1] += 1e-19;
  EXPECT_EQ(problem(st), "");
  // Perfectly correlated x and y: singular, still positive semi-definite.
  st = goodStatus();
  st.covariance = {0.01, 0.01, 0, 0.01, 0.01, 0, 0, 0, 0.001};
  EXPECT_EQ(problem(st), "");

  st = goodStatus();  // a negative variance with a match score of 0 (seen: laser weight 1.0)
  st.covariance[4] = -0.001;
  st.match_score = 0.0;
  EXPECT_NE(problem(st).find("negative variance"), std::string::npos) << problem(st);
  st = goodStatus();  // positive variances, but |cov_xy| > sqrt(cov_xx cov_yy)
  st.covariance[1] = st.covariance[3] = 0.5;
  EXPECT_NE(problem(st).find("not positive semi-definite"), std::string::npos) << problem(st);
  st = goodStatus();  // x-yaw correlation too strong: only the 3x3 eigenvalues show it
  st.covariance[2] = st.covariance[6] = 0.00099;
  st.covariance[5] = st.covariance[7] = -0.00079;
  EXPECT_NE(problem(st).find("not positive semi-definite"), std::string::npos) << problem(st);
  st = goodStatus();
  st.covariance[3] = -st.covariance[1];
  EXPECT_NE(problem(st).find("not symmetric"), std::string::npos) << problem(st);
  st = goodStatus();
  st.covariance[0] = 1e6;  // a 1000 m standard deviation
  EXPECT_NE(problem(st).find("variance too large"), std::string::npos) << problem(st);
  st = goodStatus();
  st.covariance[8] = 1e3;  // rad^2
  EXPECT_NE(problem(st).find("variance too large"), std::string::npos) << problem(st);
  // An invalid status is not used at all, so its numbers are not checked.
  st.valid = false;
  EXPECT_EQ(problem(st), "");
}

TEST(InputChecks, AmclCovarianceMustBePositiveSemiDefinite) {
  geometry_msgs::PoseWithCovarianceStamped m;
  m.header.stamp.fromSec(7.0);
  m.pose.pose.orientation.w = 1.0;
  m.pose.covariance[0] = m.pose.covariance[7] = 0.04;
  m.pose.covariance[35] = 0.002;
  EXPECT_EQ(ros_conv::checkAmclPose(m).text(), "");
  m.pose.covariance[1] = m.pose.covariance[6] = 0.3;  // |cov_xy| > sqrt(0.04 * 0.04)
  EXPECT_EQ(ros_conv::checkAmclPose(m).cause, "covariance not positive semi-definite");
}

TEST(InputChecks, ObservationYawAndOffsetsAreBounded) {
  EXPECT_EQ(problem(goodObservation()), "");
  AisleObservation o = goodObservation();
  o.yaw_lookaheads[0] = M_PI;  // the bound itself is a yaw
  o.lateral_offsets[1] = -9.9;
  EXPECT_EQ(problem(o), "");
  for (double bad : {1e300, -1e300, 3.2}) {
    o = goodObservation();
    o.yaw_lookaheads[1] = bad;
    EXPECT_NE(problem(o).find("yaw outside [-pi, pi]"), std::string::npos) << bad;
  }
  o = goodObservation();
  o.yaw_mode = AisleObservation::YAW_LINE;
  o.yaw_line = -1e300;
  EXPECT_NE(problem(o).find("yaw outside [-pi, pi]"), std::string::npos);
  for (double bad : {1e300, -50.0, 10.5}) {
    o = goodObservation();
    o.lateral_offsets[0] = bad;
    EXPECT_NE(problem(o).find("lateral offset beyond 10 m"), std::string::npos) << bad;
  }
}

TEST(InputChecks, CameraInfoIntrinsicsWithinASaneRangeNamingTheFieldAndValue) {
  EXPECT_EQ(problem(goodInfo()), "");
  sensor_msgs::CameraInfo m = goodInfo();
  m.K[0] = 64000.0;  // 100 x the width: the widest bound accepted
  m.K[2] = -640.0;
  m.K[5] = 960.0;
  EXPECT_EQ(problem(m), "");
  m = goodInfo();
  m.K[0] = m.K[4] = 1e300;
  const std::string p = problem(m);
  EXPECT_NE(p.find("camera_info"), std::string::npos) << p;
  EXPECT_NE(p.find("fx"), std::string::npos) << p;
  EXPECT_NE(p.find("1e+300"), std::string::npos) << p;
  m = goodInfo();
  m.K[4] = 1e160;
  EXPECT_NE(problem(m).find("fy"), std::string::npos) << problem(m);
  EXPECT_NE(problem(m).find("1e+160"), std::string::npos) << problem(m);
  m = goodInfo();
  m.K[2] = 1281.0;  // beyond 2 x the width
  EXPECT_NE(problem(m).find("cx"), std::string::npos) << problem(m);
  m = goodInfo();
  m.K[5] = -481.0;  // beyond -height
  EXPECT_NE(problem(m).find("cy"), std::string::npos) << problem(m);
}

TEST(InputChecks, VisionConfigCostIsBounded) {
  VisionParams p;
  EXPECT_NO_THROW(p.validate());
  // 3975 x 4000 px: within 4000 px a side, 0.2 s a frame.
  p.bev_resolution = 0.002;
  p.bev_y_half = 4.0;
  p.bev_x_min = 0.05;
  p.bev_x_max = 8.0;
  try {
    p.validate();
    ADD_FAILURE() << "a 16-megapixel bird's-eye view was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1000000 px"), std::string::npos) << e.what();
  }
  p.bev_y_half = 1.0;  // 1000 x 1000 px
  p.bev_x_min = 1.0;
  p.bev_x_max = 3.0;
  EXPECT_NO_THROW(p.validate());
}

TEST(InputChecks, CausesAreFixedPhrasesAndTheDetailHasTheValues) {
  sensor_msgs::CameraInfo a = goodInfo(), b = goodInfo();
  a.K[0] = 1e300;
  b.K[0] = 1e160;
  // One counter and one throttled log line per cause, whatever the value.
  EXPECT_EQ(ros_conv::checkCameraInfo(a).cause, ros_conv::checkCameraInfo(b).cause);
  EXPECT_NE(ros_conv::checkCameraInfo(a).detail, ros_conv::checkCameraInfo(b).detail);
  EXPECT_EQ(ros_conv::checkCameraInfo(a).cause.find("1e+300"), std::string::npos);
  EXPECT_NE(ros_conv::checkCameraInfo(a).detail.find("1e+300"), std::string::npos);
}

TEST(StampGate, ARefusedStampDoesNotBecomeTheLast) {
  ros_conv::StampGate gate;
  const double now = 100.0;
  EXPECT_EQ(gate.check(ros::Time(), now).cause, "zero stamp");
  ASSERT_TRUE(gate.check(ros::Time(99.9), now).ok());
  gate.accept(ros::Time(99.9));
  // 1e6 s ahead: refused, and later messages are not "older than the last".
  EXPECT_EQ(gate.check(ros::Time(now + 1e6), now).cause, "stamp in the future");
  EXPECT_TRUE(gate.check(ros::Time(100.0), now + 0.1).ok());
  // Within the tolerance (clock skew) is not the future.
  EXPECT_TRUE(gate.check(ros::Time(now + 0.5 * ros_conv::kFutureStampTolerance), now).ok());
  EXPECT_EQ(gate.check(ros::Time(99.0), now).cause, "stamp older than the last");
  // The fusion takes a repeated stamp, the vision (refuse_equal) does not.
  EXPECT_TRUE(gate.check(ros::Time(99.9), now).ok());
  ros_conv::StampGate images(true);
  images.accept(ros::Time(99.9));
  EXPECT_EQ(images.check(ros::Time(99.9), now).cause, "stamp equal to the last");
  // After a jump back of the clock the node forgets the last stamp.
  images.reset();
  EXPECT_TRUE(images.check(ros::Time(50.0), 50.0).ok());
}

TEST(ClockWatch, AJumpBackIsReportedOnceAndJitterIsNot) {
  ros_conv::ClockWatch c;
  EXPECT_EQ(c.update(1010.0), 0.0);
  EXPECT_EQ(c.update(1010.5), 0.0);
  EXPECT_EQ(c.update(1010.0), 0.0);  // half a second back: jitter, not a jump
  EXPECT_NEAR(c.update(995.0), 15.0, 1e-9);
  EXPECT_EQ(c.update(995.1), 0.0);  // once
  EXPECT_EQ(c.update(995.2), 0.0);
}

TEST(CauseCounter, ThrottlesPerCauseAndCountsEvery) {
  ros_conv::CauseCounter c(5.0);
  EXPECT_TRUE(c.add("odom: angular velocity beyond max_odom_rate", 0.0).log);
  // A second cause within the period of the first is still logged: one line per cause.
  EXPECT_TRUE(c.add("aisle_observation: stamp in the future", 0.1).log);
  EXPECT_FALSE(c.add("odom: angular velocity beyond max_odom_rate", 1.0).log);
  EXPECT_EQ(c.add("odom: angular velocity beyond max_odom_rate", 2.0).count, 3u);
  EXPECT_TRUE(c.add("odom: angular velocity beyond max_odom_rate", 5.0).log);
  EXPECT_EQ(c.total(), 5u);
  EXPECT_EQ(c.count("aisle_observation: stamp in the future"), 1u);
  // A sender's text as cause cannot grow the map without bound.
  for (int i = 0; i < 1000; ++i) c.add("aisle_observation invalid: reason " + std::to_string(i), 10.0);
  EXPECT_LE(c.counts().size(), ros_conv::CauseCounter::kMaxCauses + 1);
  EXPECT_GT(c.count(ros_conv::CauseCounter::kOtherCauses), 0u);
}
