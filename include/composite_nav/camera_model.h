/**
 * @file camera_model.h
 * @brief Pinhole camera mounted on the robot, and the floor homography it implies.
 *
 * ROS-free. Frames per doc/CONVENTIONS.md: `base_link` (x forward, y left, z up, origin
 * on the floor), `camera_link` at (cam_x, cam_y, cam_z) rotated by Ry(cam_pitch)*Rx(cam_roll)
 * (positive pitch = nose down), optical frame z forward, x right, y down. Units m, rad, px.
 */
#pragma once

#include <Eigen/Core>
#include <optional>

namespace composite_nav {

/** Intrinsics (no distortion: rectify first) and the camera's mounting on base_link. */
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

  /** Throws std::invalid_argument naming the bad field (non-finite, fx<=0, cam_z<=0, ...). */
  void validate() const;

  /** Rotation base_link <- optical frame (columns: optical axes in base_link). */
  Eigen::Matrix3d rotationBaseFromOptical() const;

  /** H mapping floor (x, y, 1) in base_link to pixels (u, v, 1) up to scale (eq. 14-15). */
  Eigen::Matrix3d floorToImage() const;

  /** Projects a base_link point; empty when it lies behind the camera (Z <= 1e-6). */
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
