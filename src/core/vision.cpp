#include "composite_nav/vision.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <limits>
#include <cmath>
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

  // --- ROI and grey ---------------------------------------------------------------
  auto t0 = Clock::now();
  // Never assign the caller's image to a member buffer: a later cvtColor into that
  // buffer would write through into the caller's (possibly freed) memory.
  if (image.channels() == 3) cv::cvtColor(image, gray_, cv::COLOR_BGR2GRAY);
  cv::Mat gray = image.channels() == 3 ? gray_ : image;
  r.timings.preprocess = msSince(t0);
  if (undistort_) {
    // Everything downstream works on grey only, so undistorting the grey image gives
    // the same result as undistorting the colour frame at a third of the cost.
    // Replicating the border (rather than filling black) keeps the rectified corners
    // that fall outside the raw frame from drawing artificial edges for Canny.
    t0 = Clock::now();
    cv::remap(gray, rectified_, undist_map1_, undist_map2_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    gray = rectified_;
    r.timings.undistort = msSince(t0);
  }
  t0 = Clock::now();
  const int x0 = static_cast<int>(std::floor(P.roi_left * image.cols));
  const int x1 = static_cast<int>(std::ceil(P.roi_right * image.cols));
  const int y0 = static_cast<int>(std::floor(P.roi_top * image.rows));
  const int y1 = static_cast<int>(std::ceil(P.roi_bottom * image.rows));
  r.roi = cv::Rect(x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0)) & cv::Rect(0, 0, image.cols, image.rows);
  const cv::Mat roi = gray(r.roi);
  r.roi_mean = cv::mean(roi)[0];
  {
    cv::Mat sat;
    cv::compare(roi, P.saturation_level, sat, cv::CMP_GE);
    r.saturated_fraction = static_cast<double>(cv::countNonZero(sat)) / roi.total();
  }
  r.timings.preprocess += msSince(t0);

  // --- Adaptive gamma (eq. 3-4) ----------------------------------------------------
  t0 = Clock::now();
  r.gamma = P.gamma_enabled ? adaptiveGamma(r.roi_mean, P.gamma_min, P.gamma_max) : 1.0;
  if (P.gamma_enabled)
    cv::LUT(roi, gammaLut(r.gamma), roi_gamma_);
  else
    roi.copyTo(roi_gamma_);
  r.timings.gamma = msSince(t0);

  // --- Canny + Hough ---------------------------------------------------------------
  t0 = Clock::now();
  if (P.blur_kernel > 1) cv::GaussianBlur(roi_gamma_, blurred_, cv::Size(P.blur_kernel, P.blur_kernel), 0);
  cv::Canny(P.blur_kernel > 1 ? blurred_ : roi_gamma_, edges_, P.canny_low, P.canny_high);
  r.timings.canny = msSince(t0);
  t0 = Clock::now();
  std::vector<cv::Vec4i> lines;
  cv::HoughLinesP(edges_, lines, P.hough_rho, P.hough_theta_deg * M_PI / 180.0, P.hough_threshold,
                  P.hough_min_length, P.hough_max_gap);
  r.timings.hough = msSince(t0);

  // --- Edge selection: extreme slopes after sanity filters --------------------------
  t0 = Clock::now();
  std::vector<Seg> left, right;
  const double mid = 0.5 * image.cols;
  for (const auto& l : lines) {
    cv::Point2d a(l[0] + r.roi.x, l[1] + r.roi.y), b(l[2] + r.roi.x, l[3] + r.roi.y);
    r.segments.emplace_back(static_cast<float>(a.x), static_cast<float>(a.y), static_cast<float>(b.x),
                            static_cast<float>(b.y));
    if (a.y < b.y) std::swap(a, b);  // lo first
    Seg s{a, b, 0, std::hypot(b.x - a.x, b.y - a.y)};
    const double du = b.x - a.x, dv = b.y - a.y;  // dv <= 0 (going up)
    const double ang = std::atan2(std::abs(dv), std::abs(du)) * 180.0 / M_PI;
    if (s.length < P.hough_min_length || ang < P.min_angle_deg || ang > P.max_angle_deg) continue;
    s.slope = (std::abs(du) < 1e-9) ? -std::numeric_limits<double>::infinity() : dv / du;
    // A left aisle edge rises to the right (upper end right of the lower end): dv/du < 0.
    if (du > 0 && s.lo.x < mid + P.side_margin * image.cols)
      left.push_back(s);
    else if (du < 0 && s.lo.x > mid - P.side_margin * image.cols)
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
    std::vector<EdgeFit> out;
    const size_t k_max = P.edge_pairing ? static_cast<size_t>(P.edge_candidates) : 1;
    for (size_t k = 0; k < side.size() && out.size() < k_max; ++k) {
      bool dup = false;
      for (const EdgeFit& e : out) {
        const cv::Point2d a(e.seg[0], e.seg[1]), b(e.seg[2], e.seg[3]);
        dup = dup || (pointLineDistance(side[k].lo, a, b) <= P.edge_merge_px &&
                      pointLineDistance(side[k].hi, a, b) <= P.edge_merge_px);
      }
      if (dup) continue;
      const EdgeFit f = fitEdge(side[k], side, P.edge_merge_px);
      if (f.ok) out.push_back(f);
    }
    return out;
  };
  const std::vector<EdgeFit> hl = hypotheses(left), hr = hypotheses(right);
  EdgeFit fl = hl.empty() ? EdgeFit{} : hl[0], fr = hr.empty() ? EdgeFit{} : hr[0];
  if (P.edge_pairing && hl.size() + hr.size() > 2) {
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
  }
  r.has_left_edge = fl.ok;
  r.has_right_edge = fr.ok;
  r.left_edge = fl.seg;
  r.right_edge = fr.seg;
  if (fl.ok && fr.ok) r.edge_residual = std::sqrt(0.5 * (fl.residual * fl.residual + fr.residual * fr.residual));
  r.timings.select = msSince(t0);

  auto finish = [&](const char* reason) {
    r.reason = reason;
    r.timings.total = msSince(t_start);
    return r;
  };
  if (!fl.ok && !fr.ok) return finish("no_edges");
  if (!fl.ok) return finish("no_left_edge");
  if (!fr.ok) return finish("no_right_edge");

  // --- Floor geometry --------------------------------------------------------------
  t0 = Clock::now();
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
  const Eigen::Matrix3d H_roi_from_bev = T_roi_from_img * H_img_from_floor_ * T_floor_from_bev;
  cv::Matx33d Hm;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Hm(i, j) = H_roi_from_bev(i, j);
  cv::warpPerspective(roi_gamma_, bev_, Hm, cv::Size(bev_cols, bev_rows), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  // Floor reference: median grey between the two navigation lines.
  std::vector<uchar> ref_samples;
  std::vector<int> row_centre(bev_rows, -1);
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
  std::vector<double> widths;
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
  r.timings.reliability = msSince(t0);
  r.valid = true;
  return finish("ok");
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
