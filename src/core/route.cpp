#include "composite_nav/route.h"

#include <yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

namespace composite_nav {

namespace {

// One place that formats every route error, so that they all read alike and name where.
[[noreturn]] void fail(const std::string& source, int line, int leg, const std::string& key, const std::string& what) {
  std::ostringstream os;
  os << source;
  if (line > 0) os << ":" << line;
  os << ":";
  if (leg >= 0) os << " leg " << leg;
  if (!key.empty()) os << " '" << key << "'";
  os << ": " << what;
  throw RouteError(os.str());
}

struct Ctx {
  const std::string& source;
  int leg;
};

double number(const RouteNode& n, const Ctx& c, const std::string& key) {
  if (n.type != RouteNode::Type::Scalar || n.quoted) fail(c.source, n.line, c.leg, key, "must be a number");
  const char* s = n.scalar.c_str();
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(s, &end);
  if (n.scalar.empty() || *end != '\0') fail(c.source, n.line, c.leg, key, "must be a number, got '" + n.scalar + "'");
  if (!std::isfinite(d) || errno == ERANGE) fail(c.source, n.line, c.leg, key, "must be finite, got '" + n.scalar + "'");
  return d;
}

std::string text(const RouteNode& n, const Ctx& c, const std::string& key) {
  if (n.type != RouteNode::Type::Scalar) fail(c.source, n.line, c.leg, key, "must be a string");
  return n.scalar;
}

std::pair<double, double> point(const RouteNode& n, const Ctx& c, const std::string& key) {
  if (n.type != RouteNode::Type::Sequence || n.items.size() != 2) fail(c.source, n.line, c.leg, key, "must be [x, y]");
  return {number(n.items[0], c, key + "[0]"), number(n.items[1], c, key + "[1]")};
}

const RouteNode* member(const RouteNode& map, const std::string& key) {
  for (const auto& m : map.members)
    if (m.first == key) return &m.second;
  return nullptr;
}

RouteLeg legFromNode(const RouteNode& l, const std::string& source, int i) {
  const Ctx c{source, i};
  if (l.type != RouteNode::Type::Mapping) fail(source, l.line, i, "", "must be a mapping of keys");
  RouteLeg leg;
  leg.source_line = l.line;
  if (const RouteNode* k = member(l, "kind")) {
    const std::string s = text(*k, c, "kind");
    if (s == "aisle")
      leg.kind = RouteLeg::Kind::Aisle;
    else if (s == "transit")
      leg.kind = RouteLeg::Kind::Transit;
    else
      fail(source, k->line, i, "kind", "must be aisle or transit, got '" + s + "'");
  }
  const bool aisle = leg.kind == RouteLeg::Kind::Aisle;
  const std::set<std::string> allowed =
      aisle ? std::set<std::string>{"kind", "start", "end", "width", "line", "stops"}
            : std::set<std::string>{"kind", "start", "end", "via", "stops"};
  std::set<std::string> seen;
  for (const auto& m : l.members) {
    if (!allowed.count(m.first))
      fail(source, m.second.line, i, m.first,
           std::string("unknown key for ") + (aisle ? "an aisle" : "a transit") + " leg");
    if (!seen.insert(m.first).second) fail(source, m.second.line, i, m.first, "given twice");
  }
  const RouteNode* start = member(l, "start");
  const RouteNode* end = member(l, "end");
  const RouteNode* via = member(l, "via");
  if (via) {
    if (start || end) fail(source, via->line, i, "via", "give either 'via' or 'start' and 'end', not both");
    if (via->type != RouteNode::Type::Sequence) fail(source, via->line, i, "via", "must be a list of [x, y]");
    leg.connect = true;
    for (size_t k = 0; k < via->items.size(); ++k)
      leg.via.push_back(point(via->items[k], c, "via[" + std::to_string(k) + "]"));
  } else {
    if (!start || !end) fail(source, l.line, i, start ? "end" : "start", "required");
    std::tie(leg.x0, leg.y0) = point(*start, c, "start");
    std::tie(leg.x1, leg.y1) = point(*end, c, "end");
    if (!(std::hypot(leg.x1 - leg.x0, leg.y1 - leg.y0) > 1e-6))
      fail(source, end->line, i, "end", "coincides with 'start' (zero-length leg)");
  }
  if (const RouteNode* w = member(l, "width")) {
    leg.width = number(*w, c, "width");
    if (!(leg.width > 0)) fail(source, w->line, i, "width", "must be > 0");
  } else if (aisle) {
    fail(source, l.line, i, "width", "required for an aisle (m)");
  }
  if (const RouteNode* s = member(l, "line")) {
    const std::string v = text(*s, c, "line");
    if (v == "left")
      leg.line = NavLine::Left;
    else if (v == "right")
      leg.line = NavLine::Right;
    else
      fail(source, s->line, i, "line", "must be left or right, got '" + v + "'");
  } else if (aisle) {
    fail(source, l.line, i, "line", "required for an aisle (left or right)");
  }
  if (const RouteNode* st = member(l, "stops")) {
    if (st->type != RouteNode::Type::Sequence) fail(source, st->line, i, "stops", "must be a list of [along_m, dwell_s]");
    double prev = -1.0;
    for (size_t k = 0; k < st->items.size(); ++k) {
      const std::string key = "stops[" + std::to_string(k) + "]";
      const RouteNode& s = st->items[k];
      if (s.type != RouteNode::Type::Sequence || s.items.size() != 2) fail(source, s.line, i, key, "must be [along_m, dwell_s]");
      const double along = number(s.items[0], c, key + "[0]"), dwell = number(s.items[1], c, key + "[1]");
      if (along < 0 || dwell < 0) fail(source, s.line, i, key, "must be non-negative");
      if (along < prev) fail(source, s.line, i, key, "is not in increasing order along the leg");
      if (!via && along > std::hypot(leg.x1 - leg.x0, leg.y1 - leg.y0))
        fail(source, s.line, i, key, "lies beyond the end of the leg");
      prev = along;
      leg.stops.emplace_back(along, dwell);
    }
  }
  return leg;
}

// libyaml document -> RouteNode (lines 1-based).
RouteNode fromYaml(yaml_document_t* doc, yaml_node_t* n, const std::string& source, int depth) {
  if (!n) fail(source, 0, -1, "", "empty document");
  RouteNode out;
  out.line = static_cast<int>(n->start_mark.line) + 1;
  if (depth > 32) fail(source, out.line, -1, "", "nested too deeply");
  switch (n->type) {
    case YAML_SCALAR_NODE:
      out.type = RouteNode::Type::Scalar;
      out.scalar.assign(reinterpret_cast<const char*>(n->data.scalar.value), n->data.scalar.length);
      out.quoted = n->data.scalar.style != YAML_PLAIN_SCALAR_STYLE;
      break;
    case YAML_SEQUENCE_NODE:
      out.type = RouteNode::Type::Sequence;
      for (yaml_node_item_t* it = n->data.sequence.items.start; it < n->data.sequence.items.top; ++it)
        out.items.push_back(fromYaml(doc, yaml_document_get_node(doc, *it), source, depth + 1));
      break;
    case YAML_MAPPING_NODE:
      out.type = RouteNode::Type::Mapping;
      for (yaml_node_pair_t* p = n->data.mapping.pairs.start; p < n->data.mapping.pairs.top; ++p) {
        yaml_node_t* k = yaml_document_get_node(doc, p->key);
        if (!k || k->type != YAML_SCALAR_NODE) fail(source, out.line, -1, "", "mapping keys must be plain words");
        out.members.emplace_back(std::string(reinterpret_cast<const char*>(k->data.scalar.value), k->data.scalar.length),
                                 fromYaml(doc, yaml_document_get_node(doc, p->value), source, depth + 1));
      }
      break;
    default:
      fail(source, out.line, -1, "", "empty YAML node");
  }
  return out;
}

void checkLength(const RouteLeg& l, const std::string& what, int i) {
  if (!(std::hypot(l.x1 - l.x0, l.y1 - l.y0) > 1e-6))
    fail("route", l.source_line, i, "", what + " has zero length");
}

}  // namespace

PathSegment legPath(const RouteLeg& leg, double frac) {
  PathSegment p{leg.x0, leg.y0, leg.x1, leg.y1};
  const double dx = leg.x1 - leg.x0, dy = leg.y1 - leg.y0, n = std::hypot(dx, dy);
  if (!(n > 0)) throw std::invalid_argument("route leg has zero length");
  if (leg.kind == RouteLeg::Kind::Transit) return p;
  const double nx = -dy / n, ny = dx / n;  // left normal
  // The robot's left line lies width * (1/2 - frac) left of the centre line, its right line
  // as far to the right (doc/CONVENTIONS.md).
  const double off = (leg.line == NavLine::Left ? 1.0 : -1.0) * leg.width * (0.5 - frac);
  return PathSegment{leg.x0 + off * nx, leg.y0 + off * ny, leg.x1 + off * nx, leg.y1 + off * ny};
}

std::vector<RouteLeg> expandRoute(const std::vector<RouteLeg>& spec, double nav_fraction) {
  if (spec.empty()) throw RouteError("route is empty");
  std::vector<RouteLeg> out;
  for (size_t i = 0; i < spec.size(); ++i) {
    const RouteLeg& l = spec[i];
    if (l.kind == RouteLeg::Kind::Aisle || !l.connect) {
      checkLength(l, "leg", static_cast<int>(i));
      out.push_back(l);
      continue;
    }
    // Way points: from the previous aisle's navigation line end to the next one's start, so
    // that the transit leads exactly onto the line the robot is to follow next.
    if (i == 0 || i + 1 >= spec.size() || spec[i - 1].kind != RouteLeg::Kind::Aisle ||
        spec[i + 1].kind != RouteLeg::Kind::Aisle)
      fail("route", l.source_line, static_cast<int>(i), "via", "a transit with way points needs an aisle before and after it");
    const PathSegment a = legPath(spec[i - 1], nav_fraction), b = legPath(spec[i + 1], nav_fraction);
    std::vector<std::pair<double, double>> pts{{a.x1, a.y1}};
    for (const auto& p : l.via) pts.push_back(p);
    pts.emplace_back(b.x0, b.y0);
    for (size_t k = 0; k + 1 < pts.size(); ++k) {
      RouteLeg t;
      t.kind = RouteLeg::Kind::Transit;
      std::tie(t.x0, t.y0) = pts[k];
      std::tie(t.x1, t.y1) = pts[k + 1];
      t.source_line = l.source_line;
      if (k == 0) t.stops = l.stops;  // along the first straight part
      if (!(std::hypot(t.x1 - t.x0, t.y1 - t.y0) > 1e-6))
        fail("route", l.source_line, static_cast<int>(i), "via[" + std::to_string(k) + "]",
             "repeats the previous point (zero-length transit)");
      out.push_back(t);
    }
  }
  return out;
}

RouteNode parseYaml(const std::string& text, const std::string& source) {
  yaml_parser_t parser;
  yaml_document_t doc;
  if (!yaml_parser_initialize(&parser)) throw RouteError(source + ": cannot initialise the YAML parser");
  yaml_parser_set_input_string(&parser, reinterpret_cast<const unsigned char*>(text.data()), text.size());
  if (!yaml_parser_load(&parser, &doc)) {
    const std::string msg = parser.problem ? parser.problem : "unknown error";
    const int line = static_cast<int>(parser.problem_mark.line) + 1;
    yaml_parser_delete(&parser);
    fail(source, line, -1, "", "YAML error: " + msg);
  }
  std::unique_ptr<yaml_document_t, void (*)(yaml_document_t*)> doc_guard(&doc, &yaml_document_delete);
  std::unique_ptr<yaml_parser_t, void (*)(yaml_parser_t*)> parser_guard(&parser, &yaml_parser_delete);
  return fromYaml(&doc, yaml_document_get_root_node(&doc), source, 0);
}

std::vector<RouteLeg> routeFromNode(const RouteNode& root, const std::string& source) {
  const RouteNode* legs = &root;
  if (root.type == RouteNode::Type::Mapping) {
    for (const auto& m : root.members)
      if (m.first != "route" && m.first != "name" && m.first != "description")
        fail(source, m.second.line, -1, m.first, "unknown top-level key (expected route, name, description)");
    legs = member(root, "route");
    if (!legs) fail(source, root.line, -1, "route", "required: the list of legs");
  }
  if (legs->type != RouteNode::Type::Sequence) fail(source, legs->line, -1, "route", "must be a list of legs");
  if (legs->items.empty()) fail(source, legs->line, -1, "route", "is empty");
  std::vector<RouteLeg> route;
  for (size_t i = 0; i < legs->items.size(); ++i) route.push_back(legFromNode(legs->items[i], source, static_cast<int>(i)));
  for (size_t i = 0; i < route.size(); ++i)
    if (route[i].connect && (i == 0 || i + 1 == route.size() || route[i - 1].kind != RouteLeg::Kind::Aisle ||
                                  route[i + 1].kind != RouteLeg::Kind::Aisle))
      fail(source, route[i].source_line, static_cast<int>(i), "via", "a transit with way points needs an aisle before and after it");
  return route;
}

std::vector<RouteLeg> parseRoute(const std::string& yaml_text, const std::string& source) {
  return routeFromNode(parseYaml(yaml_text, source), source);
}

std::vector<RouteLeg> loadRouteFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw RouteError(path + ": cannot open route file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parseRoute(ss.str(), path);
}

}  // namespace composite_nav
