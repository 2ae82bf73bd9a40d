// Vision pipeline benchmark: per-stage median and p99 time per 640x480 frame,
// single-threaded, over a set of rendered aisle frames. Not a test: prints a table.
// Usage: bench_vision [frames=300] [csv_out|-] [lens]
// lens = plumb_bob | rational_polynomial | equidistant runs the same frames through a
// camera with that distortion (so every frame is remapped first) and adds an "undistort"
// row; the frames stay pinhole renders, which does not change the cost of the remap.
#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "composite_nav/synthetic_aisle.h"
#include "composite_nav/vision.h"

using namespace composite_nav;

namespace {
double pct(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}
}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::stoi(argv[1]) : 300;
  cv::setNumThreads(1);
  CameraModel cam;
  CameraModel lens = cam;
  if (argc > 3) {
    const auto model = parseDistortionModel(argv[3]);
    if (!model) {
      std::fprintf(stderr, "unknown lens '%s'\n", argv[3]);
      return 2;
    }
    lens.distortion_model = *model;
    // Magnitudes of a typical RGB-D colour camera; the remap cost does not depend on them.
    if (*model == DistortionModel::PlumbBob) lens.D = {0.08, -0.15, 0.001, -0.0005, 0.05};
    if (*model == DistortionModel::RationalPolynomial) lens.D = {0.3, -0.05, 0.001, -0.0005, 0.0, 0.25, -0.04, 0.0};
    if (*model == DistortionModel::Equidistant) lens.D = {0.02, -0.01, 0.0, 0.0};
  }
  const bool distorted = lens.hasDistortion();
  VisionPipeline pipe(VisionParams{}, lens);
  // 20 distinct frames (poses, glare) cycled, so the numbers are not one lucky image.
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 20; ++i) {
    SyntheticAisle a;
    a.robot_y = -0.2 + 0.02 * i;
    a.robot_yaw = (-5.0 + 0.5 * i) * M_PI / 180.0;
    a.glare = (i % 5 == 0) ? 0.8 : 0.0;
    a.seed = i + 1;
    frames.push_back(renderSyntheticAisle(cam, a));
  }
  for (int i = 0; i < 20; ++i) pipe.process(frames[i % frames.size()]);  // warm-up
  std::vector<double> und, pre, gam, can, hou, sel, rel, tot;
  for (int i = 0; i < n; ++i) {
    const VisionResult r = pipe.process(frames[i % frames.size()]);
    und.push_back(r.timings.undistort);
    pre.push_back(r.timings.preprocess);
    gam.push_back(r.timings.gamma);
    can.push_back(r.timings.canny);
    hou.push_back(r.timings.hough);
    sel.push_back(r.timings.select);
    rel.push_back(r.timings.reliability);
    tot.push_back(r.timings.total);
  }
  const char* names[] = {"undistort", "preprocess", "gamma", "canny", "hough", "select", "geometry+reliability",
                         "total"};
  std::vector<double>* cols[] = {&und, &pre, &gam, &can, &hou, &sel, &rel, &tot};
  std::printf("stage,median_ms,p99_ms\n");
  std::ofstream csv;
  if (argc > 2 && std::string(argv[2]) != "-") csv.open(argv[2]);
  if (csv) csv << "stage,median_ms,p99_ms\n";
  // Without a lens the table keeps its rows (scripts/run_bench.sh matches them by name).
  for (int k = distorted ? 0 : 1; k < 8; ++k) {
    std::printf("%s,%.4f,%.4f\n", names[k], pct(*cols[k], 0.5), pct(*cols[k], 0.99));
    if (csv) csv << names[k] << "," << pct(*cols[k], 0.5) << "," << pct(*cols[k], 0.99) << "\n";
  }
  return 0;
}
