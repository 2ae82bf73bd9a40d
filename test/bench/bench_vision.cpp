// Vision pipeline benchmark: per-stage median and p99 time per 640x480 frame,
// single-threaded, over a set of rendered aisle frames. Not a test: prints a table.
// Usage: bench_vision [frames=300] [csv_out|-] [lens]
// lens = plumb_bob | rational_polynomial | equidistant runs the same frames through a
// camera with that distortion (so every frame is remapped first) and adds an "undistort"
// row; the frames stay pinhole renders, which does not change the cost of the remap.
//
// Usage: bench_vision compare [frames=300] [--only CONFIG] [sim_dir ...]
// The speed levers against the pipeline without them, in the same run on the same frames:
// the improved variant with both levers on ("levers_on": decimation 2, track_band_px 24, the
// shipped defaults), the same with both off ("levers_off": the full-resolution whole-ROI
// search, the baseline of the ratios), the paper preset, and each lever alone
// (decimation2, band24). The frames are processed in order as a sequence (the band search
// carries state), each frame by every configuration in turn (rotating who goes first), so
// machine load hits them alike. Frame sets: 20 synthetic renders (poses stepping across the
// aisle, known answer), then each sim_dir written by test/bench/sim_frames.py (simulator
// frames with the pose they were rendered at). Prints per set and configuration the median
// and p99 time per frame, the ratio to levers_off, the band search's hit rate, and the
// accuracy against the known pose (yaw and lateral RMSE) and against levers_off. --only runs
// one configuration and prints nothing (for valgrind --tool=callgrind, whose instruction
// counts do not depend on the machine's load).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "composite_nav/navigator_inputs.h"
#include "composite_nav/synthetic_aisle.h"
#include "composite_nav/vision.h"

using namespace composite_nav;

namespace {
double pct(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}
struct FrameSet {
  std::string name;
  CameraModel cam;
  double expected_width = 1.2;
  NavLine nav_line = NavLine::Left;
  std::vector<cv::Mat> frames;
  std::vector<double> lateral, yaw_line;  // the pose each frame was rendered at
};

// The i-th of the 20 synthetic bench poses (offsets, yaws, every fifth frame with glare), so
// the numbers are not one lucky image.
SyntheticAisle benchAisle(int i) {
  SyntheticAisle a;
  a.robot_y = -0.2 + 0.02 * i;
  a.robot_yaw = (-5.0 + 0.5 * i) * M_PI / 180.0;
  a.glare = (i % 5 == 0) ? 0.8 : 0.0;
  a.seed = i + 1;
  return a;
}

FrameSet syntheticSet() {
  FrameSet s;
  s.name = "synthetic";
  const VisionParams p;
  for (int i = 0; i < 20; ++i) {
    const SyntheticAisle a = benchAisle(i);
    s.frames.push_back(renderSyntheticAisle(s.cam, a));
    const double line_y = 0.5 * a.width - p.nav_fraction * a.width;  // left navigation line
    s.lateral.push_back(a.robot_y - line_y);
    s.yaw_line.push_back(a.robot_yaw);
  }
  return s;
}

bool loadSimSet(const std::string& dir, FrameSet* s) {
  std::ifstream meta(dir + "/meta.txt"), truth(dir + "/truth.csv");
  if (!meta || !truth) return false;
  std::map<std::string, double> m;
  std::string k;
  double v;
  while (meta >> k >> v) m[k] = v;
  CameraModel& c = s->cam;
  c.fx = m.at("fx"), c.fy = m.at("fy"), c.cx = m.at("cx"), c.cy = m.at("cy");
  c.width = static_cast<int>(m.at("width")), c.height = static_cast<int>(m.at("height"));
  c.cam_x = m.at("cam_x"), c.cam_y = m.at("cam_y"), c.cam_z = m.at("cam_z");
  c.cam_pitch = m.at("cam_pitch"), c.cam_roll = m.at("cam_roll");
  s->expected_width = m.at("expected_width");
  s->nav_line = static_cast<NavLine>(static_cast<int>(m.at("nav_line")));
  s->name = dir.substr(dir.find_last_of('/') + 1);
  std::string line;
  std::getline(truth, line);  // header
  while (std::getline(truth, line)) {
    int i;
    double lat, yaw;
    if (std::sscanf(line.c_str(), "%d,%lf,%lf", &i, &lat, &yaw) != 3) continue;
    char name[32];
    std::snprintf(name, sizeof(name), "/frame_%04d.png", i);
    cv::Mat img = cv::imread(dir + name, cv::IMREAD_COLOR);
    if (img.empty()) return false;
    s->frames.push_back(img);
    s->lateral.push_back(lat);
    s->yaw_line.push_back(yaw);
  }
  return !s->frames.empty();
}

double rms(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double ss = 0;
  for (double x : v) ss += x * x;
  return std::sqrt(ss / v.size());
}

int compare(int n, const std::vector<std::string>& dirs, const std::string& only) {
  std::vector<FrameSet> sets{syntheticSet()};
  for (const auto& d : dirs) {
    FrameSet s;
    if (!loadSimSet(d, &s)) {
      std::fprintf(stderr, "cannot read frames from %s (test/bench/sim_frames.py writes them)\n", d.c_str());
      return 2;
    }
    sets.push_back(std::move(s));
  }
  std::printf("set,config,frames,median_ms,p99_ms,median_ratio,p99_ratio,valid,tracked,fallbacks,full_searches,"
              "yaw_rmse_deg,lateral_rmse_cm,dyaw_vs_off_deg,dlat_vs_off_cm,mean_rel_improved,mean_rel_paper,"
              "canny_ms,hough_ms\n");
  for (const FrameSet& fs : sets) {
    VisionParams base;
    base.expected_width = fs.expected_width;
    base.nav_line = fs.nav_line;
    // levers_off: the improved variant with both levers off (the full-resolution whole-ROI
    // search, the baseline); levers_on: both on (the shipped defaults).
    VisionParams off = visionPreset(Variant::Improved, base);
    off.decimation = 1;
    off.track_band_px = 0;
    VisionParams on = off;
    on.decimation = 2;
    on.track_band_px = 24;
    const VisionParams paper = visionPreset(Variant::Paper, base);
    // Each lever alone at its tested value, whatever the defaults are.
    VisionParams dec = off, band = off;
    dec.decimation = 2;
    band.track_band_px = 24;
    const char* names[] = {"levers_on", "levers_off", "paper", "decimation2", "band24"};
    std::vector<VisionPipeline> pipes{VisionPipeline(on, fs.cam), VisionPipeline(off, fs.cam),
                                      VisionPipeline(paper, fs.cam), VisionPipeline(dec, fs.cam),
                                      VisionPipeline(band, fs.cam)};
    const int K = static_cast<int>(pipes.size());
    if (!only.empty()) {
      // One configuration alone (for an instruction count under callgrind): no ratios.
      int k = 0;
      while (k < K && only != names[k]) ++k;
      if (k == K) {
        std::fprintf(stderr, "unknown configuration '%s'\n", only.c_str());
        return 2;
      }
      for (int i = 0; i < n; ++i) pipes[k].process(fs.frames[i % fs.frames.size()]);
      continue;
    }
    for (int i = 0; i < 10; ++i)
      for (auto& p : pipes) p.process(fs.frames[i % fs.frames.size()]);  // warm-up
    for (auto& p : pipes) p.resetTracking();

    std::vector<std::vector<VisionResult>> res(K);
    for (int i = 0; i < n; ++i) {
      const cv::Mat& f = fs.frames[i % fs.frames.size()];
      for (int j = 0; j < K; ++j) {
        const int k = (i + j) % K;
        res[k].push_back(pipes[k].process(f));
      }
    }
    auto stat = [&](int k, double q, double VisionTimings::*field) {
      std::vector<double> t;
      for (const auto& r : res[k]) t.push_back(r.timings.*field);
      return pct(t, q);
    };
    const double off_med = stat(1, 0.5, &VisionTimings::total), off_p99 = stat(1, 0.99, &VisionTimings::total);
    for (int k = 0; k < K; ++k) {
      int valid = 0, tracked = 0, fallbacks = 0, full_searches = 0;
      std::vector<double> ey, el, dy, dl;
      double rel_i = 0, rel_p = 0;
      for (int i = 0; i < n; ++i) {
        const VisionResult& r = res[k][i];
        const VisionResult& o = res[1][i];
        const size_t fi = i % fs.frames.size();
        tracked += r.tracked;
        fallbacks += r.band_search && !r.tracked;
        full_searches += r.full_search;
        rel_i += r.reliability_improved;
        rel_p += r.reliability_paper;
        if (!r.valid) continue;
        ++valid;
        ey.push_back((r.yaw_line - fs.yaw_line[fi]) * 180.0 / M_PI);
        el.push_back((r.lateral_offset - fs.lateral[fi]) * 100.0);
        if (o.valid) {
          dy.push_back((r.yaw_line - o.yaw_line) * 180.0 / M_PI);
          dl.push_back((r.lateral_offset - o.lateral_offset) * 100.0);
        }
      }
      const double med = stat(k, 0.5, &VisionTimings::total), p99 = stat(k, 0.99, &VisionTimings::total);
      std::printf("%s,%s,%d,%.4f,%.4f,%.2f,%.2f,%d,%d,%d,%d,%.3f,%.2f,%.3f,%.2f,%.3f,%.3f,%.4f,%.4f\n", fs.name.c_str(),
                  names[k], n, med, p99, off_med / med, off_p99 / p99, valid, tracked, fallbacks, full_searches, rms(ey), rms(el),
                  rms(dy), rms(dl), rel_i / n, rel_p / n, stat(k, 0.5, &VisionTimings::canny),
                  stat(k, 0.5, &VisionTimings::hough));
    }
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "compare") {
    cv::setNumThreads(1);
    const int n = argc > 2 ? std::stoi(argv[2]) : 300;
    std::vector<std::string> rest(argv + std::min(argc, 3), argv + argc);
    std::string only;
    if (rest.size() >= 2 && rest[0] == "--only") {
      only = rest[1];
      rest.erase(rest.begin(), rest.begin() + 2);
    }
    return compare(n, rest, only);
  }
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
  // The stage table compares the same steps as the Python baseline: the full-resolution,
  // whole-ROI search (the speed levers, on by default, are measured by `compare`).
  VisionParams full;
  full.decimation = 1;
  full.track_band_px = 0;
  VisionPipeline pipe(full, lens);
  // The 20 bench poses cycled.
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 20; ++i) frames.push_back(renderSyntheticAisle(cam, benchAisle(i)));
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
