// bench_localizer: CPU time per filter update vs particle count and beams, and the accuracy
// it buys, on a synthetic 30 m aisle (default_house layout, aisle 1, y = 5.75, x 3 -> 33)
// with ray-cast LMS111 scans (12 mm noise, 2 % dropout) and drifting odometry. Not a test:
// prints a table; ratios are against the 1000-particle / 60-beam configuration of the same run.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include "../gtest/test_localizer_world.h"
#include "composite_nav/localizer.h"

using namespace composite_nav;

namespace {
double cpuNow() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
struct Row {
  const char* name;
  bool kld;
  int particles, beams;
  double med_ms = 0, p99_ms = 0, cross = 0, along = 0, yaw_deg = 0, mean_particles = 0;
};

void runRow(Row& row, const GridMap& map, const OccupancyGridData& g, int seeds) {
  std::vector<double> times, ec, ea, ey;
  double np = 0;
  int nu = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    LocalizerParams p;
    p.seed = seed;
    p.kld_adaptive = row.kld;
    p.max_particles = row.kld ? 5000 : row.particles;
    p.min_particles = row.kld ? row.particles : std::min(100, row.particles);
    p.laser_max_beams = row.beams;
    Localizer loc(p);
    loc.setMap(g);
    std::mt19937 rng(100 + seed);
    Pose2 truth{3.0, 5.75, 0.0};
    loc.initGaussian(truth.x, truth.y, 0.0, 0.01, 0.01, 0.003);
    const cn_test::Laser L;
    cn_test::ScanNoise nz;
    nz.dropout = 0.02;
    cn_test::Odometry odo;
    const double v = 1.0, dt = 0.04;
    for (int k = 0; truth.x < 33.0; ++k) {
      // Gentle weave so the yaw is not constant: +-5 cm, period 10 m.
      const double y_next = 5.75 + 0.05 * std::sin(2 * M_PI * (truth.x + v * dt) / 10.0);
      const double yaw_next = std::atan2(y_next - truth.y, v * dt);
      const Pose2 next{truth.x + v * dt, y_next, yaw_next};
      const auto r = cn_test::makeScan(map, truth, L, nz, rng);
      const double t0 = cpuNow();
      const LocalizerEstimate e = loc.update(odo.pose, cn_test::scanInput(r, L, k * dt), {L.x, L.y, L.yaw});
      const double t1 = cpuNow();
      if (e.filter_updated && k > 0) {
        times.push_back((t1 - t0) * 1e3);
        np += e.particles;
        ++nu;
      }
      if (truth.x > 5.0) {
        ec.push_back(e.pose.y - truth.y);
        ea.push_back(e.pose.x - truth.x);
        ey.push_back(wrapAngle(e.pose.yaw - truth.yaw));
      }
      const Pose2 incr = between(truth, next);
      odo.step(incr, rng);
      truth = next;
    }
  }
  std::sort(times.begin(), times.end());
  auto rms = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return std::sqrt(s / std::max<size_t>(1, v.size()));
  };
  row.med_ms = times[times.size() / 2];
  row.p99_ms = times[std::min(times.size() - 1, static_cast<size_t>(0.99 * times.size()))];
  row.cross = rms(ec);
  row.along = rms(ea);
  row.yaw_deg = rms(ey) * 180 / M_PI;
  row.mean_particles = np / std::max(1, nu);
}
}  // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 3;
  const OccupancyGridData g = cn_test::defaultHouse(0.05);
  GridMap map(g);
  std::vector<Row> rows = {
      {"fixed 250 / 60", false, 250, 60},    {"fixed 500 / 60", false, 500, 60},
      {"fixed 1000 / 60", false, 1000, 60},  {"fixed 2000 / 60", false, 2000, 60},
      {"fixed 1000 / 30", false, 1000, 30},  {"fixed 1000 / 120", false, 1000, 120},
      {"fixed 1000 / all", false, 1000, 541}, {"KLD 100-5000 / 60", true, 100, 60},
      {"KLD 100-5000 / 30", true, 100, 30},  {"KLD 250-5000 / 60", true, 250, 60},
  };
  for (auto& r : rows) runRow(r, map, g, seeds);
  const Row& base = rows[2];
  std::printf("bench_localizer: 30 m aisle, update_min_d 0.1 m, %d seeds, CPU per filter update\n", seeds);
  std::printf("%-20s %9s %8s %8s %8s %9s %9s %8s %9s\n", "config", "particles", "med ms", "p99 ms", "ratio",
              "cross cm", "along cm", "yaw deg", "x-ratio");
  for (const auto& r : rows)
    std::printf("%-20s %9.0f %8.3f %8.3f %8.2f %9.2f %9.2f %8.3f %9.2f\n", r.name, r.mean_particles, r.med_ms, r.p99_ms,
                r.med_ms / base.med_ms, 100 * r.cross, 100 * r.along, r.yaw_deg, r.cross / base.cross);
  return 0;
}
