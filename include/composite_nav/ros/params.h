/**
 * @file params.h
 * @brief Parameter structs <-> ROS, by the structs' field visitor (params/struct_body.h): the
 *        dynamic_reconfigure config of a node -> its core struct, and a preset -> the
 *        parameter server. Field names are the config's names (both come from one table).
 */
#pragma once

#include <ros/node_handle.h>

#include <boost/any.hpp>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace composite_nav {
namespace ros_conv {

/**
 * The core struct from a generated dynamic_reconfigure config: every field of P's table is
 * read by name. Throws std::invalid_argument naming a field the config lacks (a table and a
 * .cfg out of step: the build regenerates the .cfg from the table, so this means a stale build).
 */
template <class P, class Config>
P paramsFromConfig(const Config& c) {
  std::map<std::string, boost::any> values;
  for (const auto& d : Config::__getParamDescriptions__()) {
    boost::any v;
    d->getValue(c, v);
    values[d->name] = v;
  }
  P p;
  P::visitFields([&](const char* name, auto member, double, double) {
    const auto it = values.find(name);
    if (it == values.end()) throw std::invalid_argument(std::string("reconfigure config has no parameter ") + name);
    using T = std::remove_reference_t<decltype(p.*member)>;
    if constexpr (std::is_enum_v<T>)
      p.*member = static_cast<T>(boost::any_cast<int>(it->second));
    else
      p.*member = boost::any_cast<T>(it->second);
  });
  return p;
}

/**
 * Writes every field of `p` to `nh` (as `~name`) unless the parameter is already set there,
 * so explicit values win over a preset. Enums are written as their integer value.
 */
template <class P>
void setUnsetParams(ros::NodeHandle& nh, const P& p) {
  P::visitFields([&](const char* name, auto member, double, double) {
    if (nh.hasParam(name)) return;
    using T = std::remove_reference_t<decltype(p.*member)>;
    if constexpr (std::is_enum_v<T>)
      nh.setParam(name, static_cast<int>(p.*member));
    else
      nh.setParam(name, p.*member);
  });
}

}  // namespace ros_conv
}  // namespace composite_nav
