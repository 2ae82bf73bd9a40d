// Synthetic poultry house for the localizer tests and bench: the layout of
// config/houses/default_house.yaml (36 x 11.5 m, 4 cage rows x 2..34 m, a cross aisle at
// x 17..19, outer walls), rasterised at 5 cm, with ray-cast SICK LMS111 scans and noisy
// odometry. Known answers by construction: the true pose of every scan.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "composite_nav/angles.h"
#include "composite_nav/grid_map.h"
#include "composite_nav/localizer.h"

namespace cn_test {

using composite_nav::OccupancyGridData;
using composite_nav::Pose2;

struct Box {
  double x0, y0, x1, y1;
};

inline OccupancyGridData rasterise(double length, double width, double res, const std::vector<Box>& boxes,
                                   double wall = 0.1) {
  OccupancyGridData g;
  g.resolution = res;
  g.width = static_cast<int>(std::lround(length / res));
  g.height = static_cast<int>(std::lround(width / res));
  g.data.assign(static_cast<size_t>(g.width) * g.height, 0);
  auto fill = [&](const Box& b) {
    const int c0 = std::max(0, static_cast<int>(std::floor(b.x0 / res + 1e-9)));
    const int c1 = std::min(g.width, static_cast<int>(std::ceil(b.x1 / res - 1e-9)));
    const int r0 = std::max(0, static_cast<int>(std::floor(b.y0 / res + 1e-9)));
    const int r1 = std::min(g.height, static_cast<int>(std::ceil(b.y1 / res - 1e-9)));
    for (int r = r0; r < r1; ++r)
      for (int c = c0; c < c1; ++c) g.data[static_cast<size_t>(r) * g.width + c] = 100;
  };
  fill({0, 0, length, wall});
  fill({0, width - wall, length, width});
  fill({0, 0, wall, width});
  fill({length - wall, 0, length, width});
  for (const auto& b : boxes) fill(b);
  return g;
}

/** default_house.yaml: rows y 0.9-2.4, 3.6-5.1, 6.4-7.9, 9.1-10.6, x 2-34 split by the
 *  cross aisle 17-19. Aisle 1 centre line y = 5.75. */
inline OccupancyGridData defaultHouse(double res = 0.05) {
  std::vector<Box> b;
  const double rows[4][2] = {{0.9, 2.4}, {3.6, 5.1}, {6.4, 7.9}, {9.1, 10.6}};
  for (const auto& r : rows) {
    b.push_back({2.0, r[0], 17.0, r[1]});
    b.push_back({19.0, r[0], 34.0, r[1]});
  }
  return rasterise(36.0, 11.5, res, b);
}

/** A room with an asymmetric layout (unique for global localization): 12 x 8 m. */
inline OccupancyGridData uniqueRoom(double res = 0.05) {
  return rasterise(12.0, 8.0, res,
                   {{2.0, 1.5, 3.0, 4.0}, {6.0, 5.0, 9.5, 5.6}, {8.5, 1.0, 9.0, 3.2}, {4.5, 6.5, 5.0, 8.0},
                    {10.5, 4.0, 12.0, 4.4}, {0.0, 6.0, 1.2, 6.3}});
}

struct Laser {
  double x = 0.12, y = 0.0, yaw = 0.0;  // base_link -> laser (CONVENTIONS.md)
  double angle_min = -3 * M_PI / 4, inc = M_PI / 360.0;
  int n = 541;
  double range_min = 0.5, range_max = 20.0;
};

struct ScanNoise {
  double sigma = 0.012;      // m (LMS111 statistical error)
  double dropout = 0.0;      // probability a beam returns nothing
  double phantom = 0.0;      // probability a beam returns a random short range
  int keep_every = 1;        // 1: all beams; k: only every k-th beam has a return
};

inline std::vector<float> makeScan(const composite_nav::GridMap& map, const Pose2& truth, const Laser& L,
                                   const ScanNoise& nz, std::mt19937& rng) {
  const Pose2 sensor = composite_nav::compose(truth, {L.x, L.y, L.yaw});
  std::vector<float> r = map.raycast(sensor, L.angle_min, L.inc, L.n, L.range_max);
  std::normal_distribution<double> nd(0.0, nz.sigma);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < L.n; ++i) {
    if (nz.keep_every > 1 && i % nz.keep_every) {
      r[i] = std::numeric_limits<float>::infinity();
      continue;
    }
    if (u(rng) < nz.dropout) {
      r[i] = std::numeric_limits<float>::infinity();
      continue;
    }
    if (u(rng) < nz.phantom) {
      r[i] = static_cast<float>(L.range_min + u(rng) * 6.0);
      continue;
    }
    if (std::isfinite(r[i])) r[i] = static_cast<float>(r[i] + nd(rng));
    if (r[i] < L.range_min || r[i] >= L.range_max) r[i] = std::numeric_limits<float>::infinity();
  }
  return r;
}

inline composite_nav::ScanInput scanInput(const std::vector<float>& r, const Laser& L, double stamp) {
  composite_nav::ScanInput s;
  s.ranges = r.data();
  s.n = r.size();
  s.angle_min = L.angle_min;
  s.angle_increment = L.inc;
  s.angle_max = L.angle_min + (L.n - 1) * L.inc;
  s.range_min = L.range_min;
  s.range_max = L.range_max;
  s.stamp = stamp;
  return s;
}

/** Odometry that drifts: each true increment is scaled and perturbed (skid-steer slip). */
struct Odometry {
  Pose2 pose;  // odom -> base_link
  double trans_noise = 0.02;  // fraction of the translation, 1 sigma
  double rot_noise = 0.02;    // rad per rad, plus drift below
  double yaw_drift = 0.01;    // rad per m, 1 sigma
  void step(const Pose2& true_incr, std::mt19937& rng) {
    std::normal_distribution<double> nd(0.0, 1.0);
    const double d = std::hypot(true_incr.x, true_incr.y);
    Pose2 m = true_incr;
    m.x *= 1.0 + trans_noise * nd(rng);
    m.y += trans_noise * d * nd(rng) * 0.2;
    m.yaw += rot_noise * std::abs(true_incr.yaw) * nd(rng) + yaw_drift * d * nd(rng);
    pose = composite_nav::compose(pose, m);
  }
};

}  // namespace cn_test
