#include "composite_nav/vision.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <limits>
#include <cmath>
#include <cstring>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "composite_nav/angles.h"
#include "composite_nav/params/table.h"

namespace composite_nav {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("VisionParams: " + what);
}

// A Hough segment with its lower endpoint (larger v) first.
struct Seg {
  cv::Point2d lo, hi;
  double slope;  // dv/du in image coordinates (v down); +-inf for vertical
  double length;
};

double pointLineDistance(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d d = b - a;
  const double n = std::hypot(d.x, d.y);
  if (n < 1e-9) return std::hypot(p.x - a.x, p.y - a.y);
  return std::abs(d.x * (p.y - a.y) - d.y * (p.x - a.x)) / n;
}

struct EdgeFit {
  bool ok = false;
  cv::Vec4f seg{0, 0, 0, 0};  // u1 v1 (lower) u2 v2 (upper)
  double residual = NAN;
};

// Fits one line to the chosen extreme segment and every candidate collinear with it.
// Fitting the supporting segments rather than keeping only the extreme one makes the
// edge estimate use all the evidence Hough found for the same physical boundary.
EdgeFit fitEdge(const Seg& chosen, const std::vector<Seg>& candidates, double merge_px) {
  std::vector<cv::Point2f> pts;
  for (const Seg& s : candidates) {
    if (pointLineDistance(s.lo, chosen.lo, chosen.hi) <= merge_px &&
        pointLineDistance(s.hi, chosen.lo, chosen.hi) <= merge_px) {
      // Sample along the segment so long segments weigh more than short ones.
      const int n = std::max(2, static_cast<int>(s.length / 10.0));
      for (int i = 0; i <= n; ++i) {
        const double a = static_cast<double>(i) / n;
        pts.emplace_back(static_cast<float>(s.lo.x + a * (s.hi.x - s.lo.x)),
                         static_cast<float>(s.lo.y + a * (s.hi.y - s.lo.y)));
      }
    }
  }
  EdgeFit fit;
  if (pts.size() < 2) return fit;
  cv::Vec4f l;
  cv::fitLine(pts, l, cv::DIST_L2, 0, 0.01, 0.01);
  const cv::Point2d d(l[0], l[1]), p0(l[2], l[3]);
  double vmin = 1e18, vmax = -1e18, ss = 0;
  for (const auto& p : pts) {
    vmin = std::min<double>(vmin, p.y);
    vmax = std::max<double>(vmax, p.y);
    const double e = d.x * (p.y - p0.y) - d.y * (p.x - p0.x);
    ss += e * e;
  }
  if (std::abs(d.y) < 1e-6) return fit;  // horizontal: cannot be an aisle edge
  auto uAt = [&](double v) { return p0.x + (v - p0.y) * d.x / d.y; };
  fit.ok = true;
  fit.seg = cv::Vec4f(static_cast<float>(uAt(vmax)), static_cast<float>(vmax), static_cast<float>(uAt(vmin)),
                      static_cast<float>(vmin));
  fit.residual = std::sqrt(ss / pts.size());
  return fit;
}

// Puts a coarse edge (found on a decimated map, full image px) onto the full-resolution grey
// ROI. One point per full-resolution row (per column for lines flatter than 45 deg): the
// strongest grey-level step across the line within +-window px of the coarse line, to
// subpixel by a parabola through its neighbours; then an L2 line through the points, fitted
// again without those beyond 1.5 px. The step is summed over three rows (columns) along
// the line so that pixel noise does not pick the point. Returns !ok with fewer than 8
// supported points (an edge washed out by glare): the caller keeps the coarse fit then.
EdgeFit refineEdge(const cv::Mat& roi, const cv::Point2d& off, const cv::Vec4f& coarse, int window) {
  EdgeFit fit;
  const cv::Point2d a(coarse[0] - off.x, coarse[1] - off.y), b(coarse[2] - off.x, coarse[3] - off.y);
  const bool steep = std::abs(b.y - a.y) >= std::abs(b.x - a.x);
  // Step axis s (v when steep, else u) and cross axis c; c(s) on the coarse line.
  double s0 = steep ? a.y : a.x, s1 = steep ? b.y : b.x;
  const double c0 = steep ? a.x : a.y, c1 = steep ? b.x : b.y;
  if (std::abs(s1 - s0) < 1.0) return fit;
  const double slope = (c1 - c0) / (s1 - s0);
  const double sa = s0;
  if (s0 > s1) std::swap(s0, s1);
  const int S = steep ? roi.rows : roi.cols, C = steep ? roi.cols : roi.rows;
  auto px = [&](int s, int c) -> int { return steep ? roi.ptr<uchar>(s)[c] : roi.ptr<uchar>(c)[s]; };
  struct Pt {
    cv::Point2f p;
    int strength;
  };
  // Pass 1: the signed step across the line at every candidate of every row (or column).
  const int w = std::min(window, 29);
  const int span = 2 * w + 3;
  struct Row {
    int s, j0, n;
  };
  std::vector<Row> rows;
  std::vector<int> grad;
  long pos = 0, neg = 0;
  for (int s = std::max(1, static_cast<int>(std::ceil(s0))); s <= std::min(S - 2, static_cast<int>(std::floor(s1))); ++s) {
    const long cc = std::lround(c0 + (s - sa) * slope);
    const int j0 = static_cast<int>(std::max<long>(2, cc - w)), j1 = static_cast<int>(std::min<long>(C - 3, cc + w));
    if (j0 > j1) continue;
    rows.push_back({s, j0, j1 - j0 + 3});
    int bp = 0, bn = 0;
    for (int j = j0 - 1; j <= j1 + 1; ++j) {
      int v = 0;
      for (int ds = -1; ds <= 1; ++ds) v += px(s + ds, j + 1) - px(s + ds, j - 1);
      grad.push_back(v);
      if (j >= j0 && j <= j1) {
        bp = std::max(bp, v);
        bn = std::max(bn, -v);
      }
    }
    grad.resize(rows.size() * span);  // fixed stride per row
    pos += bp;
    neg += bn;
  }
  // One boundary has one polarity along its whole length (floor brighter or darker than the
  // cage): the other polarity's maxima are other features (a bar, a glare rim).
  const int sign = pos >= neg ? 1 : -1;
  std::vector<Pt> pts;
  pts.reserve(rows.size());
  for (size_t k = 0; k < rows.size(); ++k) {
    const int* g = grad.data() + k * span;  // g[i] is the step at j = j0 - 1 + i
    const Row& row = rows[k];
    int best = 0, ib = -1;
    for (int i = 1; i + 1 < row.n; ++i)
      if (sign * g[i] > best) {
        best = sign * g[i];
        ib = i;
      }
    if (ib < 0) continue;
    const double gm = sign * g[ib - 1], g0 = best, gp = sign * g[ib + 1];
    const double den = gm - 2 * g0 + gp;
    const double sub = den < 0 ? std::clamp(0.5 * (gm - gp) / den, -0.5, 0.5) : 0.0;
    const double c = row.j0 - 1 + ib + sub;
    pts.push_back({steep ? cv::Point2f(static_cast<float>(c), static_cast<float>(row.s))
                         : cv::Point2f(static_cast<float>(row.s), static_cast<float>(c)),
                   best});
  }
  if (pts.size() < 8) return fit;
  // Rows without a real step (glare, a gap in the boundary) would pull the fit to noise.
  std::vector<int> st;
  st.reserve(pts.size());
  for (const Pt& p : pts) st.push_back(p.strength);
  std::nth_element(st.begin(), st.begin() + st.size() / 2, st.end());
  const int min_strength = std::max(12, st[st.size() / 2] / 4);
  std::vector<cv::Point2f> kept;
  kept.reserve(pts.size());
  for (const Pt& p : pts)
    if (p.strength >= min_strength) kept.push_back(p.p);
  if (kept.size() < 8) return fit;
  cv::Vec4f l;
  cv::fitLine(kept, l, cv::DIST_L2, 0, 0.01, 0.01);
  auto dist = [&](const cv::Point2f& p) { return std::abs(l[0] * (p.y - l[3]) - l[1] * (p.x - l[2])); };
  std::vector<cv::Point2f> in;
  in.reserve(kept.size());
  for (const auto& p : kept)
    if (dist(p) <= 1.5) in.push_back(p);
  if (in.size() < 8) return fit;
  // A boundary steps along its whole length: when the inliers cover less than half of the
  // coarse edge's rows, they are a short local feature next to it (seen in closed loop under
  // strong light: fits 6-14 deg off the boundary), and the coarse fit is kept instead.
  if (2 * in.size() < rows.size()) return fit;
  if (in.size() < kept.size()) cv::fitLine(in, l, cv::DIST_L2, 0, 0.01, 0.01);
  if (std::abs(l[1]) < 1e-6) return fit;  // horizontal: cannot be an aisle edge
  // The refined line must stay within the search window of the coarse one at both ends.
  if (!steep && std::abs(l[0]) < 1e-6) return fit;
  for (const cv::Point2d& e : {a, b}) {
    const double c_fit = steep ? l[2] + (e.y - l[3]) * l[0] / l[1] : l[3] + (e.x - l[2]) * l[1] / l[0];
    if (std::abs(c_fit - (steep ? e.x : e.y)) > w + 1) return fit;
  }
  // The residual is taken over every supported point, not only the inliers: it is the
  // reliability's fit cue, and trimming would cap it at the 1.5 px cut.
  double vmin = 1e18, vmax = -1e18, ss = 0;
  for (const auto& p : in) {
    vmin = std::min<double>(vmin, p.y);
    vmax = std::max<double>(vmax, p.y);
  }
  for (const auto& p : kept) ss += dist(p) * dist(p);
  auto uAt = [&](double v) { return l[2] + (v - l[3]) * l[0] / l[1]; };
  fit.ok = true;
  fit.seg = cv::Vec4f(static_cast<float>(uAt(vmax) + off.x), static_cast<float>(vmax + off.y),
                      static_cast<float>(uAt(vmin) + off.x), static_cast<float>(vmin + off.y));
  fit.residual = std::sqrt(ss / kept.size());
  return fit;
}

bool floorLineFromImage(const Eigen::Matrix3d& H_floor_from_img, const cv::Vec4f& seg, FloorLine* out) {
  const auto a = pixelToFloor(H_floor_from_img, Eigen::Vector2d(seg[0], seg[1]));
  const auto b = pixelToFloor(H_floor_from_img, Eigen::Vector2d(seg[2], seg[3]));
  if (!a || !b) return false;
  Eigen::Vector2d d = *b - *a;
  if (d.norm() < 1e-6) return false;
  d.normalize();
  if (d.x() < 0) d = -d;
  out->point = *a;
  out->dir = d;
  return true;
}

}  // namespace

double adaptiveGamma(double mean, double gmin, double gmax) {
  // Means of 0 or 255 make lg(mean/255) undefined or zero: no correction is possible.
  if (!(mean > 0.5 && mean < 254.5)) return std::clamp(1.0, gmin, gmax);
  const double g = std::log10(0.5) / std::log10(mean / 255.0);
  return std::clamp(g, gmin, gmax);
}

cv::Mat gammaLut(double gamma) {
  cv::Mat lut(1, 256, CV_8U);
  for (int i = 0; i < 256; ++i)
    lut.at<uchar>(i) = cv::saturate_cast<uchar>(255.0 * std::pow(i / 255.0, gamma));
  return lut;
}

double normalizeDecreasing(double x, double x_min, double x_max) {
  if (!std::isfinite(x)) return 0.0;
  if (!(x_max > x_min)) return x <= x_min ? 1.0 : 0.0;
  return std::clamp((x_max - x) / (x_max - x_min), 0.0, 1.0);
}

void VisionParams::validate() const {
  // Each field within its table range (vision.def, geometry.def), then the rules that a range
  // cannot say: relations between fields and blur_kernel's parity.
  params::checkRanges(*this, "VisionParams");
  require(roi_top < roi_bottom, "need roi_top < roi_bottom");
  require(roi_left < roi_right, "need roi_left < roi_right");
  require(gamma_min <= gamma_max, "need gamma_min <= gamma_max");
  require(blur_kernel <= 1 || blur_kernel % 2 == 1, "blur_kernel must be 0, 1 or odd");
  require(canny_low <= canny_high, "need canny_low <= canny_high");
  require(min_angle_deg < max_angle_deg, "need min_angle_deg < max_angle_deg");
  require(min_aisle_width < max_aisle_width, "need min_aisle_width < max_aisle_width");
  require(bev_x_min < bev_x_max, "need bev_x_min < bev_x_max");
  require((bev_x_max - bev_x_min) / bev_resolution <= 4000 && 2 * bev_y_half / bev_resolution <= 4000,
          "bird's-eye view larger than 4000 px: raise bev_resolution");
  // The bird's-eye view is warped and scanned on every frame: its area is what a config may
  // cost (3975 x 4000 px, a valid config by the side limit, took 0.2 s a frame). The sizes
  // are the ones process() builds.
  {
    const long long cols = std::llround(2 * bev_y_half / bev_resolution);
    const long long rows = std::llround((bev_x_max - bev_x_min) / bev_resolution);
    if (rows * cols > kMaxBevPixels) {
      std::ostringstream os;
      os << "bird's-eye view of " << rows << " x " << cols << " = " << rows * cols << " px is more than "
         << kMaxBevPixels << " px (its per-frame cost): raise bev_resolution or shrink the view";
      throw std::invalid_argument(os.str());
    }
  }
  require(d_min < d_max, "need d_min < d_max");
  require(residual_min_px < residual_max_px, "need residual_min_px < residual_max_px");
}

VisionPipeline::VisionPipeline(const VisionParams& params, const CameraModel& camera) {
  setParams(params);
  setCamera(camera);
}

void VisionPipeline::setParams(const VisionParams& params) {
  params.validate();
  params_ = params;
  have_track_ = false;
}

void VisionPipeline::setCamera(const CameraModel& camera) {
  camera.validate();
  cv::Mat map1, map2;
  if (camera.hasDistortion()) {
    // The rectified image keeps K as its camera matrix, so the homography of the mounting
    // (built from K) and a floor calibration made on undistorted pixels stay valid as is.
    const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    const cv::Mat D(camera.D, true);
    const cv::Size size(camera.width, camera.height);
    // Fixed-point maps (CV_16SC2 + interpolation table): remap's fastest path, with
    // 1/32 px interpolation steps, far below the edge localisation error.
    if (camera.distortion_model == DistortionModel::Equidistant)
      cv::fisheye::initUndistortRectifyMap(K, D, cv::Matx33d::eye(), K, size, CV_16SC2, map1, map2);
    else
      cv::initUndistortRectifyMap(K, D, cv::Matx33d::eye(), K, size, CV_16SC2, map1, map2);
  }
  // Commit only once everything that can throw has succeeded.
  setHomography(camera.floorToImage());
  camera_ = camera;
  undistort_ = !map1.empty();
  undist_map1_ = map1;
  undist_map2_ = map2;
}

void VisionPipeline::setHomography(const Eigen::Matrix3d& H) {
  if (!H.allFinite() || std::abs(H.determinant()) < 1e-12)
    throw std::invalid_argument("floor homography is singular or not finite");
  Eigen::Matrix3d Hn = H;
  // Fix the overall sign so that a floor point far ahead has positive depth; then the
  // inverse yields a positive third coordinate exactly for pixels below the horizon.
  if ((Hn * Eigen::Vector3d(10.0, 0.0, 1.0)).z() < 0) Hn = -Hn;
  H_img_from_floor_ = Hn;
  H_floor_from_img_ = Hn.inverse();
  have_track_ = false;
}

VisionResult VisionPipeline::process(const cv::Mat& image) {
  const auto t_start = Clock::now();
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw std::invalid_argument("VisionPipeline::process: need a non-empty 8-bit mono or BGR image");
  if (image.cols != camera_.width || image.rows != camera_.height)
    throw std::invalid_argument("VisionPipeline::process: image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + ", camera model is " + std::to_string(camera_.width) +
                                "x" + std::to_string(camera_.height));
  const VisionParams& P = params_;
  VisionResult r;
  r.nav_line = P.nav_line;
  const int x0 = static_cast<int>(std::floor(P.roi_left * image.cols));
  const int x1 = static_cast<int>(std::ceil(P.roi_right * image.cols));
  const int y0 = static_cast<int>(std::floor(P.roi_top * image.rows));
  const int y1 = static_cast<int>(std::ceil(P.roi_bottom * image.rows));
  r.roi = cv::Rect(x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0)) & cv::Rect(0, 0, image.cols, image.rows);

  // --- ROI and grey ---------------------------------------------------------------
  auto t0 = Clock::now();
  // Never assign the caller's image to a member buffer: a later cvtColor into that
  // buffer would write through into the caller's (possibly freed) memory.
  cv::Mat roi;
  if (undistort_) {
    // Everything downstream works on grey only, so undistorting the grey image gives
    // the same result as undistorting the colour frame at a third of the cost.
    // Replicating the border (rather than filling black) keeps the rectified corners
    // that fall outside the raw frame from drawing artificial edges for Canny.
    cv::Mat gray = image;
    if (image.channels() == 3) {
      cv::cvtColor(image, gray_, cv::COLOR_BGR2GRAY);
      gray = gray_;
    }
    r.timings.preprocess = msSince(t0);
    t0 = Clock::now();
    cv::remap(gray, rectified_, undist_map1_, undist_map2_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    roi = rectified_(r.roi);
    r.timings.undistort = msSince(t0);
    t0 = Clock::now();
  } else if (image.channels() == 3) {
    // Only the ROI is ever read: converting just its rows is the same per pixel and
    // skips the sky and ceiling above it.
    cv::cvtColor(image(r.roi), gray_, cv::COLOR_BGR2GRAY);
    roi = gray_;
  } else {
    roi = image(r.roi);
  }
  r.roi_mean = cv::mean(roi)[0];
  cv::compare(roi, P.saturation_level, sat_, cv::CMP_GE);
  r.saturated_fraction = static_cast<double>(cv::countNonZero(sat_)) / roi.total();
  // Decimated search: the ROI shrunk by the area mean (a blur of its own), on which gamma,
  // Canny and Hough cost about 1/d^2 of the full-resolution work.
  const int dec = P.decimation;
  cv::Mat search = roi;
  if (dec > 1) {
    cv::resize(roi, small_, cv::Size(std::max(1, roi.cols / dec), std::max(1, roi.rows / dec)), 0, 0,
               cv::INTER_AREA);
    search = small_;
  }
  r.timings.preprocess += msSince(t0);

  // --- Adaptive gamma (eq. 3-4) and Canny on the search map (`map`, decimated `d` times)
  r.gamma = P.gamma_enabled ? adaptiveGamma(r.roi_mean, P.gamma_min, P.gamma_max) : 1.0;
  auto gammaAndCanny = [&](const cv::Mat& map, int d) {
    auto t = Clock::now();
    if (P.gamma_enabled) {
      if (lut_.empty() || r.gamma != lut_gamma_) {
        lut_ = gammaLut(r.gamma);
        lut_gamma_ = r.gamma;
      }
      cv::LUT(map, lut_, roi_gamma_);
    } else {
      map.copyTo(roi_gamma_);
    }
    r.timings.gamma += msSince(t);
    t = Clock::now();
    // The blur's scale shrinks with the image (the area mean already smooths over d px).
    int kernel = P.blur_kernel > 1 ? P.blur_kernel / d : 0;
    if (kernel > 1 && kernel % 2 == 0) ++kernel;
    if (kernel > 1) cv::GaussianBlur(roi_gamma_, blurred_, cv::Size(kernel, kernel), 0);
    // Canny's thresholds are grey-level gradients per pixel. A shrunk pixel is d px wide, so
    // the same slope across the image gives d times the gradient there: soft features (a
    // puddle's reflection on a wet floor) that stay below the thresholds at full resolution
    // crossed them at half resolution and became long steep segments that were paired as an
    // edge (simulator frames: lateral offset 50 cm off on 27 of 120 waterlogged frames,
    // doc/VISION.md). Scaling the thresholds by d keeps the slopes that pass what they are at
    // full resolution.
    cv::Canny(kernel > 1 ? blurred_ : roi_gamma_, edges_, P.canny_low * d, P.canny_high * d);
    r.timings.canny += msSince(t);
  };
  gammaAndCanny(search, dec);

  // --- Hough, edges, geometry, reliability: first in the bands of the last frame's edges
  const bool band = P.track_band_px > 0 && have_track_;
  // What every search starts from (a search that is not kept is undone to this, its time kept).
  const VisionResult start = r;
  auto restart = [&]() {
    const VisionTimings spent = r.timings;
    const bool was_band = r.band_search;
    r = start;
    r.band_search = was_band;
    r.timings = spent;
  };
  // With edge pairing, a result is good when its pair passed the pairing's test; without, when valid.
  auto good = [&]() { return r.valid && (!P.edge_pairing || r.pair_consistent); };
  if (band) {
    t0 = Clock::now();
    // Last frame's edges (full image px) -> search-map px; the band keeps the pixels within
    // track_band_px (perpendicular, full-resolution px) of either line, extended across the map.
    const double sx = static_cast<double>(roi.cols) / search.cols, sy = static_cast<double>(roi.rows) / search.rows;
    edges_band_.create(edges_.size(), CV_8U);
    edges_band_.setTo(0);
    for (const cv::Vec4f& e : track_) {
      const double ua = (e[0] - r.roi.x + 0.5) / sx - 0.5, va = (e[1] - r.roi.y + 0.5) / sy - 0.5;
      const double ub = (e[2] - r.roi.x + 0.5) / sx - 0.5, vb = (e[3] - r.roi.y + 0.5) / sy - 0.5;
      const double du = ub - ua, dv = vb - va, len = std::hypot(du, dv);
      if (std::abs(dv) < 1e-6 * (len + 1.0)) continue;
      const double half = P.track_band_px / sx * len / std::abs(dv);
      for (int y = 0; y < edges_.rows; ++y) {
        const double u = ua + (y - va) * du / dv;
        const int lo = std::max(0, static_cast<int>(std::floor(u - half)));
        const int hi = std::min(edges_.cols - 1, static_cast<int>(std::ceil(u + half)));
        if (lo > hi) continue;
        std::memcpy(edges_band_.ptr<uchar>(y) + lo, edges_.ptr<uchar>(y) + lo, hi - lo + 1);
      }
    }
    r.band_search = true;
    r.timings.hough += msSince(t0);
    analyse(edges_band_, roi, dec, &r);
    r.tracked = good();
  }
  if (!r.tracked) {
    // First frame, lever off, or a miss in the bands (the edges moved further than the band,
    // or the band held no consistent pair): the whole ROI, as if there were no track.
    if (band) restart();
    analyse(edges_, roi, dec, &r);
  }
  if (dec > 1 && !good()) {
    // The decimated search found no consistent pair (or nothing valid): the full-resolution
    // search on the same frame, i.e. exactly what the levers-off pipeline does. The shrunk
    // map loses what the full-resolution one keeps: a low-contrast edge whose slope the
    // area mean flattens below the scaled thresholds, and at an aisle's end the pair that
    // the extra hypotheses per side (a stripe aliased from the mesh) push out (open-loop
    // strong light: 7 of 990 frames paired 12-13 deg off, rated 0).
    restart();
    r.full_search = true;
    gammaAndCanny(roi, 1);
    analyse(edges_, roi, 1, &r);
  }
  have_track_ = r.valid;
  if (r.valid) track_ = {r.left_edge, r.right_edge};
  r.timings.total = msSince(t_start);
  return r;
}

void VisionPipeline::analyse(const cv::Mat& edge_map, const cv::Mat& roi, int dec, VisionResult* out) {
  const VisionParams& P = params_;
  VisionResult& r = *out;
  const int cols = camera_.width;
  auto t0 = Clock::now();
  // On the decimated map the votes, lengths and gaps scale down with the pixel count.
  lines_.clear();
  cv::HoughLinesP(edge_map, lines_, P.hough_rho, P.hough_theta_deg * M_PI / 180.0,
                  std::max(1, static_cast<int>(std::lround(static_cast<double>(P.hough_threshold) / dec))),
                  P.hough_min_length / dec, P.hough_max_gap / dec);
  r.timings.hough += msSince(t0);

  // --- Edge selection: extreme slopes after sanity filters --------------------------
  t0 = Clock::now();
  // Search-map px -> full image px (the centre of a decimated pixel is the centre of its
  // d x d block).
  const double sx = static_cast<double>(roi.cols) / edge_map.cols, sy = static_cast<double>(roi.rows) / edge_map.rows;
  auto toImage = [&](int u, int v) {
    return cv::Point2d((u + 0.5) * sx - 0.5 + r.roi.x, (v + 0.5) * sy - 0.5 + r.roi.y);
  };
  std::vector<Seg> left, right;
  const double mid = 0.5 * cols;
  r.segments.clear();
  for (const auto& l : lines_) {
    cv::Point2d a = toImage(l[0], l[1]), b = toImage(l[2], l[3]);
    r.segments.emplace_back(static_cast<float>(a.x), static_cast<float>(a.y), static_cast<float>(b.x),
                            static_cast<float>(b.y));
    if (a.y < b.y) std::swap(a, b);  // lo first
    Seg s{a, b, 0, std::hypot(b.x - a.x, b.y - a.y)};
    const double du = b.x - a.x, dv = b.y - a.y;  // dv <= 0 (going up)
    const double ang = std::atan2(std::abs(dv), std::abs(du)) * 180.0 / M_PI;
    if (s.length < P.hough_min_length || ang < P.min_angle_deg || ang > P.max_angle_deg) continue;
    s.slope = (std::abs(du) < 1e-9) ? -std::numeric_limits<double>::infinity() : dv / du;
    // A left aisle edge rises to the right (upper end right of the lower end): dv/du < 0.
    if (du > 0 && s.lo.x < mid + P.side_margin * cols)
      left.push_back(s);
    else if (du < 0 && s.lo.x > mid - P.side_margin * cols)
      right.push_back(s);
  }
  r.n_lines = static_cast<int>(left.size() + right.size());
  // Paper: the edges are the lines of minimum (left) and maximum (right) slope. With
  // v pointing down these are the steepest left-leaning and right-leaning segments, i.e.
  // the innermost lines converging to the vanishing point: the floor/cage junctions.
  std::sort(left.begin(), left.end(), [](const Seg& p, const Seg& q) { return p.slope < q.slope; });
  std::sort(right.begin(), right.end(), [](const Seg& p, const Seg& q) { return p.slope > q.slope; });
  // Distinct edge hypotheses per side, most extreme first (index 0 = the paper's choice).
  auto hypotheses = [&](const std::vector<Seg>& side) {
    std::vector<EdgeFit> hyp;
    // The decimated search looks d^2 times as deep (the pixel ratio): a cage's wire mesh
    // shrunk by the area mean aliases into stripes whose segments are often steeper than the
    // true boundary. Under strong light they filled the first edge_candidates places, no
    // consistent pair was left and the pairing fell back to a stripe (simulator frames: yaw
    // 10-14 deg off on 22 of 120 strong-light frames; none with 12 or more places). The rule
    // is unchanged: the most extreme consistent pair wins, and the stripes pair with nothing.
    const size_t k_max =
        P.edge_pairing ? static_cast<size_t>(P.edge_candidates) * static_cast<size_t>(dec * dec) : 1;
    for (size_t k = 0; k < side.size() && hyp.size() < k_max; ++k) {
      bool dup = false;
      for (const EdgeFit& e : hyp) {
        const cv::Point2d a(e.seg[0], e.seg[1]), b(e.seg[2], e.seg[3]);
        dup = dup || (pointLineDistance(side[k].lo, a, b) <= P.edge_merge_px &&
                      pointLineDistance(side[k].hi, a, b) <= P.edge_merge_px);
      }
      if (dup) continue;
      const EdgeFit f = fitEdge(side[k], side, P.edge_merge_px);
      if (f.ok) hyp.push_back(f);
    }
    return hyp;
  };
  const std::vector<EdgeFit> hl = hypotheses(left), hr = hypotheses(right);
  EdgeFit fl = hl.empty() ? EdgeFit{} : hl[0], fr = hr.empty() ? EdgeFit{} : hr[0];
  if (P.edge_pairing && !hl.empty() && !hr.empty()) {
    // Beyond the paper: a floor stain or a puddle's rim can be steeper than the real
    // boundary. The two true edges are parallel on the floor and a plausible width
    // apart, so take the most extreme pair that is; if no pair is, keep the paper's
    // pair (its reliability then falls through the parallelism cue).
    int best = std::numeric_limits<int>::max();
    double best_par = 0;
    for (size_t i = 0; i < hl.size(); ++i) {
      FloorLine a;
      if (!floorLineFromImage(H_floor_from_img_, hl[i].seg, &a)) continue;
      for (size_t j = 0; j < hr.size(); ++j) {
        FloorLine b;
        if (!floorLineFromImage(H_floor_from_img_, hr[j].seg, &b)) continue;
        const double par = std::acos(std::clamp(a.dir.dot(b.dir), -1.0, 1.0));
        const Eigen::Vector2d dm = (a.dir + b.dir).normalized();
        const double width = Eigen::Vector2d(-dm.y(), dm.x()).dot(a.point - b.point);
        if (width < P.min_aisle_width || width > P.max_aisle_width || par > P.max_edge_parallelism_deg * M_PI / 180.0)
          continue;
        if (P.expected_width > 0 && std::abs(width - P.expected_width) > P.width_tolerance * P.expected_width) continue;
        const int cost = static_cast<int>(i + j);
        if (cost < best || (cost == best && par < best_par)) {
          best = cost;
          best_par = par;
          fl = hl[i];
          fr = hr[j];
        }
      }
    }
    r.pair_consistent = best != std::numeric_limits<int>::max();
  }
  if (dec > 1) {
    // The decimated search located the chosen edges to about d full-resolution px: put each
    // back on the full-resolution grey ROI (kept as found if the refinement has too little
    // support, e.g. an edge washed out by glare).
    const cv::Point2d off(r.roi.x, r.roi.y);
    for (EdgeFit* f : {&fl, &fr}) {
      if (!f->ok) continue;
      const EdgeFit g = refineEdge(roi, off, f->seg, dec + 1);
      if (g.ok) {
        *f = g;
        ++r.refined_edges;
      }
    }
  }
  r.has_left_edge = fl.ok;
  r.has_right_edge = fr.ok;
  r.left_edge = fl.seg;
  r.right_edge = fr.seg;
  if (fl.ok && fr.ok) r.edge_residual = std::sqrt(0.5 * (fl.residual * fl.residual + fr.residual * fr.residual));
  r.timings.select += msSince(t0);

  auto finish = [&](const char* reason) { r.reason = reason; };
  if (!fl.ok && !fr.ok) return finish("no_edges");
  if (!fl.ok) return finish("no_left_edge");
  if (!fr.ok) return finish("no_right_edge");

  // --- Floor geometry --------------------------------------------------------------
  t0 = Clock::now();
  struct Stop {  // the reliability stage's time counts on every return below
    VisionResult& r;
    Clock::time_point t0;
    ~Stop() { r.timings.reliability += msSince(t0); }
  } stop{r, t0};
  if (!floorLineFromImage(H_floor_from_img_, fl.seg, &r.left_edge_floor) ||
      !floorLineFromImage(H_floor_from_img_, fr.seg, &r.right_edge_floor))
    return finish("edge_above_horizon");
  const Eigen::Vector2d dL = r.left_edge_floor.dir, dR = r.right_edge_floor.dir;
  r.edge_parallelism = std::acos(std::clamp(dL.dot(dR), -1.0, 1.0));
  const Eigen::Vector2d d = (dL + dR).normalized();
  const Eigen::Vector2d n(-d.y(), d.x());  // left normal
  const double oL = n.dot(r.left_edge_floor.point), oR = n.dot(r.right_edge_floor.point);
  r.aisle_width = oL - oR;
  if (!(r.aisle_width >= P.min_aisle_width && r.aisle_width <= P.max_aisle_width))
    return finish("implausible_width");
  const double oNL = oL - P.nav_fraction * r.aisle_width;
  const double oNR = oR + P.nav_fraction * r.aisle_width;
  const double o = (P.nav_line == NavLine::Left) ? oNL : oNR;
  const double offs[2] = {oNL, oNR};
  for (int k = 0; k < 2; ++k) {
    r.lateral_offsets[k] = -offs[k];
    const Eigen::Vector2d tk = offs[k] * n + P.lookahead * d;
    r.yaw_lookaheads[k] = -std::atan2(tk.y(), tk.x());
  }
  r.nav_floor.point = o * n;
  r.nav_floor.dir = d;
  r.lateral_offset = -o;
  r.yaw_line = -std::atan2(d.y(), d.x());
  const Eigen::Vector2d target = r.nav_floor.point + P.lookahead * d;
  r.yaw_lookahead = -std::atan2(target.y(), target.x());
  r.yaw = (P.yaw_mode == YawMode::LookAhead) ? r.yaw_lookahead : r.yaw_line;
  // Nav lines back in the image for the overlay and the message.
  auto navSeg = [&](double off) {
    cv::Vec4f s(0, 0, 0, 0);
    const Eigen::Vector2d p = off * n;
    const double sa = (P.bev_x_min - p.x()) / d.x(), sb = (P.bev_x_max - p.x()) / d.x();
    const Eigen::Vector3d a = H_img_from_floor_ * (p + sa * d).homogeneous();
    const Eigen::Vector3d b = H_img_from_floor_ * (p + sb * d).homogeneous();
    if (a.z() > 0 && b.z() > 0)
      s = cv::Vec4f(static_cast<float>(a.x() / a.z()), static_cast<float>(a.y() / a.z()),
                    static_cast<float>(b.x() / b.z()), static_cast<float>(b.y() / b.z()));
    return s;
  };
  r.left_nav = navSeg(oNL);
  r.right_nav = navSeg(oNR);

  // --- Reliability (eq. 8-10 on a data-driven floor mask in the bird's-eye view) ---
  // The width of each BEV row is measured on the image data (the floor-coloured run
  // around the aisle centre), not on the fitted lines: widths from the fitted lines
  // would be exactly linear and their variance would carry no information.
  const int bev_cols = static_cast<int>(std::round(2 * P.bev_y_half / P.bev_resolution));
  const int bev_rows = static_cast<int>(std::round((P.bev_x_max - P.bev_x_min) / P.bev_resolution));
  // BEV pixel (c, r) -> floor (x = x_max - r*res, y = y_half - c*res) -> ROI pixel.
  Eigen::Matrix3d T_floor_from_bev;
  T_floor_from_bev << 0, -P.bev_resolution, P.bev_x_max, -P.bev_resolution, 0, P.bev_y_half, 0, 0, 1;
  Eigen::Matrix3d T_roi_from_img = Eigen::Matrix3d::Identity();
  T_roi_from_img(0, 2) = -r.roi.x;
  T_roi_from_img(1, 2) = -r.roi.y;
  // The gamma-corrected image is the search map's size: full-resolution ROI px -> its px.
  Eigen::Matrix3d T_search_from_roi = Eigen::Matrix3d::Identity();
  T_search_from_roi(0, 0) = 1.0 / sx;
  T_search_from_roi(1, 1) = 1.0 / sy;
  T_search_from_roi(0, 2) = 0.5 / sx - 0.5;
  T_search_from_roi(1, 2) = 0.5 / sy - 0.5;
  const Eigen::Matrix3d H_search_from_bev = T_search_from_roi * T_roi_from_img * H_img_from_floor_ * T_floor_from_bev;
  cv::Matx33d Hm;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Hm(i, j) = H_search_from_bev(i, j);
  if (dec == 1) {
    cv::warpPerspective(roi_gamma_, bev_, Hm, cv::Size(bev_cols, bev_rows), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                        cv::BORDER_CONSTANT, cv::Scalar(0));
  } else {
    // The mapping only changes with the parameters and the homography: build the remap
    // tables once (what warpPerspective recomputes per pixel on every frame).
    if (bev_map1_.empty() || Hm != bev_map_H_ || bev_map1_.cols != bev_cols || bev_map1_.rows != bev_rows) {
      cv::Mat mx(bev_rows, bev_cols, CV_32F), my(bev_rows, bev_cols, CV_32F);
      for (int y = 0; y < bev_rows; ++y)
        for (int x = 0; x < bev_cols; ++x) {
          const double w = Hm(2, 0) * x + Hm(2, 1) * y + Hm(2, 2);
          const double iw = std::abs(w) > 1e-12 ? 1.0 / w : 0.0;
          // Behind the camera or at the horizon: far outside, so the constant border fills it.
          const bool ok = w > 1e-12;
          mx.at<float>(y, x) = ok ? static_cast<float>((Hm(0, 0) * x + Hm(0, 1) * y + Hm(0, 2)) * iw) : -1e6f;
          my.at<float>(y, x) = ok ? static_cast<float>((Hm(1, 0) * x + Hm(1, 1) * y + Hm(1, 2)) * iw) : -1e6f;
        }
      cv::convertMaps(mx, my, bev_map1_, bev_map2_, CV_16SC2);
      bev_map_H_ = Hm;
    }
    cv::remap(roi_gamma_, bev_, bev_map1_, bev_map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  }
  // Floor reference: median grey between the two navigation lines.
  std::vector<uchar>& ref_samples = ref_samples_;
  ref_samples.clear();
  std::vector<int>& row_centre = row_centre_;
  row_centre.assign(bev_rows, -1);
  auto inRoi = [&](const Eigen::Vector2d& f) {
    const Eigen::Vector3d q = H_img_from_floor_ * f.homogeneous();
    if (q.z() <= 0) return false;
    const double u = q.x() / q.z(), v = q.y() / q.z();
    return u >= r.roi.x + 1 && u < r.roi.x + r.roi.width - 1 && v >= r.roi.y + 1 && v < r.roi.y + r.roi.height - 1;
  };
  const double ymid = 0.5 * (oL + oR);
  for (int row = 0; row < bev_rows; ++row) {
    const double x = P.bev_x_max - row * P.bev_resolution;
    // Points of both fitted edges at this row must be seen, else the row is clipped by
    // the field of view rather than by the floor.
    const double s = (x - 0.0) / d.x();
    const Eigen::Vector2d cL = oL * n + s * d, cR = oR * n + s * d, cM = ymid * n + s * d;
    if (!inRoi(cL + 0.05 * n) || !inRoi(cR - 0.05 * n)) continue;
    const int c = static_cast<int>(std::round((P.bev_y_half - cM.y()) / P.bev_resolution));
    if (c < 0 || c >= bev_cols) continue;
    row_centre[row] = c;
    const int half = std::max(1, static_cast<int>(r.aisle_width / 6.0 / P.bev_resolution));
    const uchar* pr = bev_.ptr<uchar>(row);
    for (int k = std::max(0, c - half); k <= std::min(bev_cols - 1, c + half); k += 2) ref_samples.push_back(pr[k]);
  }
  std::vector<double>& widths = widths_;
  widths.clear();
  if (!ref_samples.empty()) {
    std::nth_element(ref_samples.begin(), ref_samples.begin() + ref_samples.size() / 2, ref_samples.end());
    const double ref = ref_samples[ref_samples.size() / 2];
    const int max_gap = 3;  // px of non-floor tolerated inside a run (texture, noise)
    for (int row = 0; row < bev_rows; ++row) {
      const int c = row_centre[row];
      if (c < 0) continue;
      const uchar* pr = bev_.ptr<uchar>(row);
      auto isFloor = [&](int k) { return std::abs(pr[k] - ref) <= P.floor_tolerance; };
      int lo = c, hi = c, gap = 0;
      for (int k = c; k >= 0; --k) {
        if (isFloor(k)) { lo = k; gap = 0; } else if (++gap > max_gap) break;
      }
      gap = 0;
      for (int k = c; k < bev_cols; ++k) {
        if (isFloor(k)) { hi = k; gap = 0; } else if (++gap > max_gap) break;
      }
      widths.push_back((hi - lo + 1) * P.bev_resolution);
    }
  }
  if (widths.size() >= 5) {
    double mean = 0;
    for (double w : widths) mean += w;
    mean /= widths.size();
    double var = 0;
    for (double w : widths) var += (w - mean) * (w - mean);
    // eq. 9 sums over rows; we divide by the row count so that D_V does not depend on
    // the BEV resolution or extent (one bound pair serves every configuration).
    r.width_variance = var / widths.size();
    r.reliability_paper = normalizeDecreasing(r.width_variance, P.d_min, P.d_max);
  } else {
    r.reliability_paper = 0.0;
  }
  // Improved model: geometric consistency of the two edges (parallel on the floor, the
  // house's width, a tight line fit). Measured on simulated frames (doc/VISION.md) it
  // ranks the real lateral error far better than the width variance (Spearman -0.77 vs
  // -0.09): glare ruins the floor mask (and D_V) even when the edges are right.
  const double sig = P.parallel_sigma_deg * M_PI / 180.0;
  const double r_par = std::exp(-0.5 * (r.edge_parallelism / sig) * (r.edge_parallelism / sig));
  const double r_width =
      P.expected_width > 0
          ? std::clamp(1.0 - std::abs(r.aisle_width - P.expected_width) / (P.width_tolerance * P.expected_width), 0.0, 1.0)
          : 1.0;
  const double r_fit = normalizeDecreasing(r.edge_residual, P.residual_min_px, P.residual_max_px);
  r.reliability_improved = r_par * r_width * r_fit;
  r.reliability =
      (P.reliability_model == VisionReliabilityModel::Paper) ? r.reliability_paper : r.reliability_improved;
  r.valid = true;
  finish("ok");
}

cv::Mat VisionPipeline::renderOverlay(const cv::Mat& image_in, const VisionResult& res) const {
  // The result's pixels are rectified ones: draw them on the rectified frame.
  cv::Mat image = image_in;
  if (undistort_ && image_in.cols == camera_.width && image_in.rows == camera_.height)
    cv::remap(image_in, image, undist_map1_, undist_map2_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::Mat out;
  if (image.channels() == 1)
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  else if (image.data == image_in.data)
    out = image.clone();
  else
    out = image;
  cv::rectangle(out, res.roi, cv::Scalar(0, 200, 255), 1);
  for (const auto& s : res.segments)
    cv::line(out, cv::Point2f(s[0], s[1]), cv::Point2f(s[2], s[3]), cv::Scalar(255, 120, 0), 1, cv::LINE_AA);
  auto drawSeg = [&](const cv::Vec4f& s, const cv::Scalar& c, int th) {
    if (s == cv::Vec4f(0, 0, 0, 0)) return;
    cv::line(out, cv::Point2f(s[0], s[1]), cv::Point2f(s[2], s[3]), c, th, cv::LINE_AA);
  };
  if (res.has_left_edge) drawSeg(res.left_edge, cv::Scalar(0, 0, 255), 3);
  if (res.has_right_edge) drawSeg(res.right_edge, cv::Scalar(0, 0, 255), 3);
  if (res.valid) {
    drawSeg(res.left_nav, cv::Scalar(0, 255, 0), res.nav_line == NavLine::Left ? 3 : 1);
    drawSeg(res.right_nav, cv::Scalar(0, 255, 0), res.nav_line == NavLine::Right ? 3 : 1);
  }
  char buf[160];
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  auto text = [&](int row, const char* s, const cv::Scalar& c) {
    cv::putText(out, s, cv::Point(8, 20 + 20 * row), font, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(out, s, cv::Point(8, 20 + 20 * row), font, 0.5, c, 1, cv::LINE_AA);
  };
  std::snprintf(buf, sizeof(buf), "%s  lines %d  gamma %.2f  sat %.1f%%", res.valid ? "VALID" : res.reason.c_str(),
                res.n_lines, res.gamma, 100.0 * res.saturated_fraction);
  text(0, buf, res.valid ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255));
  if (res.valid) {
    std::snprintf(buf, sizeof(buf), "yaw %.2f deg (line %.2f)  offset %.1f cm  width %.2f m", res.yaw * 180 / M_PI,
                  res.yaw_line * 180 / M_PI, res.lateral_offset * 100, res.aisle_width);
    text(1, buf, cv::Scalar(255, 255, 255));
    std::snprintf(buf, sizeof(buf), "R %.2f  (paper %.2f, improved %.2f)  D_V %.2g m2", res.reliability,
                  res.reliability_paper, res.reliability_improved, res.width_variance);
    text(2, buf, cv::Scalar(255, 255, 255));
  }
  return out;
}

}  // namespace composite_nav
