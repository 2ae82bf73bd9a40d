// Vision pipeline on images rendered by construction (renderSyntheticAisle): the
// camera and the aisle pose are known, so the right yaw and offset are known.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "composite_nav/synthetic_aisle.h"
#include "composite_nav/vision.h"

using namespace composite_nav;

namespace {
constexpr double kDeg = M_PI / 180.0;

struct Expected {
  double yaw_line, yaw_lookahead, lateral;
};

Expected expected(const SyntheticAisle& a, NavLine line, double frac, double lookahead) {
  const double edge = (line == NavLine::Left) ? 0.5 * a.width : -0.5 * a.width;
  const double line_y = (line == NavLine::Left) ? edge - frac * a.width : edge + frac * a.width;
  return {a.robot_yaw, a.robot_yaw - std::atan2(line_y - a.robot_y, lookahead), a.robot_y - line_y};
}
}  // namespace

TEST(CameraModel, HomographyMatchesProjection) {
  CameraModel cam;
  const Eigen::Matrix3d H = cam.floorToImage();
  for (double x : {0.8, 1.5, 4.0})
    for (double y : {-0.7, 0.0, 0.5}) {
      const auto px = cam.project(Eigen::Vector3d(x, y, 0));
      ASSERT_TRUE(px.has_value());
      const Eigen::Vector3d q = H * Eigen::Vector3d(x, y, 1);
      EXPECT_GT(q.z(), 0);
      EXPECT_NEAR(q.x() / q.z(), px->x(), 1e-9);
      EXPECT_NEAR(q.y() / q.z(), px->y(), 1e-9);
      const auto back = pixelToFloor(H.inverse(), *px);
      ASSERT_TRUE(back.has_value());
      EXPECT_NEAR(back->x(), x, 1e-9);
      EXPECT_NEAR(back->y(), y, 1e-9);
    }
  // The optical axis of a camera pitched down by p meets the floor cam_z / tan(p) ahead.
  const auto centre = pixelToFloor(H.inverse(), Eigen::Vector2d(cam.cx, cam.cy));
  ASSERT_TRUE(centre.has_value());
  EXPECT_NEAR(centre->x(), cam.cam_x + cam.cam_z / std::tan(cam.cam_pitch), 1e-9);
  // Above the horizon there is no floor.
  EXPECT_FALSE(pixelToFloor(H.inverse(), Eigen::Vector2d(cam.cx, 0.0)).has_value());
}

TEST(Gamma, MapsRoiMeanToMidGrey) {
  for (double mean : {20.0, 60.0, 127.5, 180.0, 240.0}) {
    const double g = adaptiveGamma(mean);
    EXPECT_NEAR(255.0 * std::pow(mean / 255.0, g), 127.5, 1e-9);
    const cv::Mat lut = gammaLut(g);
    EXPECT_NEAR(lut.at<uchar>(static_cast<int>(std::round(mean))), 127.5, 1.0 + 255 * 0.01);
  }
  // On a uniform ROI the corrected mean is 127.5 +- 1 (rounding of the LUT).
  for (int grey : {25, 90, 200, 245}) {
    cv::Mat roi(100, 100, CV_8U, cv::Scalar(grey));
    cv::Mat out;
    cv::LUT(roi, gammaLut(adaptiveGamma(cv::mean(roi)[0])), out);
    EXPECT_NEAR(cv::mean(out)[0], 127.5, 1.0) << "grey " << grey;
  }
  EXPECT_DOUBLE_EQ(adaptiveGamma(0.0), 1.0);
  EXPECT_DOUBLE_EQ(adaptiveGamma(255.0), 1.0);
  EXPECT_DOUBLE_EQ(adaptiveGamma(250.0, 0.2, 5.0), 5.0);
}

TEST(Gamma, PipelineCorrectsDarkAndBrightFrames) {
  CameraModel cam;
  VisionPipeline pipe(VisionParams{}, cam);
  for (int floor : {70, 230}) {
    SyntheticAisle a;
    a.floor_grey = floor;
    a.cage_grey = floor / 3;
    const cv::Mat img = renderSyntheticAisle(cam, a);
    const VisionResult r = pipe.process(img);
    cv::Mat gray;
    cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
    const double mean = cv::mean(gray(r.roi))[0];
    EXPECT_NEAR(r.roi_mean, mean, 1e-6);
    EXPECT_NEAR(255.0 * std::pow(mean / 255.0, r.gamma), 127.5, 1.0);
  }
}

class VisionSweep : public ::testing::TestWithParam<std::tuple<double, double, double, int>> {};

TEST_P(VisionSweep, YawAndOffsetFromKnownPose) {
  const auto [width, robot_y, yaw_deg, line] = GetParam();
  CameraModel cam;
  VisionParams p;
  p.nav_line = static_cast<NavLine>(line);
  VisionPipeline pipe(p, cam);
  SyntheticAisle a;
  a.width = width;
  a.robot_y = robot_y;
  a.robot_yaw = yaw_deg * kDeg;
  const VisionResult r = pipe.process(renderSyntheticAisle(cam, a));
  ASSERT_TRUE(r.valid) << r.reason;
  const Expected e = expected(a, p.nav_line, p.nav_fraction, p.lookahead);
  EXPECT_NEAR(r.yaw_line / kDeg, e.yaw_line / kDeg, 0.5);
  EXPECT_NEAR(r.yaw_lookahead / kDeg, e.yaw_lookahead / kDeg, 0.5);
  EXPECT_NEAR(r.yaw, r.yaw_lookahead, 1e-12);  // default yaw_mode
  // The other line's numbers are consistent too.
  const NavLine other = p.nav_line == NavLine::Left ? NavLine::Right : NavLine::Left;
  const Expected eo = expected(a, other, p.nav_fraction, p.lookahead);
  EXPECT_NEAR(r.lateral_offsets[static_cast<int>(other)], eo.lateral, 0.02);
  EXPECT_NEAR(r.yaw_lookaheads[static_cast<int>(other)] / kDeg, eo.yaw_lookahead / kDeg, 0.5);
  EXPECT_DOUBLE_EQ(r.lateral_offsets[line], r.lateral_offset);
  EXPECT_NEAR(r.lateral_offset, e.lateral, 0.02);
  EXPECT_NEAR(r.aisle_width, width, 0.03);
  EXPECT_GT(r.reliability_paper, 0.5);
}

INSTANTIATE_TEST_SUITE_P(Poses, VisionSweep,
                         ::testing::Combine(::testing::Values(1.0, 1.2, 1.4), ::testing::Values(-0.2, 0.0, 0.15),
                                            ::testing::Values(-6.0, -2.0, 0.0, 3.0, 6.0), ::testing::Values(0, 1)));

TEST(Vision, LineYawModeSelectsEq7) {
  CameraModel cam;
  VisionParams p;
  p.yaw_mode = YawMode::Line;
  VisionPipeline pipe(p, cam);
  SyntheticAisle a;
  a.robot_yaw = 4 * kDeg;
  const VisionResult r = pipe.process(renderSyntheticAisle(cam, a));
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_DOUBLE_EQ(r.yaw, r.yaw_line);
  EXPECT_NEAR(r.yaw / kDeg, 4.0, 0.5);
}

TEST(Vision, NoEdgesAndOneEdgeAreInvalidWithReason) {
  CameraModel cam;
  VisionPipeline pipe(VisionParams{}, cam);
  SyntheticAisle a;
  a.draw_left = a.draw_right = false;
  VisionResult r = pipe.process(renderSyntheticAisle(cam, a));
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.reason, "no_edges");
  a.draw_left = true;
  r = pipe.process(renderSyntheticAisle(cam, a));
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.reason, "no_right_edge");
  EXPECT_TRUE(r.has_left_edge);
  a.draw_left = false;
  a.draw_right = true;
  r = pipe.process(renderSyntheticAisle(cam, a));
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.reason, "no_left_edge");
  // A black frame: nothing at all.
  r = pipe.process(cv::Mat::zeros(cam.height, cam.width, CV_8UC1));
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.reason, "no_edges");
  EXPECT_EQ(r.reliability, 0.0);
}

TEST(Vision, GlareLowersReliability) {
  CameraModel cam;
  VisionPipeline pipe(VisionParams{}, cam);
  SyntheticAisle a;
  const VisionResult clean = pipe.process(renderSyntheticAisle(cam, a));
  a.glare = 1.0;
  const VisionResult glare = pipe.process(renderSyntheticAisle(cam, a));
  ASSERT_TRUE(clean.valid) << clean.reason;
  EXPECT_GT(glare.saturated_fraction, clean.saturated_fraction + 0.02);
  if (glare.valid) {
    EXPECT_GT(glare.width_variance, clean.width_variance);
    EXPECT_LT(glare.reliability_paper, clean.reliability_paper);
  }
}

TEST(Vision, ImprovedReliabilityFollowsEdgeGeometry) {
  // Clean edges of the expected width: the consistency cue is ~1. The same image with a
  // house width 30 % off the measured one: the cue falls to 0 while eq. 8-10 (which only
  // sees the floor mask) stays high.
  CameraModel cam;
  VisionParams p;
  VisionPipeline pipe(p, cam);
  SyntheticAisle a;
  const cv::Mat img = renderSyntheticAisle(cam, a);
  const VisionResult good = pipe.process(img);
  ASSERT_TRUE(good.valid) << good.reason;
  EXPECT_GT(good.reliability_improved, 0.8);
  EXPECT_DOUBLE_EQ(good.reliability, good.reliability_improved);  // the default model
  p.expected_width = a.width / 1.3;
  pipe.setParams(p);
  const VisionResult off = pipe.process(img);
  ASSERT_TRUE(off.valid) << off.reason;
  EXPECT_LT(off.reliability_improved, 0.05);
  EXPECT_GT(off.reliability_paper, 0.5);
  p.reliability_model = VisionReliabilityModel::Paper;
  pipe.setParams(p);
  EXPECT_DOUBLE_EQ(pipe.process(img).reliability, off.reliability_paper);
}

TEST(Vision, RejectsWrongImagesAndParams) {
  CameraModel cam;
  VisionPipeline pipe(VisionParams{}, cam);
  EXPECT_THROW(pipe.process(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(pipe.process(cv::Mat::zeros(100, 100, CV_8UC3)), std::invalid_argument);
  EXPECT_THROW(pipe.process(cv::Mat::zeros(cam.height, cam.width, CV_16UC1)), std::invalid_argument);
  VisionParams bad;
  bad.roi_top = 0.9;
  bad.roi_bottom = 0.5;
  EXPECT_THROW(pipe.setParams(bad), std::invalid_argument);
  bad = VisionParams{};
  bad.nav_fraction = 0.6;
  EXPECT_THROW(pipe.setParams(bad), std::invalid_argument);
  CameraModel badcam;
  badcam.fx = NAN;
  EXPECT_THROW(pipe.setCamera(badcam), std::invalid_argument);
  EXPECT_THROW(pipe.setHomography(Eigen::Matrix3d::Zero()), std::invalid_argument);
}

TEST(Vision, GivenHomographyEqualsMounting) {
  CameraModel cam;
  VisionPipeline a(VisionParams{}, cam), b(VisionParams{}, cam);
  b.setHomography(-2.0 * cam.floorToImage());  // any scale, either sign
  SyntheticAisle s;
  s.robot_yaw = -3 * kDeg;
  const cv::Mat img = renderSyntheticAisle(cam, s);
  const VisionResult ra = a.process(img), rb = b.process(img);
  ASSERT_TRUE(ra.valid && rb.valid);
  EXPECT_NEAR(ra.yaw, rb.yaw, 1e-9);
  EXPECT_NEAR(ra.lateral_offset, rb.lateral_offset, 1e-9);
}

TEST(Vision, NeverWritesIntoTheCallersImage) {
  // Regression: a mono frame used to be kept as the grey buffer, so the next BGR frame's
  // colour conversion wrote into the caller's (by then freed) mono data (a segfault in
  // the nodelet under rostest).
  CameraModel cam;
  VisionPipeline pipe(VisionParams{}, cam);
  SyntheticAisle a;
  const cv::Mat bgr = renderSyntheticAisle(cam, a);
  cv::Mat mono;
  cv::cvtColor(bgr, mono, cv::COLOR_BGR2GRAY);
  mono.setTo(cv::Scalar(7), mono > 200);  // make it differ from the BGR frame's grey
  const cv::Mat mono_copy = mono.clone();
  pipe.process(mono);
  a.robot_y = -0.1;
  pipe.process(renderSyntheticAisle(cam, a));
  EXPECT_EQ(cv::norm(mono, mono_copy, cv::NORM_INF), 0.0);
}
