/**
 * @file route_io.h
 * @brief Inspection routes from the parameter server (XmlRpc) or a YAML file.
 *
 * A route is a list of legs; each leg is a struct with
 *   kind:  "aisle" (default) | "transit"
 *   start: [x, y]  end: [x, y]   (map, m; for an aisle: its centre line)
 *   width: aisle width, m (aisle only, default 1.2)
 *   line:  "left" (default) | "right"   (navigation line, aisle only)
 *   stops: [[along_m, dwell_s], ...]    (monitoring points, optional, increasing along)
 * Integers are accepted wherever a double is expected. Every problem throws
 * std::invalid_argument naming the leg index and the field, so a launch with a bad route
 * fails loudly instead of driving something else.
 */
#pragma once

#include <xmlrpcpp/XmlRpcValue.h>

#include <string>
#include <vector>

#include "composite_nav/navigation.h"

namespace composite_nav {
namespace ros_conv {

/** Parses an XmlRpc array of legs (the `~route` parameter). Throws std::invalid_argument. */
std::vector<RouteLeg> routeFromXmlRpc(const XmlRpc::XmlRpcValue& value);

/**
 * Loads a route YAML file: either a top-level list of legs or a mapping with a `route`
 * (or `legs`) key holding that list. Throws std::invalid_argument (also for I/O errors).
 * Implemented with the parameter server's own YAML reader (rosparam), so the file format
 * is exactly what `<rosparam command="load">` accepts.
 */
std::vector<RouteLeg> routeFromYamlFile(const std::string& path);

}  // namespace ros_conv
}  // namespace composite_nav
