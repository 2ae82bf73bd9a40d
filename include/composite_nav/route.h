/**
 * @file route.h
 * @brief Inspection routes: the one route format (doc/ROUTES.md), its parser, and the
 *        construction of transit legs between aisles.
 *
 * ROS-free (libyaml for files). Coordinates in `map`, metres; dwell times in seconds.
 * A route is read into a *specification* (what the file says: aisles by their centre
 * line, transits given by their ends or by way points) and expanded into the legs the
 * navigator drives (expandRoute): a transit given by way points becomes straight legs from
 * the previous aisle's navigation line end, through the way points, to the next aisle's
 * navigation line start. The expansion depends on `nav_fraction` (where the navigation
 * lines lie), so it is redone whenever that changes; the number of legs does not change.
 *
 * Every problem throws RouteError with a one-line message naming the source, the line of
 * the file (when known), the leg and the key.
 */
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "composite_nav/laser_yaw.h"
#include "composite_nav/vision.h"

namespace composite_nav {

/** A bad route: message "<source>:<line>: leg <i> '<key>': <what>". */
class RouteError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/** One leg of an inspection route. */
struct RouteLeg {
  enum class Kind { Aisle = 0, Transit = 1 };
  Kind kind = Kind::Aisle;
  double x0 = 0, y0 = 0, x1 = 10, y1 = 0;  ///< aisle centre line (Aisle) or the path (Transit), map, m
  double width = 1.2;                      ///< aisle width, m (Aisle only)
  NavLine line = NavLine::Left;            ///< which navigation line to follow (Aisle only)
  /** Monitoring points: distance along the leg's path (m) and dwell time (s), increasing. */
  std::vector<std::pair<double, double>> stops;
  /**
   * Transit only, specification form: way points (map, m) between the previous aisle's
   * navigation-line end and the next aisle's navigation-line start. Empty: x0..y1 are the
   * transit's ends as given. Expanded legs never have way points.
   */
  std::vector<std::pair<double, double>> via;
  /// Transit only, specification form: the ends come from the neighbouring aisles (set
  /// when the file gives `via`, possibly an empty list: straight from one to the other).
  bool connect = false;
  int source_line = 0;  ///< line of the route file that defined this leg (0 = unknown)
};

/** The path the robot follows on a leg: the navigation line of an aisle, or the transit path. */
PathSegment legPath(const RouteLeg& leg, double nav_fraction);

/**
 * Expands a route specification into drivable legs (see the file comment). Throws
 * RouteError for a transit with way points that has no aisle before and after it, and for
 * zero-length legs.
 */
std::vector<RouteLeg> expandRoute(const std::vector<RouteLeg>& spec, double nav_fraction);

/**
 * A YAML (or parameter-server) tree with the line of each node, so that every error can
 * name where it is. Scalars keep their text; `quoted` tells a quoted scalar from a plain one.
 */
struct RouteNode {
  enum class Type { Scalar, Sequence, Mapping };
  Type type = Type::Scalar;
  std::string scalar;
  bool quoted = false;
  std::vector<RouteNode> items;                             ///< Sequence
  std::vector<std::pair<std::string, RouteNode>> members;   ///< Mapping, in file order
  int line = 0;                                             ///< 1-based; 0 = unknown
};

/** Parses YAML text into a RouteNode tree (libyaml). Throws RouteError with the line. */
RouteNode parseYaml(const std::string& text, const std::string& source);

/**
 * Reads a route specification from a tree: either a list of legs or a mapping with a
 * `route` list (and optional `name`, `description`). Unknown keys are errors (a typo must
 * not silently fall back to a default). Throws RouteError.
 */
std::vector<RouteLeg> routeFromNode(const RouteNode& root, const std::string& source);

/** parseYaml + routeFromNode. */
std::vector<RouteLeg> parseRoute(const std::string& yaml_text, const std::string& source);

/** Reads a route file (parseRoute of its contents; the source named in errors is the path). */
std::vector<RouteLeg> loadRouteFile(const std::string& path);

}  // namespace composite_nav
