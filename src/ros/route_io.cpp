// Routes from the parameter server, read by the core's one route parser.
#include "composite_nav/ros/route_io.h"

#include <cstdio>
#include <sstream>

namespace composite_nav {
namespace ros_conv {

namespace {
using XmlRpc::XmlRpcValue;

RouteNode scalar(const std::string& s, bool quoted) {
  RouteNode n;
  n.type = RouteNode::Type::Scalar;
  n.scalar = s;
  n.quoted = quoted;
  return n;
}

RouteNode convert(const XmlRpcValue& v, int depth) {
  if (depth > 32) throw RouteError("~route: nested too deeply");
  XmlRpcValue& m = const_cast<XmlRpcValue&>(v);  // XmlRpc's accessors are not const
  switch (v.getType()) {
    case XmlRpcValue::TypeInt:
      return scalar(std::to_string(static_cast<int>(m)), false);
    case XmlRpcValue::TypeDouble: {
      char b[64];
      std::snprintf(b, sizeof b, "%.17g", static_cast<double>(m));
      return scalar(b, false);
    }
    case XmlRpcValue::TypeBoolean:
      return scalar(static_cast<bool>(m) ? "true" : "false", false);
    case XmlRpcValue::TypeString:
      // Strings are where a name is expected (kind, line); numbers never arrive as strings.
      return scalar(static_cast<std::string>(m), true);
    case XmlRpcValue::TypeArray: {
      RouteNode n;
      n.type = RouteNode::Type::Sequence;
      for (int i = 0; i < v.size(); ++i) n.items.push_back(convert(v[i], depth + 1));
      return n;
    }
    case XmlRpcValue::TypeStruct: {
      RouteNode n;
      n.type = RouteNode::Type::Mapping;
      for (auto it = m.begin(); it != m.end(); ++it) n.members.emplace_back(it->first, convert(it->second, depth + 1));
      return n;
    }
    default:
      throw RouteError("~route: unsupported value type (dates and binary data are not route data)");
  }
}
}  // namespace

RouteNode nodeFromXmlRpc(const XmlRpcValue& value) { return convert(value, 0); }

std::vector<RouteLeg> routeFromXmlRpc(const XmlRpcValue& value) {
  return routeFromNode(nodeFromXmlRpc(value), "~route");
}

std::vector<RouteLeg> loadRoute(const ros::NodeHandle& pnh) {
  XmlRpcValue v;
  std::string file;
  if (pnh.getParam("route", v)) return routeFromXmlRpc(v);
  if (pnh.getParam("route_file", file) && !file.empty()) return loadRouteFile(file);
  throw RouteError("set ~route (list of legs) or ~route_file (a route YAML file, doc/ROUTES.md)");
}

}  // namespace ros_conv
}  // namespace composite_nav
