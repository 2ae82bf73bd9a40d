/**
 * @file camera_model.h
 * @brief Pinhole camera (with optional lens distortion) mounted on the robot, and the
 *        floor homography it implies in the rectified image.
 *
 * ROS-free. Frames per doc/CONVENTIONS.md: `base_link` (x forward, y left, z up, origin
 * on the floor), `camera_link` at (cam_x, cam_y, cam_z) rotated by Ry(cam_pitch)*Rx(cam_roll)
 * (positive pitch = nose down), optical frame z forward, x right, y down. Units m, rad, px.
 */
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace composite_nav {

/**
 * Lens distortion models, named and ordered as in ROS sensor_msgs/CameraInfo
 * (sensor_msgs/distortion_models.h) and applied as OpenCV does:
 * - None: an ideal pinhole (or an already rectified image); D is empty.
 * - PlumbBob: D = (k1, k2, p1, p2, k3), 5 coefficients, radial + tangential
 *   (OpenCV's standard model).
 * - RationalPolynomial: D = (k1, k2, p1, p2, k3, k4, k5, k6), 8 coefficients
 *   (OpenCV's CALIB_RATIONAL_MODEL).
 * - Equidistant: D = (k1, k2, k3, k4), 4 coefficients (OpenCV's cv::fisheye model).
 * All coefficients are dimensionless: they act on normalised image coordinates
 * (x, y) = ((u - cx) / fx, (v - cy) / fy), not on pixels.
 */
enum class DistortionModel { None = 0, PlumbBob = 1, RationalPolynomial = 2, Equidistant = 3 };

/** The camera_info name of a model: "none" for None, else "plumb_bob", "rational_polynomial",
 *  "equidistant". */
const char* distortionModelName(DistortionModel model);

/** Parses a camera_info distortion_model string ("plumb_bob", "rational_polynomial",
 *  "equidistant"; "" and "none" give None). Empty for anything else (case-sensitive, as in ROS). */
std::optional<DistortionModel> parseDistortionModel(const std::string& name);

/** The number of coefficients D must hold for a model (0, 5, 8, 4). */
std::size_t distortionCoefficientCount(DistortionModel model);

/**
 * Intrinsics, lens distortion and the camera's mounting on base_link.
 *
 * fx, fy, cx, cy are those of the *rectified* image: with distortion, the vision pipeline
 * undistorts each frame onto the same K (see VisionPipeline), so the floor homography
 * (floorToImage) and project() are always in rectified pixels. With DistortionModel::None
 * the image is taken as already rectified (or distortion-free).
 */
struct CameraModel {
  double fx = 554.3;  ///< focal length, px
  double fy = 554.3;  ///< focal length, px
  double cx = 319.5;  ///< principal point, px
  double cy = 239.5;  ///< principal point, px
  int width = 640;    ///< image width, px
  int height = 480;   ///< image height, px
  double cam_x = 0.20;      ///< camera_link position in base_link, m
  double cam_y = 0.0;       ///< m
  double cam_z = 0.50;      ///< height over the floor, m (> 0)
  double cam_pitch = 0.40;  ///< rad, positive looks down
  double cam_roll = 0.0;    ///< rad
  DistortionModel distortion_model = DistortionModel::None;  ///< how D is interpreted
  /// Distortion coefficients in camera_info D order for distortion_model (dimensionless);
  /// exactly distortionCoefficientCount(distortion_model) entries, all finite.
  std::vector<double> D;

  /**
   * Throws std::invalid_argument naming the bad field (non-finite, fx<=0, cam_z<=0, a D
   * entry that is not finite, a D whose length does not fit distortion_model, ...).
   */
  void validate() const;

  /** True when the image differs from its rectified version: plumb_bob or
   *  rational_polynomial with some non-zero coefficient (all zeros is a pinhole), or any
   *  equidistant model (r = f * theta is not a pinhole even with all-zero D). */
  bool hasDistortion() const;

  /** Rotation base_link <- optical frame (columns: optical axes in base_link). */
  Eigen::Matrix3d rotationBaseFromOptical() const;

  /** H mapping floor (x, y, 1) in base_link to rectified pixels (u, v, 1) up to scale
   *  (eq. 14-15). */
  Eigen::Matrix3d floorToImage() const;

  /** Projects a base_link point to rectified pixels (distortion not applied); empty when
   *  it lies behind the camera (Z <= 1e-6). */
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_base) const;
};

/**
 * Maps a pixel to the floor plane z = 0 of base_link through the inverse of H.
 * Empty when the pixel's ray does not hit the floor in front of the camera
 * (at or above the horizon).
 */
std::optional<Eigen::Vector2d> pixelToFloor(const Eigen::Matrix3d& H_floor_from_img,
                                            const Eigen::Vector2d& px);

}  // namespace composite_nav
