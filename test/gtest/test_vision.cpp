// Vision pipeline on images rendered by construction (renderSyntheticAisle): the
// camera and the aisle pose are known, so the right yaw and offset are known.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "composite_nav/navigator_inputs.h"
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

TEST(Vision, ParamsForTheAisleAheadPairForItsWidth) {
  // A route of two aisles, 1.6 m then 1.0 m. Kept at the first aisle's width, the vision
  // rates the second aisle's (correct) pair 0 and the fusion gives it no share; with the
  // second aisle's width (as the fusion announces it) the pair is rated ~1 again.
  CameraModel cam;
  SyntheticAisle a;
  a.width = 1.0;
  a.robot_y = a.width / 2 - a.width / 3;
  const cv::Mat img = renderSyntheticAisle(cam, a);
  VisionPipeline pipe(visionParamsForAisle(VisionParams{}, 1.6, NavLine::Left), cam);
  const VisionResult stale = pipe.process(img);
  EXPECT_LT(stale.reliability, 0.05);
  const VisionParams next = visionParamsForAisle(pipe.params(), 1.0, NavLine::Right);
  EXPECT_DOUBLE_EQ(next.expected_width, 1.0);
  EXPECT_EQ(next.nav_line, NavLine::Right);
  EXPECT_EQ(next.canny_low, pipe.params().canny_low);  // everything else kept
  pipe.setParams(next);
  const VisionResult fresh = pipe.process(img);
  ASSERT_TRUE(fresh.valid) << fresh.reason;
  EXPECT_GT(fresh.reliability, 0.8);
  EXPECT_NEAR(fresh.aisle_width, 1.0, 0.05);
  // The line reported is the announced one: the right line lies 1/3 of the width right of
  // the centre, the robot drives the left one, 1/3 of the width left of it.
  EXPECT_NEAR(fresh.lateral_offset, a.width / 3, 0.03);
  // An aisle always has a width; 0 would mean "unknown" to the vision.
  for (double w : {0.0, -1.0, std::nan(""), 6.0})
    EXPECT_THROW(visionParamsForAisle(VisionParams{}, w, NavLine::Left), std::invalid_argument) << w;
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

// --- Lens distortion -------------------------------------------------------------------

namespace {

CameraModel withDistortion(DistortionModel model, std::vector<double> D) {
  CameraModel cam;
  cam.distortion_model = model;
  cam.D = std::move(D);
  return cam;
}

// Raw pixel -> the ideal (pinhole) pixel whose ray lands on it, for the camera's lens.
std::vector<cv::Point2f> idealFromRaw(const CameraModel& cam, const std::vector<cv::Point2f>& raw) {
  const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  std::vector<cv::Point2f> ideal;
  if (cam.distortion_model == DistortionModel::Equidistant)
    cv::fisheye::undistortPoints(raw, ideal, K, cam.D, cv::noArray(), K);
  else
    cv::undistortPoints(raw, ideal, K, cam.D, cv::noArray(), K,
                        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  return ideal;
}

// Ideal pixels -> raw pixels through the forward lens model (to check the inverse above).
std::vector<cv::Point2f> rawFromIdeal(const CameraModel& cam, const std::vector<cv::Point2f>& ideal) {
  const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  std::vector<cv::Point3f> rays;
  for (const auto& p : ideal)
    rays.emplace_back(static_cast<float>((p.x - cam.cx) / cam.fx), static_cast<float>((p.y - cam.cy) / cam.fy), 1.f);
  std::vector<cv::Point2f> raw;
  const cv::Vec3d zero(0, 0, 0);
  if (cam.distortion_model == DistortionModel::Equidistant)
    cv::fisheye::projectPoints(rays, raw, zero, zero, K, cam.D);
  else
    cv::projectPoints(rays, zero, zero, K, cam.D, raw);
  return raw;
}

// The frame a camera with `lens` would see: the aisle is ray cast through the ideal
// pinhole on a canvas padded so that every raw pixel's ray is inside it, then resampled
// at the ideal position of each raw pixel. `ideal` receives the pinhole frame of the same
// rendering (same noise), i.e. the exact rectified image.
cv::Mat renderDistorted(const CameraModel& lens, const SyntheticAisle& a, cv::Mat* ideal, double* inverse_err_px) {
  const int pad = 200;
  CameraModel big = lens;
  big.distortion_model = DistortionModel::None;
  big.D.clear();
  big.width += 2 * pad;
  big.height += 2 * pad;
  big.cx += pad;
  big.cy += pad;
  const cv::Mat canvas = renderSyntheticAisle(big, a);
  *ideal = canvas(cv::Rect(pad, pad, lens.width, lens.height)).clone();
  std::vector<cv::Point2f> raw;
  for (int v = 0; v < lens.height; ++v)
    for (int u = 0; u < lens.width; ++u) raw.emplace_back(static_cast<float>(u), static_cast<float>(v));
  const std::vector<cv::Point2f> id = idealFromRaw(lens, raw);
  cv::Mat mx(lens.height, lens.width, CV_32F), my(lens.height, lens.width, CV_32F);
  for (int v = 0; v < lens.height; ++v)
    for (int u = 0; u < lens.width; ++u) {
      const cv::Point2f& p = id[static_cast<size_t>(v) * lens.width + u];
      mx.at<float>(v, u) = p.x + pad;
      my.at<float>(v, u) = p.y + pad;
    }
  // How well the iterative inverse inverts the lens, on a sparse grid.
  std::vector<cv::Point2f> sub_raw, sub_id;
  for (size_t i = 0; i < raw.size(); i += 97) {
    sub_raw.push_back(raw[i]);
    sub_id.push_back(id[i]);
  }
  const std::vector<cv::Point2f> back = rawFromIdeal(lens, sub_id);
  double err = 0;
  for (size_t i = 0; i < back.size(); ++i) err = std::max<double>(err, cv::norm(back[i] - sub_raw[i]));
  *inverse_err_px = err;
  cv::Mat out;
  cv::remap(canvas, out, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace

class VisionDistortion : public ::testing::TestWithParam<std::tuple<DistortionModel, std::vector<double>>> {};

TEST_P(VisionDistortion, UndistortedFrameRecoversPinholeGeometry) {
  // Known answer by construction: a distorted frame, undistorted by the pipeline, must
  // give the numbers of the exact pinhole frame; read as a pinhole it must not.
  const auto& [model, D] = GetParam();
  const CameraModel lens = withDistortion(model, D);
  ASSERT_NO_THROW(lens.validate());
  ASSERT_TRUE(lens.hasDistortion());
  const CameraModel pinhole;  // same K and mounting, no distortion
  for (const auto& [robot_y, yaw_deg] : {std::pair{0.15, 3.0}, std::pair{-0.2, -5.0}}) {
    SyntheticAisle a;
    a.robot_y = robot_y;
    a.robot_yaw = yaw_deg * kDeg;
    cv::Mat ideal;
    double inverse_err = 0;
    const cv::Mat raw = renderDistorted(lens, a, &ideal, &inverse_err);
    ASSERT_LT(inverse_err, 0.01) << "the test's inverse lens map is not exact";
    VisionPipeline with(VisionParams{}, lens), ref(VisionParams{}, pinhole), ignoring(VisionParams{}, pinhole);
    EXPECT_TRUE(with.undistorts());
    EXPECT_FALSE(ignoring.undistorts());
    const VisionResult r_ref = ref.process(ideal);
    const VisionResult r_with = with.process(raw);
    const VisionResult r_ign = ignoring.process(raw);
    ASSERT_TRUE(r_ref.valid) << r_ref.reason;
    ASSERT_TRUE(r_with.valid) << r_with.reason;
    const double yaw_err = std::abs(r_with.yaw - r_ref.yaw) / kDeg;
    const double off_err = std::abs(r_with.lateral_offset - r_ref.lateral_offset);
    const double width_err = std::abs(r_with.aisle_width - r_ref.aisle_width);
    // Measured here: at most 0.04 deg, 1.8 mm, 1.8 mm (two resamplings blur the edges).
    constexpr double kYawTol = 0.1, kOffTol = 0.003, kWidthTol = 0.005;
    EXPECT_LT(yaw_err, kYawTol) << "deg";
    EXPECT_LT(off_err, kOffTol) << "m";
    EXPECT_LT(width_err, kWidthTol) << "m";
    // The pinhole truth is met as well as on the exact frame.
    const Expected e = expected(a, NavLine::Left, VisionParams{}.nav_fraction, VisionParams{}.lookahead);
    EXPECT_NEAR(r_with.lateral_offset, e.lateral, 0.02);
    EXPECT_NEAR(r_with.yaw_lookahead / kDeg, e.yaw_lookahead / kDeg, 0.5);
    EXPECT_GT(r_with.timings.undistort, 0.0);
    EXPECT_EQ(r_ref.timings.undistort, 0.0);
    // Ignoring the lens: either no valid measurement, or a clearly worse one (measured
    // here: yaw 0.46-2.5 deg, width 8-11 cm off).
    if (r_ign.valid) {
      const double ign_yaw = std::abs(r_ign.yaw - r_ref.yaw) / kDeg;
      const double ign_width = std::abs(r_ign.aisle_width - r_ref.aisle_width);
      EXPECT_GT(ign_yaw, 3 * kYawTol) << "deg";
      EXPECT_GT(ign_width, 10 * kWidthTol) << "m";
    }
    std::printf("[ %s y=%.2f yaw=%.0f ] honoured: yaw %.3f deg, offset %.4f m, width %.4f m; ignored: %s yaw %.3f deg, "
                "offset %.4f m, width %.4f m; remap %.3f ms\n",
                distortionModelName(model), robot_y, yaw_deg, yaw_err, off_err, width_err, r_ign.reason.c_str(),
                std::abs(r_ign.yaw - r_ref.yaw) / kDeg, std::abs(r_ign.lateral_offset - r_ref.lateral_offset),
                std::abs(r_ign.aisle_width - r_ref.aisle_width), r_with.timings.undistort);
    // The overlay is drawn on the rectified frame, at the camera's size.
    const cv::Mat overlay = with.renderOverlay(raw, r_with);
    EXPECT_EQ(overlay.size(), raw.size());
    EXPECT_EQ(overlay.type(), CV_8UC3);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Lenses, VisionDistortion,
    ::testing::Values(
        // A wide-angle barrel lens with some decentring.
        std::make_tuple(DistortionModel::PlumbBob, std::vector<double>{-0.25, 0.07, 0.001, -0.0015, 0.0}),
        // Barrel as a rational function (k1..k3 over k4..k6).
        std::make_tuple(DistortionModel::RationalPolynomial,
                        std::vector<double>{0.35, -0.05, 0.0008, 0.0005, 0.0, 0.6, -0.02, 0.0}),
        // Equidistant: r = f * theta (1 + k1 theta^2 + ...).
        std::make_tuple(DistortionModel::Equidistant, std::vector<double>{0.02, -0.01, 0.0, 0.0})),
    [](const ::testing::TestParamInfo<VisionDistortion::ParamType>& info) {
      return std::string(distortionModelName(std::get<0>(info.param)));
    });

TEST(CameraModel, ValidateRejectsBadDistortion) {
  auto message = [](const CameraModel& c) -> std::string {
    try {
      c.validate();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(CameraModel{}), "");
  EXPECT_EQ(message(withDistortion(DistortionModel::PlumbBob, {0.1, 0, 0, 0, 0})), "");
  EXPECT_EQ(message(withDistortion(DistortionModel::RationalPolynomial, std::vector<double>(8, 0.01))), "");
  EXPECT_EQ(message(withDistortion(DistortionModel::Equidistant, {0, 0, 0, 0})), "");
  // Wrong count for the model: the message names D, the model and the counts.
  const std::string m4 = message(withDistortion(DistortionModel::PlumbBob, {0.1, 0, 0, 0}));
  EXPECT_NE(m4.find("CameraModel.D"), std::string::npos) << m4;
  EXPECT_NE(m4.find("plumb_bob"), std::string::npos) << m4;
  EXPECT_NE(m4.find("4"), std::string::npos) << m4;
  EXPECT_NE(m4.find("5"), std::string::npos) << m4;
  EXPECT_NE(message(withDistortion(DistortionModel::PlumbBob, {})).find("CameraModel.D"), std::string::npos);
  EXPECT_NE(message(withDistortion(DistortionModel::RationalPolynomial, {0.1, 0, 0, 0, 0})).find("CameraModel.D"),
            std::string::npos);
  EXPECT_NE(message(withDistortion(DistortionModel::Equidistant, {0.1, 0, 0, 0, 0})).find("CameraModel.D"),
            std::string::npos);
  EXPECT_NE(message(withDistortion(DistortionModel::None, {0.0, 0, 0, 0, 0})).find("CameraModel.D"),
            std::string::npos);
  // Non-finite coefficients: the message names the entry.
  EXPECT_NE(message(withDistortion(DistortionModel::PlumbBob, {0.1, NAN, 0, 0, 0})).find("CameraModel.D[1]"),
            std::string::npos);
  EXPECT_NE(message(withDistortion(DistortionModel::PlumbBob, {0.1, 0, 0, 0, INFINITY})).find("CameraModel.D[4]"),
            std::string::npos);
  CameraModel bad_enum;
  bad_enum.distortion_model = static_cast<DistortionModel>(42);
  EXPECT_NE(message(bad_enum).find("CameraModel.distortion_model"), std::string::npos);
  // The pipeline refuses such a camera and keeps the one it had.
  VisionPipeline pipe(VisionParams{}, CameraModel{});
  EXPECT_THROW(pipe.setCamera(withDistortion(DistortionModel::PlumbBob, {0.1, NAN, 0, 0, 0})), std::invalid_argument);
  EXPECT_THROW(pipe.setCamera(withDistortion(DistortionModel::PlumbBob, {0.1, 0, 0})), std::invalid_argument);
  EXPECT_EQ(pipe.camera().distortion_model, DistortionModel::None);
  EXPECT_FALSE(pipe.undistorts());
  // Names round-trip as in camera_info.
  for (DistortionModel m : {DistortionModel::None, DistortionModel::PlumbBob, DistortionModel::RationalPolynomial,
                            DistortionModel::Equidistant})
    EXPECT_EQ(parseDistortionModel(distortionModelName(m)), m);
  EXPECT_EQ(parseDistortionModel(""), DistortionModel::None);
  EXPECT_FALSE(parseDistortionModel("fisheye").has_value());
  EXPECT_FALSE(parseDistortionModel("Plumb_Bob").has_value());
}

TEST(Vision, ZeroDistortionIsIdenticalToNone) {
  // All-zero coefficients are a pinhole: no remap, and bit-identical numbers to a camera
  // without distortion fields, including after switching away from a distorted camera.
  const CameraModel none;
  const CameraModel zero_pb = withDistortion(DistortionModel::PlumbBob, std::vector<double>(5, 0.0));
  const CameraModel zero_rp = withDistortion(DistortionModel::RationalPolynomial, std::vector<double>(8, 0.0));
  EXPECT_FALSE(zero_pb.hasDistortion());
  EXPECT_FALSE(zero_rp.hasDistortion());
  EXPECT_TRUE(withDistortion(DistortionModel::Equidistant, std::vector<double>(4, 0.0)).hasDistortion());
  VisionPipeline p_none(VisionParams{}, none), p_pb(VisionParams{}, zero_pb), p_rp(VisionParams{}, zero_rp);
  VisionPipeline p_switched(VisionParams{}, withDistortion(DistortionModel::PlumbBob, {-0.2, 0.05, 0, 0, 0}));
  EXPECT_TRUE(p_switched.undistorts());
  p_switched.setCamera(zero_pb);
  for (VisionPipeline* p : {&p_none, &p_pb, &p_rp, &p_switched}) EXPECT_FALSE(p->undistorts());
  for (double yaw_deg : {-4.0, 0.0, 5.0}) {
    SyntheticAisle a;
    a.robot_yaw = yaw_deg * kDeg;
    a.robot_y = -0.1;
    a.glare = yaw_deg > 0 ? 0.6 : 0.0;
    const cv::Mat img = renderSyntheticAisle(none, a);
    const VisionResult r0 = p_none.process(img);
    ASSERT_TRUE(r0.valid) << r0.reason;
    for (VisionPipeline* p : {&p_pb, &p_rp, &p_switched}) {
      const VisionResult r = p->process(img);
      EXPECT_EQ(r.timings.undistort, 0.0);
      EXPECT_EQ(r.valid, r0.valid);
      EXPECT_EQ(r.reason, r0.reason);
      // Exact equality on purpose: the same pixels must go through the same code.
      EXPECT_EQ(r.yaw, r0.yaw);
      EXPECT_EQ(r.yaw_line, r0.yaw_line);
      EXPECT_EQ(r.lateral_offset, r0.lateral_offset);
      EXPECT_EQ(r.lateral_offsets, r0.lateral_offsets);
      EXPECT_EQ(r.aisle_width, r0.aisle_width);
      EXPECT_EQ(r.width_variance, r0.width_variance);
      EXPECT_EQ(r.reliability_paper, r0.reliability_paper);
      EXPECT_EQ(r.reliability_improved, r0.reliability_improved);
      EXPECT_EQ(r.saturated_fraction, r0.saturated_fraction);
      EXPECT_EQ(r.gamma, r0.gamma);
      EXPECT_EQ(r.segments, r0.segments);
      EXPECT_EQ(r.left_edge, r0.left_edge);
      EXPECT_EQ(r.right_edge, r0.right_edge);
      EXPECT_EQ(cv::norm(p->renderOverlay(img, r), p_none.renderOverlay(img, r0), cv::NORM_INF), 0.0);
    }
  }
}

// ---- Speed levers (vision.def group "speed"): each against the full-resolution, whole-ROI
// search on images whose edges are known by construction.
namespace {
// The true floor/cage boundary of one side in the image: two floor points of the line
// y_aisle = +-width/2, moved into base_link, projected by the mounting's homography.
cv::Vec4d trueEdge(const CameraModel& cam, const SyntheticAisle& a, bool left) {
  const double c = std::cos(a.robot_yaw), s = std::sin(a.robot_yaw);
  const double ya = left ? 0.5 * a.width : -0.5 * a.width;
  const Eigen::Matrix3d H = cam.floorToImage();
  cv::Vec4d out;
  for (int k = 0; k < 2; ++k) {
    const double xa = k == 0 ? 1.0 : 3.0;
    const Eigen::Vector3d q = H * Eigen::Vector3d(c * xa + s * (ya - a.robot_y), -s * xa + c * (ya - a.robot_y), 1.0);
    out[2 * k] = q.x() / q.z();
    out[2 * k + 1] = q.y() / q.z();
  }
  return out;
}
// u of the (extended) line through a segment at image row v.
double uAtRow(const cv::Vec4d& l, double v) { return l[0] + (v - l[1]) * (l[2] - l[0]) / (l[3] - l[1]); }
double uAtRow(const cv::Vec4f& l, double v) { return uAtRow(cv::Vec4d(l[0], l[1], l[2], l[3]), v); }
// Largest horizontal distance between two edge lines over the rows an aisle edge spans in
// the default ROI (v 300..470: the lower part, where the edges are well apart).
double edgeGap(const cv::Vec4f& a, const cv::Vec4d& b) {
  double g = 0;
  for (double v : {300.0, 385.0, 470.0}) g = std::max(g, std::abs(uAtRow(a, v) - uAtRow(b, v)));
  return g;
}
double edgeGap(const cv::Vec4f& a, const cv::Vec4f& b) { return edgeGap(a, cv::Vec4d(b[0], b[1], b[2], b[3])); }
// Distance of p from the infinite line through a and b, px.
double pointToLine(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d d = b - a;
  return std::abs(d.x * (p.y - a.y) - d.y * (p.x - a.x)) / std::hypot(d.x, d.y);
}

VisionParams leversOff() {
  VisionParams p;
  p.decimation = 1;
  p.track_band_px = 0;
  return p;
}

std::vector<SyntheticAisle> leverPoses() {
  std::vector<SyntheticAisle> out;
  for (double width : {1.0, 1.4})
    for (double robot_y : {-0.2, 0.15})
      for (double yaw_deg : {-5.0, 0.0, 4.0}) {
        SyntheticAisle a;
        a.width = width;
        a.robot_y = robot_y;
        a.robot_yaw = yaw_deg * kDeg;
        a.seed = static_cast<unsigned>(out.size() + 3);
        out.push_back(a);
      }
  return out;
}
}  // namespace

TEST(VisionLevers, DecimatedSearchGivesTheFullResolutionEdges) {
  // Stated tolerance: decimation 2 with the refinement picks the same two boundaries as the
  // full-resolution search and lies within 1 px of the true boundary (the full-resolution
  // search itself is off by up to ~6 px on these frames: blur, Hough's quantisation), so it
  // is within the full-resolution search's own error + 1 px of that search's edge; the yaw
  // within 0.2 deg and the lateral offset within 2 cm (the sweep's tolerance) of the
  // full-resolution search's.
  CameraModel cam;
  VisionParams p = leversOff();
  p.decimation = 2;
  double gap_fast = 0, gap_full = 0;
  int n = 0;
  for (const SyntheticAisle& a : leverPoses()) {
    const cv::Mat img = renderSyntheticAisle(cam, a);
    VisionPipeline full(leversOff(), cam), fast(p, cam);
    const VisionResult rf = full.process(img), rd = fast.process(img);
    SCOPED_TRACE("width " + std::to_string(a.width) + " y " + std::to_string(a.robot_y) + " yaw " +
                 std::to_string(a.robot_yaw / kDeg));
    ASSERT_TRUE(rf.valid) << rf.reason;
    ASSERT_TRUE(rd.valid) << rd.reason;
    EXPECT_EQ(rd.refined_edges, 2);
    EXPECT_EQ(rf.refined_edges, 0);
    const cv::Vec4d tl = trueEdge(cam, a, true), tr = trueEdge(cam, a, false);
    EXPECT_LT(edgeGap(rd.left_edge, tl), 1.0);
    EXPECT_LT(edgeGap(rd.right_edge, tr), 1.0);
    EXPECT_LT(edgeGap(rd.left_edge, rf.left_edge), edgeGap(rf.left_edge, tl) + 1.0);
    EXPECT_LT(edgeGap(rd.right_edge, rf.right_edge), edgeGap(rf.right_edge, tr) + 1.0);
    EXPECT_NEAR(rd.yaw_line / kDeg, rf.yaw_line / kDeg, 0.2);
    EXPECT_NEAR(rd.yaw / kDeg, rf.yaw / kDeg, 0.2);
    EXPECT_NEAR(rd.lateral_offset, rf.lateral_offset, 0.02);
    EXPECT_NEAR(rd.aisle_width, rf.aisle_width, 0.03);
    gap_fast += edgeGap(rd.left_edge, tl) + edgeGap(rd.right_edge, tr);
    gap_full += edgeGap(rf.left_edge, tl) + edgeGap(rf.right_edge, tr);
    n += 2;
  }
  // On average the refined edges are no further from the truth than the full-resolution ones.
  EXPECT_LE(gap_fast / n, gap_full / n);
}

TEST(VisionLevers, RefinementMovesTheDecimatedEdgesOntoTheBoundary) {
  // The decimated Hough segments (reported in full-image px) are good to about a decimated
  // px; the refinement puts the chosen edges on the boundary: within 0.6 px on average, and
  // closer than the best decimated segment on that side.
  CameraModel cam;
  VisionParams p = leversOff();
  p.decimation = 2;
  double refined = 0, coarse = 0;
  int n = 0;
  for (const SyntheticAisle& a : leverPoses()) {
    VisionPipeline fast(p, cam);
    const VisionResult r = fast.process(renderSyntheticAisle(cam, a));
    ASSERT_TRUE(r.valid) << r.reason;
    ASSERT_EQ(r.refined_edges, 2);
    for (bool left : {true, false}) {
      const cv::Vec4d t = trueEdge(cam, a, left);
      refined += edgeGap(left ? r.left_edge : r.right_edge, t);
      // The decimated Hough segment closest to the true edge.
      double best = 1e9;
      for (const cv::Vec4f& s : r.segments)
        if (std::abs(s[3] - s[1]) > 20) best = std::min(best, edgeGap(s, t));
      coarse += best;
      ++n;
    }
  }
  EXPECT_LT(refined / n, 0.6);
  EXPECT_GT(coarse / n, refined / n);
}

TEST(VisionLevers, BandSearchGivesTheWholeRoiEdges) {
  // A sequence of small moves (2 cm, 0.5 deg a frame): after the first frame every frame is
  // found in the bands, with the same edges as a fresh whole-ROI search (within 1 px) and
  // the same yaw (0.2 deg) and offset (1 cm). Both with and without decimation.
  CameraModel cam;
  for (int dec : {1, 2}) {
    VisionParams p = leversOff();
    p.decimation = dec;
    p.track_band_px = 24;
    VisionParams ref = leversOff();
    ref.decimation = dec;
    VisionPipeline band(p, cam);
    for (int i = 0; i < 8; ++i) {
      SyntheticAisle a;
      a.robot_y = -0.1 + 0.02 * i;
      a.robot_yaw = (-2.0 + 0.5 * i) * kDeg;
      a.seed = i + 1;
      const cv::Mat img = renderSyntheticAisle(cam, a);
      VisionPipeline whole(ref, cam);
      const VisionResult rb = band.process(img), rw = whole.process(img);
      SCOPED_TRACE("decimation " + std::to_string(dec) + " frame " + std::to_string(i));
      ASSERT_TRUE(rb.valid) << rb.reason;
      ASSERT_TRUE(rw.valid) << rw.reason;
      EXPECT_EQ(rb.band_search, i > 0);
      EXPECT_EQ(rb.tracked, i > 0);
      EXPECT_FALSE(rw.band_search);
      EXPECT_LT(edgeGap(rb.left_edge, rw.left_edge), 1.0);
      EXPECT_LT(edgeGap(rb.right_edge, rw.right_edge), 1.0);
      EXPECT_NEAR(rb.yaw / kDeg, rw.yaw / kDeg, 0.2);
      EXPECT_NEAR(rb.lateral_offset, rw.lateral_offset, 0.01);
    }
  }
}

TEST(VisionLevers, BandMissFallsBackToTheWholeRoi) {
  // The robot jumps 40 cm sideways and 12 deg between two frames: both edges leave their
  // bands (checked below), so the band search finds no valid pair; the same frame is then
  // searched over the whole ROI and gives the fresh search's answer. Without the fallback
  // this frame would come out invalid.
  CameraModel cam;
  VisionParams p = leversOff();
  p.track_band_px = 24;
  for (int dec : {1, 2}) {
    p.decimation = dec;
    VisionParams ref = leversOff();
    ref.decimation = dec;
    SyntheticAisle a, b;
    a.robot_y = -0.2;
    a.robot_yaw = -6.0 * kDeg;
    b.robot_y = 0.2;
    b.robot_yaw = 6.0 * kDeg;
    b.seed = 7;
    ASSERT_GT(edgeGap(cv::Vec4f(trueEdge(cam, a, true)), trueEdge(cam, b, true)), 4 * p.track_band_px);
    ASSERT_GT(edgeGap(cv::Vec4f(trueEdge(cam, a, false)), trueEdge(cam, b, false)), 4 * p.track_band_px);
    VisionPipeline band(p, cam), whole(ref, cam);
    ASSERT_TRUE(band.process(renderSyntheticAisle(cam, a)).valid);
    const cv::Mat img = renderSyntheticAisle(cam, b);
    const VisionResult rb = band.process(img), rw = whole.process(img);
    ASSERT_TRUE(rw.valid) << rw.reason;
    EXPECT_TRUE(rb.band_search);
    EXPECT_FALSE(rb.tracked);
    ASSERT_TRUE(rb.valid) << rb.reason;
    EXPECT_LT(edgeGap(rb.left_edge, rw.left_edge), 0.01);
    EXPECT_LT(edgeGap(rb.right_edge, rw.right_edge), 0.01);
    EXPECT_NEAR(rb.yaw, rw.yaw, 1e-9);
    // The next frame is tracked from the fallback's edges.
    const VisionResult rn = band.process(img);
    EXPECT_TRUE(rn.tracked);
  }
}

TEST(VisionLevers, TrackIsForgottenAfterAnInvalidFrameAndOnReset) {
  CameraModel cam;
  VisionParams p;
  p.track_band_px = 24;
  VisionPipeline pipe(p, cam);
  SyntheticAisle a, blank;
  blank.draw_left = blank.draw_right = false;
  const cv::Mat img = renderSyntheticAisle(cam, a);
  EXPECT_FALSE(pipe.process(img).band_search);
  EXPECT_TRUE(pipe.process(img).tracked);
  const VisionResult rb = pipe.process(renderSyntheticAisle(cam, blank));
  EXPECT_TRUE(rb.band_search);
  EXPECT_FALSE(rb.valid);
  EXPECT_FALSE(pipe.process(img).band_search);  // no track after the invalid frame
  EXPECT_TRUE(pipe.process(img).band_search);
  pipe.resetTracking();
  EXPECT_FALSE(pipe.process(img).band_search);
  pipe.setParams(p);
  EXPECT_FALSE(pipe.process(img).band_search);
}

TEST(VisionLevers, PaperPresetSearchesTheWholeRoiAtFullResolution) {
  VisionParams base;
  base.decimation = 2;
  base.track_band_px = 10;
  const VisionParams paper = visionPreset(Variant::Paper, base), improved = visionPreset(Variant::Improved, base);
  EXPECT_EQ(paper.decimation, 1);
  EXPECT_EQ(paper.track_band_px, 0.0);
  EXPECT_EQ(improved.decimation, 2);
  EXPECT_EQ(improved.track_band_px, 10.0);
  // And a paper pipeline never refines or tracks.
  CameraModel cam;
  VisionPipeline pipe(visionPreset(Variant::Paper), cam);
  const cv::Mat img = renderSyntheticAisle(cam, SyntheticAisle{});
  for (int i = 0; i < 2; ++i) {
    const VisionResult r = pipe.process(img);
    ASSERT_TRUE(r.valid) << r.reason;
    EXPECT_EQ(r.refined_edges, 0);
    EXPECT_FALSE(r.band_search);
  }
}

TEST(VisionLevers, DecimatedSearchIsNotFooledByAnAliasedCageMesh) {
  // Both cage faces carry a fine wire mesh (vertical wires every 2.5 cm, horizontal every
  // 5 cm, 3 mm thick: the simulator's cage fronts), rendered antialiased (4 x 4 rays a
  // pixel), without and with the sun patch over the left edge. At 2-5 px a pitch, a mesh
  // shrunk by an area mean aliases into moire stripes whose edges form long segments
  // steeper than the true boundaries; the decimated search must take the true boundaries
  // all the same, as the full-resolution search does. Known answer: the true edges by
  // construction. Stated tolerances: the full-resolution search within its usual 6 px of
  // them (blur, Hough quantisation), the refined edges within 2 px and the yaw within
  // 0.3 deg of the truth.
  CameraModel cam;
  VisionParams p = leversOff();
  p.decimation = 2;
  const double poses[][2] = {{-0.2, -5.0}, {0.0, 0.0}, {0.2, 4.0}, {0.1, -2.0}, {-0.1, 3.0}, {0.15, 0.0}};
  int k = 0;
  for (const auto& pose : poses)
    for (double glare : {0.0, 0.8}) {
      SyntheticAisle a;
      a.robot_y = pose[0];
      a.robot_yaw = pose[1] * kDeg;
      a.glare = glare;
      a.cage_grey = 40;
      a.mesh_spacing = 0.025;
      a.supersample = 4;
      a.seed = static_cast<unsigned>(++k);
      const cv::Mat img = renderSyntheticAisle(cam, a);
      VisionPipeline full(leversOff(), cam), fast(p, cam);
      const VisionResult rf = full.process(img), rd = fast.process(img);
      SCOPED_TRACE("y " + std::to_string(a.robot_y) + " yaw " + std::to_string(pose[1]) + " glare " +
                   std::to_string(glare));
      ASSERT_TRUE(rf.valid) << rf.reason;
      ASSERT_TRUE(rd.valid) << rd.reason;
      const cv::Vec4d tl = trueEdge(cam, a, true), tr = trueEdge(cam, a, false);
      EXPECT_LT(edgeGap(rf.left_edge, tl), 6.0);
      EXPECT_LT(edgeGap(rf.right_edge, tr), 6.0);
      EXPECT_NEAR(rf.yaw_line / kDeg, pose[1], 0.3);
      EXPECT_EQ(rd.refined_edges, 2);
      // A frame the decimated search reads costs no full-resolution search.
      EXPECT_FALSE(rd.full_search);
      EXPECT_TRUE(rd.pair_consistent);
      EXPECT_LT(edgeGap(rd.left_edge, tl), 2.0);
      EXPECT_LT(edgeGap(rd.right_edge, tr), 2.0);
      EXPECT_NEAR(rd.yaw_line / kDeg, pose[1], 0.3);
    }
}

TEST(VisionLevers, DecimatedSearchKeepsLowContrastEdgesTheFullSearchFinds) {
  // Sharp floor/cage boundaries of low contrast (floor 170, cage 100-108 grey levels: a cage
  // face lit by the sun, a pale floor), gamma off. A step stays a step on a decimated image:
  // its gradient there is no larger than at full resolution, while the Canny thresholds are
  // d times larger there (against soft reflections, the test above). On these renders the
  // full search finds both edges down to 62 levels of contrast, the decimated search alone
  // neither edge below about 70 (no_edges or no_left_edge). The pipeline with decimation
  // must still find every boundary the full search finds, within 2 px of the truth: the
  // decimated search's miss sends the frame to the full-resolution search (full_search).
  CameraModel cam;
  VisionParams full = leversOff();
  full.gamma_enabled = false;
  VisionParams fast = full;
  fast.decimation = 2;
  int k = 0, full_searches = 0;
  for (int cage : {100, 104, 108})
    for (double robot_y : {-0.15, 0.1}) {
      SyntheticAisle a;
      a.cage_grey = cage;
      a.robot_y = robot_y;
      a.seed = static_cast<unsigned>(++k);
      const cv::Mat img = renderSyntheticAisle(cam, a);
      const VisionResult rf = VisionPipeline(full, cam).process(img), rd = VisionPipeline(fast, cam).process(img);
      SCOPED_TRACE("cage grey " + std::to_string(cage) + " y " + std::to_string(robot_y));
      ASSERT_TRUE(rf.valid) << rf.reason;
      ASSERT_TRUE(rd.valid) << rd.reason;
      EXPECT_TRUE(rd.pair_consistent);
      full_searches += rd.full_search;
      EXPECT_LT(edgeGap(rd.left_edge, trueEdge(cam, a, true)), 2.0);
      EXPECT_LT(edgeGap(rd.right_edge, trueEdge(cam, a, false)), 2.0);
    }
  // The decimated search alone reads the 70-level boundary (cage 100) but not the fainter ones.
  EXPECT_GE(full_searches, 4);
}

TEST(VisionLevers, DecimatedSearchIgnoresSlopesTheFullSearchIgnores) {
  // A soft bright streak on the floor (a lamp's reflection in a puddle): a Gaussian ridge
  // of 70 grey levels and sigma 4 px along a steep image line between the edges (rows
  // 280-480, a segment long enough for Hough), gamma off
  // so that the gradients are known by construction. At full resolution, after the 5 x 5
  // blur (sigma 1.1 px), its steepest Sobel response is about 8 x 70 / (4.15 sqrt(e)) = 82
  // (L1 norm up to ~90 at this slope), below canny_high = 120: Canny seeds no edge on it. On
  // the ROI shrunk 2 times the same ridge is 2 px wide and its Sobel response about 156:
  // with unscaled thresholds it became a long steep Hough segment, the most extreme left
  // hypothesis. The decimated search must see no more of it than the full search does, and
  // keep the true edges (within 2 px).
  CameraModel cam;
  SyntheticAisle a;
  a.robot_y = 0.0;
  cv::Mat img = renderSyntheticAisle(cam, a);
  const cv::Point2d p0(300, 470), p1(330, 200);
  const double amp = 70, sigma = 4;
  // Rows 280-480, faded in over the first 60 rows (1 grey level a row: no edge of its own).
  for (int v = 280; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) {
      const double d = pointToLine(cv::Point2d(u, v), p0, p1);
      const double fade = std::min(1.0, (v - 280) / 60.0);
      const int add = static_cast<int>(std::lround(fade * amp * std::exp(-0.5 * d * d / (sigma * sigma))));
      cv::Vec3b& px = img.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) px[c] = cv::saturate_cast<uchar>(px[c] + add);
    }
  VisionParams full = leversOff();
  full.gamma_enabled = false;
  VisionParams fast = full;
  fast.decimation = 2;
  auto onRidge = [&](const VisionResult& r) {
    int n = 0;
    for (const cv::Vec4f& s : r.segments)
      n += pointToLine(cv::Point2d(s[0], s[1]), p0, p1) < 3 * sigma && pointToLine(cv::Point2d(s[2], s[3]), p0, p1) < 3 * sigma;
    return n;
  };
  const VisionResult rf = VisionPipeline(full, cam).process(img), rd = VisionPipeline(fast, cam).process(img);
  ASSERT_TRUE(rf.valid) << rf.reason;
  ASSERT_TRUE(rd.valid) << rd.reason;
  auto list = [](const VisionResult& r) {
    std::string out;
    for (const cv::Vec4f& s : r.segments)
      out += " (" + std::to_string(s[0]) + "," + std::to_string(s[1]) + ")-(" + std::to_string(s[2]) + "," +
             std::to_string(s[3]) + ")";
    return out;
  };
  EXPECT_EQ(onRidge(rf), 0) << list(rf);
  EXPECT_EQ(onRidge(rd), 0) << list(rd);
  EXPECT_LT(edgeGap(rd.left_edge, trueEdge(cam, a, true)), 2.0);
  EXPECT_LT(edgeGap(rd.right_edge, trueEdge(cam, a, false)), 2.0);
}
