/**
 * @file grid_map.h
 * @brief 2D occupancy grid for the laser localizer: map_server YAML + PGM/PNG loading,
 *        nav_msgs/OccupancyGrid-like raw arrays, the MRPT grid, a distance transform
 *        of the occupied cells, and an exact ray caster (for tests, benches, simulation).
 *
 * ROS-free (MRPT + OpenCV). Frames: `map` as in doc/CONVENTIONS.md. The grid's own frame
 * G has its origin at the outer corner of cell (0, 0) and its axes along the cell rows /
 * columns; the map pose of G is the YAML/OccupancyGrid `origin` (x, y, yaw). With yaw = 0
 * (the usual case) G is `map` shifted by the origin. All public functions take and return
 * `map` coordinates; only mrptMap() lives in G.
 *
 * Cell values follow nav_msgs/OccupancyGrid: -1 unknown, 0 free ... 100 occupied, row-major,
 * row 0 at the origin (the bottom row of the image).
 *
 * Thread safety: a GridMap is immutable after construction except for the MRPT map's
 * internal caches; concurrent const use of raycast()/distance() is safe.
 */
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mrpt::maps {
class COccupancyGridMap2D;
}

namespace composite_nav {

/** A planar pose (m, m, rad). */
struct Pose2 {
  double x = 0.0, y = 0.0, yaw = 0.0;
};
/** a (+) b: b expressed in a's frame, composed. */
Pose2 compose(const Pose2& a, const Pose2& b);
/** Inverse of a pose. */
Pose2 inverse(const Pose2& a);
/** b relative to a: inverse(a) (+) b (the increment in a's frame). */
Pose2 between(const Pose2& a, const Pose2& b);

/** A nav_msgs/OccupancyGrid without ROS: what the `map` topic carries. */
struct OccupancyGridData {
  int width = 0;            ///< cells along x of the grid frame
  int height = 0;           ///< cells along y
  double resolution = 0.0;  ///< m per cell
  double origin_x = 0.0, origin_y = 0.0, origin_yaw = 0.0;  ///< pose of cell (0,0)'s corner in map
  std::vector<int8_t> data;  ///< width*height values, -1 or 0..100, row-major from the bottom row
  /** Throws std::invalid_argument naming the problem (zero size, resolution not finite
   *  and > 0, data size != width*height, values outside -1..100, non-finite origin). */
  void validate() const;
};

/** True when a and b are the same map: size, resolution, origin and every cell equal. */
bool identical(const OccupancyGridData& a, const OccupancyGridData& b);

/** Axis-aligned bounds in `map` (m). */
struct Extent {
  double x_min = 0.0, y_min = 0.0, x_max = 0.0, y_max = 0.0;
  /** (x, y) within the bounds grown by `margin` (m) on every side. */
  bool contains(double x, double y, double margin = 0.0) const {
    return x >= x_min - margin && x <= x_max + margin && y >= y_min - margin && y <= y_max + margin;
  }
};

/** The fields of a map_server YAML file (flat mapping; mode trinary only). */
struct MapYaml {
  std::string image;       ///< path, relative to the YAML's folder unless absolute
  double resolution = 0.0;  ///< m per pixel
  double origin[3] = {0.0, 0.0, 0.0};  ///< x, y, yaw of the lower-left pixel
  bool negate = false;      ///< false: white = free, black = occupied
  double occupied_thresh = 0.65;  ///< occupancy probability above which a cell is occupied
  double free_thresh = 0.196;     ///< below which it is free
  std::string mode = "trinary";
};

/** Parses the text of a map_server YAML file (a flat mapping: `key: value`, `origin:
 *  [x, y, yaw]`, comments). Throws std::invalid_argument naming a missing/bad key; `where`
 *  is used in the messages. */
MapYaml parseMapYaml(const std::string& text, const std::string& where = "map yaml");

/** map_server's trinary conversion of an 8-bit grey image (row 0 = top): p = (255 - v)/255
 *  (v/255 with negate); p > occupied_thresh -> 100, p < free_thresh -> 0, else -1. */
OccupancyGridData gridFromImage(const std::vector<uint8_t>& grey, int width, int height, const MapYaml& y);

/** Loads a map_server YAML + PGM/PNG (cv::imread; colour images are averaged to grey).
 *  Throws std::runtime_error for unreadable files, std::invalid_argument for bad content. */
OccupancyGridData loadMapYaml(const std::string& yaml_path);

/** Writes a map_server pair (PGM, trinary: 0 occupied, 254 free, 205 unknown); for tests
 *  and the simulator. Throws std::runtime_error on I/O failure. */
void saveMapYaml(const OccupancyGridData& grid, const std::string& yaml_path, const std::string& pgm_name);

/** Converts an MRPT grid (probability of free space per cell) to OccupancyGridData:
 *  value = round(100 * (1 - p_free)); cells within `unknown_band` of 0.5 -> -1. */
OccupancyGridData gridFromMrpt(const mrpt::maps::COccupancyGridMap2D& m, double unknown_band = 0.02);

class GridMap {
 public:
  /** Cells with value >= occupied_value are obstacles (distance transform, ray casting,
   *  MRPT free-space sampling excludes them). Validates the grid (throws). */
  explicit GridMap(const OccupancyGridData& grid, int occupied_value = 50);
  ~GridMap();
  GridMap(const GridMap&) = delete;
  GridMap& operator=(const GridMap&) = delete;

  const OccupancyGridData& data() const { return grid_; }
  double resolution() const { return grid_.resolution; }
  Pose2 origin() const { return {grid_.origin_x, grid_.origin_y, grid_.origin_yaw}; }
  int occupiedCells() const { return n_occupied_; }
  int freeCells() const { return n_free_; }

  /** The MRPT grid in the grid frame G (p_free = 1 - value/100, unknown 0.5). */
  const std::shared_ptr<mrpt::maps::COccupancyGridMap2D>& mrptMap() const { return mrpt_; }

  /** Bounds of the grid's four corners in `map` (rotated by the origin yaw), m. */
  Extent extent() const;

  Pose2 mapToGrid(const Pose2& p) const { return between(origin(), p); }
  Pose2 gridToMap(const Pose2& p) const { return compose(origin(), p); }

  /** Cell value at a map point; -1 outside the grid. */
  int valueAt(double mx, double my) const;
  /** Distance from a map point to the nearest obstacle cell (m); `outside` off the grid. */
  double distance(double mx, double my, double outside = 1e9) const;
  /** Distance transform in cells, row-major like data (for the likelihood field). */
  const std::vector<float>& distanceCells() const { return dist_cells_; }

  /** Ray-casts a scan from a sensor pose in map: beam i at sensor.yaw + angle_min + i*inc.
   *  Returns the range to the first obstacle cell's boundary, +inf where none is hit within
   *  range_max or the ray leaves the grid. Exact cell traversal (Amanatides-Woo). */
  std::vector<float> raycast(const Pose2& sensor, double angle_min, double angle_increment, int n,
                             double range_max) const;

 private:
  OccupancyGridData grid_;
  int occupied_value_;
  int n_occupied_ = 0, n_free_ = 0;
  std::vector<float> dist_cells_;
  std::shared_ptr<mrpt::maps::COccupancyGridMap2D> mrpt_;
};

}  // namespace composite_nav
