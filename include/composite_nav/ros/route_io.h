/**
 * @file route_io.h
 * @brief Routes from the parameter server: the `~route` parameter (the same legs as a route
 *        file, doc/ROUTES.md, loaded with <rosparam>) or `~route_file`. One parser: the
 *        parameter's XmlRpc tree is turned into the core's RouteNode tree and read by
 *        composite_nav::routeFromNode, exactly as a file is.
 */
#pragma once

#include <ros/node_handle.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <string>
#include <vector>

#include "composite_nav/route.h"

namespace composite_nav {
namespace ros_conv {

/** XmlRpc -> RouteNode (no line numbers: the parameter server keeps none). */
RouteNode nodeFromXmlRpc(const XmlRpc::XmlRpcValue& value);

/** Parses an XmlRpc list of legs (or a struct with `route`). Throws RouteError. */
std::vector<RouteLeg> routeFromXmlRpc(const XmlRpc::XmlRpcValue& value);

/**
 * The route specification of a node: `~route` if set, else the file `~route_file`. Throws
 * RouteError (naming the parameter) when neither is usable.
 */
std::vector<RouteLeg> loadRoute(const ros::NodeHandle& pnh);

}  // namespace ros_conv
}  // namespace composite_nav
