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

#include "composite_nav/params/table.h"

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
 * Tunables of the vision stage. Members, defaults and ranges come from the table
 * include/composite_nav/params/vision.def (with the shared geometry.def: nav_fraction and
 * lookahead, one definition for the vision and the fusion), which also generates
 * cfg/Vision.cfg, the vision nodelet's config mapping and the Python binding
 * (doc/PARAMETERS.md).
 */
struct VisionParams {
#define CN_PARAMS_TABLE "composite_nav/params/vision.def"
#define CN_PARAMS_SELF VisionParams
#include "composite_nav/params/struct_body.h"
  /** Every field within its table range, plus the relations between fields (roi_top <
   *  roi_bottom, the min/max pairs ordered, blur_kernel odd, the bird's-eye view at most
   *  4000 px a side and kMaxBevPixels in all: what a config may cost per frame). Throws
   *  std::invalid_argument naming the first bad field. */
  void validate() const;
  /** Largest bird's-eye view validate() accepts, px. The cost scales with the area: 3975 x
   *  4000 px were seen to cost 0.2 s a frame, so by area this allows about 13 ms; the
   *  default view is 135 x 150 px. */
  static constexpr long long kMaxBevPixels = 1000000;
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
  /// The search ran first in the bands around the last frame's edges (track_band_px > 0 and
  /// the last frame valid).
  bool band_search = false;
  /// The result comes from that band search; false when the whole ROI was searched (no
  /// track, lever off, or the band search gave no valid result: the fallback).
  bool tracked = false;
  /// Chosen edges (0-2) moved onto the full-resolution ROI after a decimated search.
  int refined_edges = 0;
  /// Edge pairing found a pair that is parallel on the floor within max_edge_parallelism_deg
  /// and of a plausible width (within width_tolerance of expected_width when that is set);
  /// false: no such pair, the extreme pair was kept (or pairing is off).
  bool pair_consistent = false;
  /// The decimated search (decimation > 1) gave no consistent pair and the whole ROI was
  /// searched again at full resolution on the same frame: the result is that search's.
  bool full_search = false;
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
   *
   * Speed levers (vision.def, group "speed"; both off in the paper preset):
   * - decimation d > 1: gamma, Canny and Hough run on the ROI shrunk d times (area mean),
   *   with Canny's thresholds multiplied by d (the same grey-level slope per full-resolution
   *   px), Hough's votes, minimum length and gap divided by d, the blur kernel by d, and
   *   d^2 x edge_candidates hypotheses per side for the pairing; the two chosen edges are
   *   then refined on the full-resolution grey ROI (refined_edges; an edge whose refinement
   *   is supported on less than half of its rows stays as found), and the bird's-eye view
   *   is sampled from the shrunk gamma-corrected ROI.
   * - track_band_px > 0: state across frames. After a valid frame, the next one's Hough
   *   sees only the edge pixels within that distance of the two edges; when that gives no
   *   valid result, the whole ROI is searched on the same frame (band_search, tracked).
   *   The track is forgotten on an invalid frame, setParams, setCamera, setHomography and
   *   resetTracking. With edge_pairing, a band result counts only with a consistent pair
   *   (pair_consistent).
   * - Full-resolution fallback: when the decimated search (decimation > 1) ends without a
   *   valid result or, with edge pairing, without a consistent pair, the whole ROI is searched
   *   again at full resolution on the same frame, as with both levers off (full_search); its
   *   result is the frame's.
   */
  VisionResult process(const cv::Mat& image);

  /** Forgets the last frame's edges: the next process() searches the whole ROI. */
  void resetTracking() { have_track_ = false; }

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
  // Hough, edge selection, floor geometry and reliability on one edge map (the search map's
  // size) of the ROI `roi` (full-resolution grey); fills `out` from the segments on.
  void analyse(const cv::Mat& edge_map, const cv::Mat& roi, int dec, VisionResult* out);

  // Scratch buffers reused across frames (no allocation per frame after the first).
  cv::Mat gray_, rectified_, sat_, small_, roi_gamma_, blurred_, edges_, edges_band_, bev_;
  std::vector<cv::Vec4i> lines_;
  std::vector<unsigned char> ref_samples_;
  std::vector<int> row_centre_;
  std::vector<double> widths_;
  // Gamma LUT of the last frame's gamma (rebuilt only when the gamma changes).
  cv::Mat lut_;
  double lut_gamma_ = 0;
  // Bird's-eye view remap tables for the decimated path, valid for bev_map_H_.
  cv::Mat bev_map1_, bev_map2_;
  cv::Matx33d bev_map_H_;
  // The last valid frame's edges (full image px) for the band search.
  bool have_track_ = false;
  std::array<cv::Vec4f, 2> track_{};
};

}  // namespace composite_nav
