/**
 * @file vision.h
 * @brief Aisle-edge vision (paper Sec. III-A/B, eq. 3-4, 6-10): ROI, adaptive gamma,
 *        Canny + probabilistic Hough, extreme-slope aisle edges, navigation lines one
 *        fraction of the aisle width in from each edge, bird's-eye geometry, visual yaw,
 *        lateral offset and reliability.
 *
 * ROS-free (OpenCV + Eigen). Geometry in `base_link` on the floor plane (x forward,
 * y left; m, rad); pixels in the input image (u right, v down). Signs per
 * doc/CONVENTIONS.md: yaw = robot heading minus the target direction (positive: the
 * robot points left of the target); lateral offset positive when the robot is left of
 * the navigation line.
 *
 * Input image and lens distortion: process() takes either
 * - the raw (distorted) camera image with the camera's distortion in CameraModel
 *   (distortion_model + D, as in its camera_info): the pipeline undistorts every frame
 *   onto the same K before anything else, so the ROI, the edges, the homography and the
 *   bird's-eye view all live in the rectified image; or
 * - an already rectified image (image_proc's image_rect) with no distortion
 *   (DistortionModel::None, or all-zero D): no undistortion is done, at no cost.
 * Giving a rectified image together with the raw camera_info's non-zero D undistorts
 * twice; giving a raw distorted image with zero D measures on bent edges.
 *
 * Thread safety: a VisionPipeline is not re-entrant; callers serialise process() and
 * the setters (the nodelet does so under its mutex).
 */
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "composite_nav/camera_model.h"

namespace composite_nav {

enum class NavLine { Left = 0, Right = 1 };
/** Which visual yaw feeds the fusion: towards the look-ahead point (commensurable with
 *  the laser's eq. 5; default) or the paper's eq. 7 (line direction only). */
enum class YawMode { LookAhead = 0, Line = 1 };
/** Which reliability is reported in VisionResult::reliability. */
enum class VisionReliabilityModel { Paper = 0, Improved = 1 };

/**
 * Tunables of the vision stage. The defaults here mirror cfg/Vision.cfg, which is the
 * source of truth at run time (the nodelet copies every field from the reconfigure
 * config; test/python/test_cfg_defaults.py checks that the two agree).
 */
struct VisionParams {
  // Region of interest, as fractions of the image size.
  double roi_top = 0.20;
  double roi_bottom = 1.0;
  double roi_left = 0.0;
  double roi_right = 1.0;
  // Adaptive gamma (eq. 3-4), clamped to [gamma_min, gamma_max].
  bool gamma_enabled = true;
  double gamma_min = 0.2;
  double gamma_max = 5.0;
  int blur_kernel = 5;  ///< Gaussian blur before Canny, odd px; 0 or 1 disables
  // Canny.
  double canny_low = 40.0;
  double canny_high = 120.0;
  // Probabilistic Hough.
  double hough_rho = 1.0;        ///< px
  double hough_theta_deg = 1.0;  ///< deg
  int hough_threshold = 40;      ///< accumulator votes
  double hough_min_length = 40;  ///< px
  double hough_max_gap = 10;     ///< px
  // Edge sanity filters.
  double min_angle_deg = 12.0;  ///< segment angle from the image horizontal, lower bound
  double max_angle_deg = 89.0;  ///< upper bound (vertical posts excluded by slope sign)
  double side_margin = 0.15;    ///< a left edge's lower end must lie left of (0.5+margin)*width
  double edge_merge_px = 6.0;   ///< segments this close to the chosen one join its fit
  /// Beyond the paper: choose the most extreme *consistent* pair (parallel on the floor,
  /// plausible width) among edge_candidates hypotheses per side. false = paper's rule.
  bool edge_pairing = true;
  int edge_candidates = 4;
  double max_edge_parallelism_deg = 6.0;
  double expected_width = 1.2;   ///< m, the farm's aisle width for pairing; 0 = unknown
  double width_tolerance = 0.25; ///< fraction of expected_width a consistent pair may deviate
  double min_aisle_width = 0.5;  ///< m, plausibility of the measured width
  double max_aisle_width = 2.5;  ///< m
  // Navigation lines and yaw.
  double nav_fraction = 1.0 / 3.0;  ///< distance of a nav line from its edge / aisle width
  NavLine nav_line = NavLine::Left;
  double lookahead = 1.5;  ///< m, distance of the look-ahead target along the line
  YawMode yaw_mode = YawMode::LookAhead;
  // Bird's-eye view used for the width-variance reliability (eq. 8-10).
  double bev_x_min = 0.8;        ///< m ahead of base_link
  double bev_x_max = 3.5;        ///< m
  double bev_y_half = 1.5;       ///< m to each side
  double bev_resolution = 0.02;  ///< m per BEV pixel
  double floor_tolerance = 45;   ///< grey levels: |I - floor median| below this is floor
  // Reliability.
  VisionReliabilityModel reliability_model = VisionReliabilityModel::Improved;
  double d_min = 0.002;    ///< m^2, width variance at or below which R_paper = 1 (doc/VISION.md)
  double d_max = 0.05;     ///< m^2, width variance at or above which R_paper = 0
  double saturation_level = 250;  ///< grey level counted as saturated
  double parallel_sigma_deg = 4.0;  ///< edge-parallelism scale of the improved cue
  double residual_min_px = 1.0;     ///< edge-fit RMS residual at or below which the fit cue is 1
  double residual_max_px = 4.0;     ///< at or above which it is 0

  /** Throws std::invalid_argument naming the first bad field. */
  void validate() const;
};

/** Per-stage wall time of the last process() call, ms (for the benchmark). `undistort` is
 *  the per-frame remap onto the rectified image, 0 when the camera has no distortion;
 *  `total` includes it. */
struct VisionTimings {
  double preprocess = 0, gamma = 0, canny = 0, hough = 0, select = 0, reliability = 0, total = 0;
  double undistort = 0;
};

/** A floor line in base_link: a point and a unit direction pointing forward (+x). */
struct FloorLine {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  Eigen::Vector2d dir = Eigen::Vector2d::UnitX();
};

/** Result of one frame. When valid is false, reason names the cause and the geometric
 *  fields hold whatever was measured before the failure (NaN where nothing was). */
struct VisionResult {
  bool valid = false;
  std::string reason = "not_processed";
  NavLine nav_line = NavLine::Left;
  double yaw = NAN;            ///< the yaw selected by yaw_mode, rad
  double yaw_line = NAN;       ///< eq. 7 heading error w.r.t. the line direction, rad
  double yaw_lookahead = NAN;  ///< heading error towards the look-ahead point, rad
  double lateral_offset = NAN;  ///< m, + robot left of the nav line
  /// Both navigation lines, indexed by NavLine (the route may switch lines per aisle
  /// without reconfiguring the vision stage).
  std::array<double, 2> lateral_offsets{{NAN, NAN}};
  std::array<double, 2> yaw_lookaheads{{NAN, NAN}};
  double aisle_width = NAN;     ///< m
  double reliability = 0;        ///< the one selected by reliability_model
  double reliability_paper = 0;  ///< eq. 8-10, sign fixed
  double reliability_improved = 0;
  double width_variance = NAN;      ///< D_V, m^2
  double saturated_fraction = NAN;  ///< of ROI pixels before gamma
  double edge_parallelism = NAN;    ///< rad
  double edge_residual = NAN;       ///< px
  double gamma = NAN;
  double roi_mean = NAN;  ///< mean grey level of the ROI before gamma
  int n_lines = 0;        ///< segments that passed the filters
  std::vector<cv::Vec4f> segments;  ///< all Hough segments (full-image px)
  cv::Vec4f left_edge{0, 0, 0, 0}, right_edge{0, 0, 0, 0};  ///< u1 v1 u2 v2
  cv::Vec4f left_nav{0, 0, 0, 0}, right_nav{0, 0, 0, 0};
  bool has_left_edge = false, has_right_edge = false;
  FloorLine left_edge_floor, right_edge_floor, nav_floor;
  cv::Rect roi;
  VisionTimings timings;
};

/** gamma = lg(0.5) / lg(mean / 255) (eq. 4), clamped to [gmin, gmax]; 1 for degenerate means. */
double adaptiveGamma(double mean, double gmin = 0.0, double gmax = 1e9);
/** 256-entry LUT of 255 * (i/255)^gamma (eq. 3 with k = 255). */
cv::Mat gammaLut(double gamma);
/** Paper's normalisation with the sign fixed: clamp((x_max - x) / (x_max - x_min), 0, 1). */
double normalizeDecreasing(double x, double x_min, double x_max);

/** The whole per-frame pipeline. */
class VisionPipeline {
 public:
  VisionPipeline(const VisionParams& params, const CameraModel& camera);

  /** Validates and replaces the parameters; takes effect on the next frame. */
  void setParams(const VisionParams& params);
  /**
   * Validates and replaces the camera; also resets the homography to the one it implies.
   * When the camera has distortion (CameraModel::hasDistortion) the undistortion maps are
   * computed here, once (640x480: about 1 ms, 5 ms for equidistant), and reused for every
   * frame.
   */
  void setCamera(const CameraModel& camera);
  /** Uses a measured floor homography (floor base_link -> rectified image px) instead of the
   *  mounting. With distortion it must map to undistorted pixels on the camera's K (as
   *  scripts/calibrate_floor measures it). */
  void setHomography(const Eigen::Matrix3d& H_img_from_floor);

  const VisionParams& params() const { return params_; }
  const CameraModel& camera() const { return camera_; }
  const Eigen::Matrix3d& homography() const { return H_img_from_floor_; }
  /** True when process() undistorts each frame (the camera has non-zero distortion). */
  bool undistorts() const { return undistort_; }

  /**
   * Processes one frame: 8-bit, 1 or 3 channels (BGR), size equal to the camera's; the raw
   * image when the camera has distortion, else a rectified one (see the file comment).
   * Every pixel quantity of the result (roi, segments, edges, nav lines) is in rectified
   * pixels. Never throws for image content; throws std::invalid_argument for a wrong type
   * or size.
   */
  VisionResult process(const cv::Mat& image);

  /** Debug overlay: ROI, all Hough segments, chosen edges, nav lines and the numbers.
   *  `image` is the frame given to process(); with distortion it is undistorted here too
   *  (one extra remap per overlay), so the drawing matches the rectified geometry. */
  cv::Mat renderOverlay(const cv::Mat& image, const VisionResult& result) const;

 private:
  VisionParams params_;
  CameraModel camera_;
  Eigen::Matrix3d H_img_from_floor_;
  Eigen::Matrix3d H_floor_from_img_;
  // Undistortion maps (rectified pixel -> raw pixel), built in setCamera; empty and
  // unused when undistort_ is false.
  bool undistort_ = false;
  cv::Mat undist_map1_, undist_map2_;
  // Scratch buffers reused across frames (no allocation per frame after the first).
  cv::Mat gray_, rectified_, roi_gamma_, blurred_, edges_, bev_;
};

}  // namespace composite_nav
