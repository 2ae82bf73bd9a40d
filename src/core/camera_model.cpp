#include "composite_nav/camera_model.h"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>
#include <string>

namespace composite_nav {

namespace {
void requireFinite(double v, const char* name) {
  if (!std::isfinite(v)) throw std::invalid_argument(std::string("CameraModel.") + name + " is not finite");
}
}  // namespace

const char* distortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::None: return "none";
    case DistortionModel::PlumbBob: return "plumb_bob";
    case DistortionModel::RationalPolynomial: return "rational_polynomial";
    case DistortionModel::Equidistant: return "equidistant";
  }
  return "unknown";
}

std::optional<DistortionModel> parseDistortionModel(const std::string& name) {
  // camera_info leaves the field empty for a camera without a distortion calibration.
  if (name.empty() || name == "none") return DistortionModel::None;
  if (name == "plumb_bob") return DistortionModel::PlumbBob;
  if (name == "rational_polynomial") return DistortionModel::RationalPolynomial;
  if (name == "equidistant") return DistortionModel::Equidistant;
  return std::nullopt;
}

std::size_t distortionCoefficientCount(DistortionModel model) {
  switch (model) {
    case DistortionModel::None: return 0;
    case DistortionModel::PlumbBob: return 5;
    case DistortionModel::RationalPolynomial: return 8;
    case DistortionModel::Equidistant: return 4;
  }
  return 0;
}

bool CameraModel::hasDistortion() const {
  if (distortion_model == DistortionModel::None) return false;
  // An equidistant lens maps the ray angle linearly to the image radius even with zero
  // coefficients, which is not a pinhole: it always needs undistorting.
  if (distortion_model == DistortionModel::Equidistant) return true;
  for (double d : D)
    if (d != 0.0) return true;
  return false;
}

void CameraModel::validate() const {
  requireFinite(fx, "fx");
  requireFinite(fy, "fy");
  requireFinite(cx, "cx");
  requireFinite(cy, "cy");
  requireFinite(cam_x, "cam_x");
  requireFinite(cam_y, "cam_y");
  requireFinite(cam_z, "cam_z");
  requireFinite(cam_pitch, "cam_pitch");
  requireFinite(cam_roll, "cam_roll");
  if (fx <= 0 || fy <= 0) throw std::invalid_argument("CameraModel: fx and fy must be > 0");
  if (width <= 0 || height <= 0) throw std::invalid_argument("CameraModel: width and height must be > 0");
  if (cam_z <= 0) throw std::invalid_argument("CameraModel.cam_z must be > 0 (camera above the floor)");
  if (std::abs(cam_pitch) >= M_PI / 2) throw std::invalid_argument("CameraModel.cam_pitch must be in (-pi/2, pi/2)");
  const std::size_t n = distortionCoefficientCount(distortion_model);
  if (n == 0 && distortion_model != DistortionModel::None)
    throw std::invalid_argument("CameraModel.distortion_model is not a known model");
  if (D.size() != n)
    throw std::invalid_argument("CameraModel.D has " + std::to_string(D.size()) + " coefficients, distortion_model " +
                                distortionModelName(distortion_model) + " needs " + std::to_string(n));
  for (std::size_t i = 0; i < D.size(); ++i)
    if (!std::isfinite(D[i])) throw std::invalid_argument("CameraModel.D[" + std::to_string(i) + "] is not finite");
}

Eigen::Matrix3d CameraModel::rotationBaseFromOptical() const {
  const Eigen::Matrix3d R_base_cam =
      (Eigen::AngleAxisd(cam_pitch, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(cam_roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  // Columns: the optical x (right), y (down), z (forward) axes in camera_link.
  Eigen::Matrix3d R_cam_opt;
  R_cam_opt << 0, 0, 1,
              -1, 0, 0,
               0, -1, 0;
  return R_base_cam * R_cam_opt;
}

Eigen::Matrix3d CameraModel::floorToImage() const {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  const Eigen::Matrix3d R_opt_base = rotationBaseFromOptical().transpose();
  const Eigen::Vector3d t(cam_x, cam_y, cam_z);
  // p_opt = R_opt_base * (p_base - t); for p_base = (x, y, 0): [r1 r2 -R t] [x y 1]^T.
  Eigen::Matrix3d M;
  M.col(0) = R_opt_base.col(0);
  M.col(1) = R_opt_base.col(1);
  M.col(2) = -R_opt_base * t;
  return K * M;
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& p_base) const {
  const Eigen::Vector3d p = rotationBaseFromOptical().transpose() * (p_base - Eigen::Vector3d(cam_x, cam_y, cam_z));
  if (p.z() <= 1e-6) return std::nullopt;
  return Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
}

std::optional<Eigen::Vector2d> pixelToFloor(const Eigen::Matrix3d& H_floor_from_img, const Eigen::Vector2d& px) {
  const Eigen::Vector3d q = H_floor_from_img * Eigen::Vector3d(px.x(), px.y(), 1.0);
  // With H = K[r1 r2 -Rt], the third homogeneous coordinate of the inverse is positive
  // exactly for pixels whose ray meets the floor in front of the camera; the sign is
  // fixed by normalising H so that this holds (see VisionPipeline::setHomography).
  if (q.z() <= 1e-9) return std::nullopt;
  return Eigen::Vector2d(q.x() / q.z(), q.y() / q.z());
}

}  // namespace composite_nav
