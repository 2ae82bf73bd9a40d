#include "composite_nav/synthetic_aisle.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace composite_nav {

cv::Mat renderSyntheticAisle(const CameraModel& cam, const SyntheticAisle& a) {
  cam.validate();
  cv::Mat img(cam.height, cam.width, CV_8UC3);
  const Eigen::Matrix3d R_bo = cam.rotationBaseFromOptical();
  const Eigen::Vector3d t(cam.cam_x, cam.cam_y, cam.cam_z);
  // Aisle frame: x along the aisle, y left, origin on the aisle centre line under the
  // robot. base_link -> aisle: rotate by robot_yaw, then shift by robot_y.
  const double c = std::cos(a.robot_yaw), s = std::sin(a.robot_yaw);
  auto toAisle = [&](const Eigen::Vector3d& pb) {
    return Eigen::Vector3d(c * pb.x() - s * pb.y(), s * pb.x() + c * pb.y() + a.robot_y, pb.z());
  };
  const Eigen::Vector3d o = toAisle(t);
  const double yl = 0.5 * a.width, yr = -0.5 * a.width;
  cv::RNG rng(a.seed);
  // Grey level seen along the ray through image point (u, v), before the noise.
  auto shade = [&](double u, double v) {
    const Eigen::Vector3d ray_opt((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
    const Eigen::Vector3d rb = R_bo * ray_opt;
    const Eigen::Vector3d d(c * rb.x() - s * rb.y(), s * rb.x() + c * rb.y(), rb.z());
    double grey = 30;  // far background / ceiling
    // Nearest hit among the floor and the two cage faces.
    double best = 1e18;
    if (d.z() < -1e-9) {
      const double tf = -o.z() / d.z();
      const double yf = o.y() + tf * d.y();
      const double xf = o.x() + tf * d.x();
      const bool inside = (!a.draw_left || yf <= yl) && (!a.draw_right || yf >= yr);
      if (inside && xf > -1.0) {
        best = tf;
        // Mild concrete texture so Canny sees some clutter.
        const double tex = 6.0 * std::sin(7.3 * xf) * std::sin(5.1 * yf);
        grey = a.floor_grey + tex;
        if (a.glare > 0) {
          // A sun patch on the floor near the left edge, 1.5-3 m ahead.
          const double dx = (xf - 2.2) / 0.9, dy = (yf - yl + 0.15) / 0.35;
          grey += a.glare * 200.0 * std::exp(-0.5 * (dx * dx + dy * dy));
        }
      }
    }
    for (int side = 0; side < 2; ++side) {
      if ((side == 0 && !a.draw_left) || (side == 1 && !a.draw_right)) continue;
      const double yw = side == 0 ? yl : yr;
      if (std::abs(d.y()) < 1e-12) continue;
      const double tw = (yw - o.y()) / d.y();
      if (tw <= 0 || tw >= best) continue;
      const double z = o.z() + tw * d.z();
      if (z < 0 || z > a.cage_height) continue;
      best = tw;
      const double xw = o.x() + tw * d.x();
      if (a.mesh_spacing > 0) {
        const bool wire = std::fmod(std::abs(xw), a.mesh_spacing) < a.mesh_wire ||
                          std::fmod(z, 2 * a.mesh_spacing) < a.mesh_wire;
        grey = z < a.mesh_base ? a.cage_grey + 20 : (wire ? a.mesh_grey : a.cage_grey);
      } else {
        // Wire mesh: darker bars every 0.25 m horizontally and 0.3 m vertically.
        const bool bar = std::fmod(std::abs(xw), 0.25) < 0.02 || std::fmod(z, 0.3) < 0.02;
        grey = a.cage_grey + (bar ? 25 : 0);
      }
      if (a.glare > 0 && side == 0) {
        const double dx = (xw - 2.2) / 1.2;
        grey += a.glare * 220.0 * std::exp(-0.5 * dx * dx);
      }
    }
    // Saturated per ray, as a sensor clips each part of the pixel's light.
    return a.supersample > 1 ? std::clamp(grey, 0.0, 255.0) : grey;
  };
  const int ss = std::max(1, a.supersample);
  for (int v = 0; v < cam.height; ++v) {
    auto* row = img.ptr<cv::Vec3b>(v);
    for (int u = 0; u < cam.width; ++u) {
      double grey = 0;
      for (int i = 0; i < ss; ++i)
        for (int j = 0; j < ss; ++j) grey += shade(u + (j + 0.5) / ss - 0.5, v + (i + 0.5) / ss - 0.5);
      grey /= ss * ss;
      grey += rng.gaussian(a.noise_sigma);
      const uchar g = cv::saturate_cast<uchar>(grey);
      row[u] = cv::Vec3b(g, g, g);
    }
  }
  return img;
}

}  // namespace composite_nav
