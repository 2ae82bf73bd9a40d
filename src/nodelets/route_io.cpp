// Route loading: XmlRpc (parameter server) -> std::vector<RouteLeg>, and a YAML file
// read with libyaml into the same XmlRpc shape so there is one parser of the leg format.
#include "composite_nav/ros/route_io.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#ifdef CN_HAVE_LIBYAML
#include <yaml.h>
#endif

namespace composite_nav {
namespace ros_conv {

namespace {
using XmlRpc::XmlRpcValue;

[[noreturn]] void fail(int leg, const std::string& what) {
  throw std::invalid_argument("route leg " + std::to_string(leg) + ": " + what);
}

double number(const XmlRpcValue& v, int leg, const std::string& field) {
  double d;
  if (v.getType() == XmlRpcValue::TypeDouble)
    d = static_cast<double>(const_cast<XmlRpcValue&>(v));
  else if (v.getType() == XmlRpcValue::TypeInt)
    d = static_cast<int>(const_cast<XmlRpcValue&>(v));
  else
    fail(leg, field + " must be a number");
  if (!std::isfinite(d)) fail(leg, field + " must be finite");
  return d;
}

std::string text(const XmlRpcValue& v, int leg, const std::string& field) {
  if (v.getType() != XmlRpcValue::TypeString) fail(leg, field + " must be a string");
  return static_cast<std::string>(const_cast<XmlRpcValue&>(v));
}

void point(const XmlRpcValue& v, int leg, const std::string& field, double* x, double* y) {
  if (v.getType() != XmlRpcValue::TypeArray || v.size() != 2) fail(leg, field + " must be [x, y]");
  *x = number(v[0], leg, field + "[0]");
  *y = number(v[1], leg, field + "[1]");
}
}  // namespace

std::vector<RouteLeg> routeFromXmlRpc(const XmlRpcValue& value) {
  if (value.getType() != XmlRpcValue::TypeArray) throw std::invalid_argument("route must be a list of legs");
  if (value.size() == 0) throw std::invalid_argument("route is empty");
  std::vector<RouteLeg> route;
  for (int i = 0; i < value.size(); ++i) {
    const XmlRpcValue& l = value[i];
    if (l.getType() != XmlRpcValue::TypeStruct) fail(i, "must be a mapping");
    RouteLeg leg;
    if (l.hasMember("kind")) {
      const std::string k = text(l["kind"], i, "kind");
      if (k == "aisle")
        leg.kind = RouteLeg::Kind::Aisle;
      else if (k == "transit")
        leg.kind = RouteLeg::Kind::Transit;
      else
        fail(i, "kind must be aisle or transit, got '" + k + "'");
    }
    if (!l.hasMember("start") || !l.hasMember("end")) fail(i, "start and end are required");
    point(l["start"], i, "start", &leg.x0, &leg.y0);
    point(l["end"], i, "end", &leg.x1, &leg.y1);
    if (!(std::hypot(leg.x1 - leg.x0, leg.y1 - leg.y0) > 0)) fail(i, "start and end coincide");
    if (l.hasMember("width")) {
      leg.width = number(l["width"], i, "width");
      if (!(leg.width > 0)) fail(i, "width must be > 0");
    }
    if (l.hasMember("line")) {
      const std::string s = text(l["line"], i, "line");
      if (s == "left")
        leg.line = NavLine::Left;
      else if (s == "right")
        leg.line = NavLine::Right;
      else
        fail(i, "line must be left or right, got '" + s + "'");
    }
    if (l.hasMember("stops")) {
      const XmlRpcValue& st = l["stops"];
      if (st.getType() != XmlRpcValue::TypeArray) fail(i, "stops must be a list of [along_m, dwell_s]");
      double prev = -1e300;
      for (int k = 0; k < st.size(); ++k) {
        const std::string f = "stops[" + std::to_string(k) + "]";
        if (st[k].getType() != XmlRpcValue::TypeArray || st[k].size() != 2) fail(i, f + " must be [along_m, dwell_s]");
        const double along = number(st[k][0], i, f + "[0]"), dwell = number(st[k][1], i, f + "[1]");
        if (along < 0 || dwell < 0) fail(i, f + " must be non-negative");
        if (along < prev) fail(i, f + " is not in increasing order along the leg");
        prev = along;
        leg.stops.emplace_back(along, dwell);
      }
    }
    route.push_back(leg);
  }
  return route;
}

#ifdef CN_HAVE_LIBYAML
namespace {
// libyaml document tree -> XmlRpcValue, typing plain scalars like YAML 1.1 core (int,
// float, bool, else string). Quoted scalars stay strings.
XmlRpcValue toXml(yaml_document_t* doc, yaml_node_t* n, int depth) {
  if (!n || depth > 32) throw std::invalid_argument("route file: malformed or too deeply nested YAML");
  XmlRpcValue out;
  switch (n->type) {
    case YAML_SCALAR_NODE: {
      const std::string s(reinterpret_cast<const char*>(n->data.scalar.value), n->data.scalar.length);
      if (n->data.scalar.style != YAML_PLAIN_SCALAR_STYLE) return XmlRpcValue(s);
      if (s == "true" || s == "True") return XmlRpcValue(true);
      if (s == "false" || s == "False") return XmlRpcValue(false);
      char* end = nullptr;
      const long iv = std::strtol(s.c_str(), &end, 10);
      if (!s.empty() && *end == '\0') return XmlRpcValue(static_cast<int>(iv));
      const double dv = std::strtod(s.c_str(), &end);
      if (!s.empty() && *end == '\0') return XmlRpcValue(dv);
      return XmlRpcValue(s);
    }
    case YAML_SEQUENCE_NODE: {
      out.setSize(0);
      int i = 0;
      for (yaml_node_item_t* it = n->data.sequence.items.start; it < n->data.sequence.items.top; ++it)
        out[i++] = toXml(doc, yaml_document_get_node(doc, *it), depth + 1);
      return out;
    }
    case YAML_MAPPING_NODE: {
      out.begin();  // makes it a struct even when empty
      for (yaml_node_pair_t* p = n->data.mapping.pairs.start; p < n->data.mapping.pairs.top; ++p) {
        yaml_node_t* k = yaml_document_get_node(doc, p->key);
        if (!k || k->type != YAML_SCALAR_NODE) throw std::invalid_argument("route file: mapping keys must be scalars");
        const std::string key(reinterpret_cast<const char*>(k->data.scalar.value), k->data.scalar.length);
        out[key] = toXml(doc, yaml_document_get_node(doc, p->value), depth + 1);
      }
      return out;
    }
    default:
      throw std::invalid_argument("route file: empty YAML node");
  }
}
}  // namespace

std::vector<RouteLeg> routeFromYamlFile(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw std::invalid_argument("cannot open route file '" + path + "'");
  yaml_parser_t parser;
  yaml_document_t doc;
  yaml_parser_initialize(&parser);
  yaml_parser_set_input_file(&parser, f.get());
  if (!yaml_parser_load(&parser, &doc)) {
    const std::string msg = parser.problem ? parser.problem : "unknown error";
    const size_t line = parser.problem_mark.line + 1;
    yaml_parser_delete(&parser);
    throw std::invalid_argument("route file '" + path + "': YAML error at line " + std::to_string(line) + ": " + msg);
  }
  XmlRpcValue root;
  try {
    root = toXml(&doc, yaml_document_get_root_node(&doc), 0);
  } catch (...) {
    yaml_document_delete(&doc);
    yaml_parser_delete(&parser);
    throw;
  }
  yaml_document_delete(&doc);
  yaml_parser_delete(&parser);
  if (root.getType() == XmlRpcValue::TypeStruct) {
    if (root.hasMember("route")) return routeFromXmlRpc(root["route"]);
    if (root.hasMember("legs")) return routeFromXmlRpc(root["legs"]);
    throw std::invalid_argument("route file '" + path + "': expected a list of legs or a 'route' key");
  }
  return routeFromXmlRpc(root);
}
#else
std::vector<RouteLeg> routeFromYamlFile(const std::string& path) {
  throw std::invalid_argument("route file '" + path +
                              "': built without libyaml; load it with <rosparam command=\"load\"> into ~route");
}
#endif

}  // namespace ros_conv
}  // namespace composite_nav
