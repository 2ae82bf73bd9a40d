// Occupancy grid: map_server loading, MRPT grid, distance transform, ray casting.
#include "composite_nav/grid_map.h"

#include <mrpt/maps/COccupancyGridMap2D.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "composite_nav/angles.h"

namespace composite_nav {

Pose2 compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrapAngle(a.yaw + b.yaw)};
}

Pose2 inverse(const Pose2& a) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return {-c * a.x - s * a.y, s * a.x - c * a.y, wrapAngle(-a.yaw)};
}

Pose2 between(const Pose2& a, const Pose2& b) { return compose(inverse(a), b); }

void OccupancyGridData::validate() const {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("map: width and height must be > 0 (got " + std::to_string(width) + " x " +
                                std::to_string(height) + ")");
  if (!std::isfinite(resolution) || resolution <= 0.0)
    throw std::invalid_argument("map: resolution must be finite and > 0 (got " + std::to_string(resolution) + ")");
  if (!std::isfinite(origin_x) || !std::isfinite(origin_y) || !std::isfinite(origin_yaw))
    throw std::invalid_argument("map: origin must be finite");
  if (static_cast<long long>(data.size()) != static_cast<long long>(width) * height)
    throw std::invalid_argument("map: data has " + std::to_string(data.size()) + " cells, width*height = " +
                                std::to_string(static_cast<long long>(width) * height));
  for (int8_t v : data)
    if (v < -1 || v > 100) throw std::invalid_argument("map: cell value " + std::to_string(v) + " outside -1..100");
}

bool identical(const OccupancyGridData& a, const OccupancyGridData& b) {
  return a.width == b.width && a.height == b.height && a.resolution == b.resolution && a.origin_x == b.origin_x &&
         a.origin_y == b.origin_y && a.origin_yaw == b.origin_yaw && a.data == b.data;
}

// ----------------------------------------------------------------------------- YAML
namespace {
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}
std::string unquote(std::string s) {
  s = trim(s);
  if (s.size() >= 2 && ((s.front() == '"' && s.back() == '"') || (s.front() == '\'' && s.back() == '\'')))
    return s.substr(1, s.size() - 2);
  return s;
}
double toDouble(const std::string& v, const std::string& key, const std::string& where) {
  try {
    size_t used = 0;
    const double d = std::stod(v, &used);
    if (trim(v.substr(used)).empty() && std::isfinite(d)) return d;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument(where + ": '" + key + "' is not a finite number: '" + v + "'");
}
}  // namespace

MapYaml parseMapYaml(const std::string& text, const std::string& where) {
  MapYaml y;
  bool have_image = false, have_res = false, have_origin = false;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    // Strip comments that are not inside quotes (map_server files rarely quote '#').
    bool q1 = false, q2 = false;
    for (size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '\'' && !q2) q1 = !q1;
      if (line[i] == '"' && !q1) q2 = !q2;
      if (line[i] == '#' && !q1 && !q2) {
        line.resize(i);
        break;
      }
    }
    line = trim(line);
    if (line.empty() || line == "---") continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) throw std::invalid_argument(where + ": cannot parse line '" + line + "'");
    const std::string key = trim(line.substr(0, colon));
    const std::string val = trim(line.substr(colon + 1));
    if (key == "image") {
      y.image = unquote(val);
      have_image = !y.image.empty();
    } else if (key == "resolution") {
      y.resolution = toDouble(val, key, where);
      have_res = true;
    } else if (key == "origin") {
      if (val.size() < 2 || val.front() != '[' || val.back() != ']')
        throw std::invalid_argument(where + ": 'origin' must be [x, y, yaw], got '" + val + "'");
      std::vector<double> o;
      std::istringstream ss(val.substr(1, val.size() - 2));
      std::string item;
      while (std::getline(ss, item, ',')) o.push_back(toDouble(trim(item), key, where));
      if (o.size() != 3) throw std::invalid_argument(where + ": 'origin' must have 3 entries [x, y, yaw]");
      for (int i = 0; i < 3; ++i) y.origin[i] = o[i];
      have_origin = true;
    } else if (key == "negate") {
      const std::string v = unquote(val);
      if (v == "0" || v == "false" || v == "False") y.negate = false;
      else if (v == "1" || v == "true" || v == "True") y.negate = true;
      else throw std::invalid_argument(where + ": 'negate' must be 0/1/true/false, got '" + v + "'");
    } else if (key == "occupied_thresh") {
      y.occupied_thresh = toDouble(val, key, where);
    } else if (key == "free_thresh") {
      y.free_thresh = toDouble(val, key, where);
    } else if (key == "mode") {
      y.mode = unquote(val);
    }  // other keys (e.g. "name") are ignored, as map_server does
  }
  if (!have_image) throw std::invalid_argument(where + ": missing 'image'");
  if (!have_res) throw std::invalid_argument(where + ": missing 'resolution'");
  if (!have_origin) throw std::invalid_argument(where + ": missing 'origin'");
  if (y.resolution <= 0) throw std::invalid_argument(where + ": 'resolution' must be > 0");
  if (!(y.free_thresh >= 0 && y.free_thresh < y.occupied_thresh && y.occupied_thresh <= 1))
    throw std::invalid_argument(where + ": need 0 <= free_thresh < occupied_thresh <= 1");
  if (y.mode != "trinary") throw std::invalid_argument(where + ": only mode 'trinary' is supported, got '" + y.mode + "'");
  return y;
}

OccupancyGridData gridFromImage(const std::vector<uint8_t>& grey, int width, int height, const MapYaml& y) {
  if (width <= 0 || height <= 0 || grey.size() != static_cast<size_t>(width) * height)
    throw std::invalid_argument("map image: empty or size mismatch");
  OccupancyGridData g;
  g.width = width;
  g.height = height;
  g.resolution = y.resolution;
  g.origin_x = y.origin[0];
  g.origin_y = y.origin[1];
  g.origin_yaw = y.origin[2];
  g.data.resize(grey.size());
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      const double v = grey[static_cast<size_t>(r) * width + c];
      const double p = y.negate ? v / 255.0 : (255.0 - v) / 255.0;
      int8_t out = -1;
      if (p > y.occupied_thresh) out = 100;
      else if (p < y.free_thresh) out = 0;
      // Image row 0 is the top; grid row 0 is the bottom.
      g.data[static_cast<size_t>(height - 1 - r) * width + c] = out;
    }
  }
  return g;
}

OccupancyGridData loadMapYaml(const std::string& yaml_path) {
  std::ifstream f(yaml_path);
  if (!f) throw std::runtime_error("map yaml: cannot open '" + yaml_path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  const MapYaml y = parseMapYaml(ss.str(), yaml_path);
  std::string img = y.image;
  if (img.front() != '/') {
    const auto slash = yaml_path.find_last_of('/');
    if (slash != std::string::npos) img = yaml_path.substr(0, slash + 1) + img;
  }
  const cv::Mat m = cv::imread(img, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw std::runtime_error("map yaml " + yaml_path + ": cannot read image '" + img + "'");
  cv::Mat grey;
  if (m.depth() != CV_8U) throw std::invalid_argument("map image '" + img + "': only 8-bit images are supported");
  if (m.channels() == 1) {
    grey = m;
  } else {
    // map_server averages the colour channels (alpha ignored).
    std::vector<cv::Mat> ch;
    cv::split(m, ch);
    cv::Mat acc = cv::Mat::zeros(m.size(), CV_32F);
    const int nc = std::min(3, m.channels());
    for (int i = 0; i < nc; ++i) cv::accumulate(ch[i], acc);
    acc.convertTo(grey, CV_8U, 1.0 / nc);
  }
  std::vector<uint8_t> buf(static_cast<size_t>(grey.rows) * grey.cols);
  for (int r = 0; r < grey.rows; ++r) std::copy(grey.ptr<uint8_t>(r), grey.ptr<uint8_t>(r) + grey.cols, &buf[r * grey.cols]);
  OccupancyGridData g = gridFromImage(buf, grey.cols, grey.rows, y);
  g.validate();
  return g;
}

void saveMapYaml(const OccupancyGridData& grid, const std::string& yaml_path, const std::string& pgm_name) {
  grid.validate();
  cv::Mat img(grid.height, grid.width, CV_8U);
  for (int r = 0; r < grid.height; ++r)
    for (int c = 0; c < grid.width; ++c) {
      const int v = grid.data[static_cast<size_t>(r) * grid.width + c];
      img.at<uint8_t>(grid.height - 1 - r, c) = v < 0 ? 205 : (v >= 65 ? 0 : (v <= 19 ? 254 : 205));
    }
  std::string dir;
  const auto slash = yaml_path.find_last_of('/');
  if (slash != std::string::npos) dir = yaml_path.substr(0, slash + 1);
  if (!cv::imwrite(dir + pgm_name, img)) throw std::runtime_error("cannot write " + dir + pgm_name);
  std::ofstream f(yaml_path);
  if (!f) throw std::runtime_error("cannot write " + yaml_path);
  f.precision(10);
  f << "image: " << pgm_name << "\nresolution: " << grid.resolution << "\norigin: [" << grid.origin_x << ", "
    << grid.origin_y << ", " << grid.origin_yaw << "]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
}

OccupancyGridData gridFromMrpt(const mrpt::maps::COccupancyGridMap2D& m, double unknown_band) {
  OccupancyGridData g;
  g.width = static_cast<int>(m.getSizeX());
  g.height = static_cast<int>(m.getSizeY());
  g.resolution = m.getResolution();
  g.origin_x = m.getXMin();
  g.origin_y = m.getYMin();
  g.data.resize(static_cast<size_t>(g.width) * g.height);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const double p = m.getCell(x, y);
      g.data[static_cast<size_t>(y) * g.width + x] =
          std::abs(p - 0.5) < unknown_band ? int8_t(-1) : static_cast<int8_t>(std::lround(100.0 * (1.0 - p)));
    }
  return g;
}

// ----------------------------------------------------------------------------- GridMap
GridMap::GridMap(const OccupancyGridData& grid, int occupied_value) : grid_(grid), occupied_value_(occupied_value) {
  grid_.validate();
  if (occupied_value < 1 || occupied_value > 100) throw std::invalid_argument("map: occupied_value must be in 1..100");
  const int W = grid_.width, H = grid_.height;
  cv::Mat free_mask(H, W, CV_8U);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const int v = grid_.data[static_cast<size_t>(r) * W + c];
      const bool occ = v >= occupied_value_;
      n_occupied_ += occ;
      n_free_ += (v >= 0 && v < occupied_value_ / 2);
      free_mask.at<uint8_t>(r, c) = occ ? 0 : 255;
    }
  dist_cells_.assign(static_cast<size_t>(W) * H, 1e6f);
  if (n_occupied_ > 0) {
    cv::Mat dist;
    cv::distanceTransform(free_mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    for (int r = 0; r < H; ++r) std::copy(dist.ptr<float>(r), dist.ptr<float>(r) + W, &dist_cells_[r * W]);
  }

  mrpt_ = std::make_shared<mrpt::maps::COccupancyGridMap2D>();
  const double res = grid_.resolution;
  // setSize rounds (max-min)/res; half a cell of slack keeps the count exact.
  mrpt_->setSize(0.0, W * res, 0.0, H * res, res, 0.5f);
  if (static_cast<int>(mrpt_->getSizeX()) != W || static_cast<int>(mrpt_->getSizeY()) != H)
    mrpt_->setSize(0.0, (W - 0.5) * res, 0.0, (H - 0.5) * res, res, 0.5f);
  if (static_cast<int>(mrpt_->getSizeX()) != W || static_cast<int>(mrpt_->getSizeY()) != H)
    throw std::runtime_error("map: MRPT grid size mismatch (" + std::to_string(mrpt_->getSizeX()) + " x " +
                             std::to_string(mrpt_->getSizeY()) + ")");
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const int v = grid_.data[static_cast<size_t>(r) * W + c];
      mrpt_->setCell(c, r, v < 0 ? 0.5f : static_cast<float>(1.0 - v / 100.0));
    }
}

GridMap::~GridMap() = default;

Extent GridMap::extent() const {
  const double w = grid_.width * grid_.resolution, h = grid_.height * grid_.resolution;
  Extent e{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
           -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const auto& c : {Pose2{0, 0, 0}, Pose2{w, 0, 0}, Pose2{0, h, 0}, Pose2{w, h, 0}}) {
    const Pose2 m = gridToMap(c);
    e.x_min = std::min(e.x_min, m.x);
    e.y_min = std::min(e.y_min, m.y);
    e.x_max = std::max(e.x_max, m.x);
    e.y_max = std::max(e.y_max, m.y);
  }
  return e;
}

int GridMap::valueAt(double mx, double my) const {
  const Pose2 g = mapToGrid({mx, my, 0.0});
  const int c = static_cast<int>(std::floor(g.x / grid_.resolution));
  const int r = static_cast<int>(std::floor(g.y / grid_.resolution));
  if (c < 0 || r < 0 || c >= grid_.width || r >= grid_.height) return -1;
  return grid_.data[static_cast<size_t>(r) * grid_.width + c];
}

double GridMap::distance(double mx, double my, double outside) const {
  const Pose2 g = mapToGrid({mx, my, 0.0});
  const int c = static_cast<int>(std::floor(g.x / grid_.resolution));
  const int r = static_cast<int>(std::floor(g.y / grid_.resolution));
  if (c < 0 || r < 0 || c >= grid_.width || r >= grid_.height) return outside;
  return dist_cells_[static_cast<size_t>(r) * grid_.width + c] * grid_.resolution;
}

std::vector<float> GridMap::raycast(const Pose2& sensor, double angle_min, double angle_increment, int n,
                                    double range_max) const {
  std::vector<float> out(std::max(0, n), std::numeric_limits<float>::infinity());
  const Pose2 s = mapToGrid(sensor);
  const double res = grid_.resolution;
  const int W = grid_.width, H = grid_.height;
  const double ox = s.x / res, oy = s.y / res;  // in cells
  const double max_cells = range_max / res;
  for (int i = 0; i < n; ++i) {
    const double a = s.yaw + angle_min + i * angle_increment;
    const double dx = std::cos(a), dy = std::sin(a);
    int cx = static_cast<int>(std::floor(ox)), cy = static_cast<int>(std::floor(oy));
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    const double tdx = dx != 0 ? std::abs(1.0 / dx) : 1e30, tdy = dy != 0 ? std::abs(1.0 / dy) : 1e30;
    double tx = dx != 0 ? ((dx > 0 ? (cx + 1 - ox) : (ox - cx)) * tdx) : 1e30;
    double ty = dy != 0 ? ((dy > 0 ? (cy + 1 - oy) : (oy - cy)) * tdy) : 1e30;
    double t = 0.0;
    while (t <= max_cells) {
      if (cx < 0 || cy < 0 || cx >= W || cy >= H) break;
      if (grid_.data[static_cast<size_t>(cy) * W + cx] >= occupied_value_) {
        if (t <= max_cells) out[i] = static_cast<float>(t * res);
        break;
      }
      if (tx < ty) {
        t = tx;
        tx += tdx;
        cx += sx;
      } else {
        t = ty;
        ty += tdy;
        cy += sy;
      }
    }
  }
  return out;
}

}  // namespace composite_nav
