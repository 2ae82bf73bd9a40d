// The route format (doc/ROUTES.md): parsing, one-line errors naming the line and the key,
// and the construction of transits from way points. ROS-free.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "composite_nav/route.h"

using composite_nav::expandRoute;
using composite_nav::legPath;
using composite_nav::loadRouteFile;
using composite_nav::NavLine;
using composite_nav::parseRoute;
using composite_nav::RouteError;
using composite_nav::RouteLeg;

namespace {
// The message of the RouteError that parsing `text` throws ("" if none).
std::string errorOf(const std::string& text) {
  try {
    parseRoute(text, "r.yaml");
  } catch (const RouteError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Route, ParsesAislesTransitsAndStops) {
  const auto r = parseRoute(
      "route:\n"
      "  - {kind: aisle, start: [3, 5.75], end: [16.0, 5.75], width: 1.3, line: right, stops: [[4.0, 2.0], [8, 2]]}\n"
      "  - kind: transit\n"
      "    start: [16.0, 5.5]\n"
      "    end: [18.0, 8.5]\n",
      "r.yaml");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].kind, RouteLeg::Kind::Aisle);
  EXPECT_EQ(r[0].line, NavLine::Right);
  EXPECT_DOUBLE_EQ(r[0].x0, 3.0);
  EXPECT_DOUBLE_EQ(r[0].width, 1.3);
  ASSERT_EQ(r[0].stops.size(), 2u);
  EXPECT_DOUBLE_EQ(r[0].stops[1].first, 8.0);
  EXPECT_EQ(r[0].source_line, 2);
  EXPECT_EQ(r[1].kind, RouteLeg::Kind::Transit);
  EXPECT_DOUBLE_EQ(r[1].y1, 8.5);
  EXPECT_EQ(r[1].source_line, 3);
  // A bare list of legs is a route too.
  EXPECT_EQ(parseRoute("- {kind: transit, start: [0, 0], end: [10, 0]}\n", "r.yaml").size(), 1u);
}

TEST(Route, ErrorsNameTheLineTheLegAndTheKey) {
  const std::string head = "route:\n";
  const std::string good = "  - {kind: aisle, start: [3, 5], end: [16, 5], width: 1.3, line: left}\n";
  // Each case: the route text and the words the one-line error must contain.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {head + good + "  - {kind: aisle, start: [3, 5], end: [16, 5], widht: 1.3, line: left}\n",
       "r.yaml:3: leg 1 'widht': unknown key"},
      {head + good + "  - {kind: aisle, start: [3, 5], end: [16, 5], width: -1, line: left}\n",
       "r.yaml:3: leg 1 'width': must be > 0"},
      {head + "  - {kind: corridor, start: [3, 5], end: [16, 5]}\n", "r.yaml:2: leg 0 'kind': must be aisle or transit"},
      {head + "  - {kind: aisle, start: [3, 5], end: [16, 5], width: 1.3, line: middle}\n", "leg 0 'line': must be left or right"},
      {head + "  - {kind: aisle, start: [3, 5], end: [3, 5], width: 1.3, line: left}\n", "leg 0 'end': coincides"},
      {head + "  - {kind: aisle, start: [3, 5], end: far, width: 1.3, line: left}\n", "'end': must be [x, y]"},
      {head + "  - {kind: aisle, start: [3, nan], end: [16, 5], width: 1.3, line: left}\n", "'start[1]': must be finite"},
      {head + "  - {kind: aisle, start: [3, 5], end: [16, 5], width: '1.3', line: left}\n", "'width': must be a number"},
      {head + "  - {kind: aisle, start: [3, 5], width: 1.3, line: left}\n", "leg 0 'end': required"},
      {head + "  - {kind: aisle, start: [3, 5], end: [16, 5], line: left}\n", "leg 0 'width': required"},
      {head + "  - {kind: aisle, start: [3, 5], end: [16, 5], width: 1.3, line: left, stops: [[4, 1], [2, 1]]}\n",
       "'stops[1]': is not in increasing order"},
      {head + "  - {kind: aisle, start: [3, 5], end: [16, 5], width: 1.3, line: left, stops: [[40, 1]]}\n",
       "'stops[0]': lies beyond the end"},
      {head + good + "  - {kind: transit, via: [[18, 5]]}\n", "leg 1 'via': a transit with way points needs an aisle"},
      {head + "  - {kind: transit, via: [[18, 5]], start: [1, 1]}\n", "'via': give either"},
      {"legs:\n" + good, "r.yaml:2: 'legs': unknown top-level key"},
      {"route: []\n", "'route': is empty"},
      {"route: [ {start: [0, 0]\n", "YAML error"},
  };
  for (const auto& c : cases) {
    const std::string msg = errorOf(c.first);
    EXPECT_NE(msg.find(c.second), std::string::npos) << "route:\n" << c.first << "error: '" << msg << "'\nwanted: " << c.second;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  }
  EXPECT_THROW(loadRouteFile("/nonexistent/route.yaml"), RouteError);
}

TEST(Route, LegPathIsTheNavigationLineAThirdInFromTheEdge) {
  RouteLeg a;
  a.x0 = 3;
  a.y0 = 5.75;
  a.x1 = 16;
  a.y1 = 5.75;
  a.width = 1.3;
  a.line = NavLine::Right;
  const auto p = legPath(a, 1.0 / 3.0);
  EXPECT_NEAR(p.y0, 5.75 - 1.3 / 6.0, 1e-12);  // driving +x the right line is the south one
  a.line = NavLine::Left;
  EXPECT_NEAR(legPath(a, 1.0 / 3.0).y0, 5.75 + 1.3 / 6.0, 1e-12);
  std::swap(a.x0, a.x1);  // driving -x, the robot's left is -y
  EXPECT_NEAR(legPath(a, 1.0 / 3.0).y0, 5.75 - 1.3 / 6.0, 1e-12);
}

TEST(Route, TransitWayPointsJoinTheNavigationLines) {
  const auto spec = parseRoute(
      "route:\n"
      "  - {kind: aisle, start: [3.0, 3.0], end: [16.0, 3.0], width: 1.2, line: left}\n"
      "  - {kind: transit, via: [[18.0, 3.2], [18.0, 8.3]]}\n"
      "  - {kind: aisle, start: [20.0, 8.5], end: [33.0, 8.5], width: 1.2, line: right}\n",
      "r.yaml");
  ASSERT_EQ(spec.size(), 3u);
  EXPECT_TRUE(spec[1].connect);
  const auto legs = expandRoute(spec, 1.0 / 3.0);
  // aisle, three straight transits (end of line 1 -> via0 -> via1 -> start of line 2), aisle
  ASSERT_EQ(legs.size(), 5u);
  EXPECT_EQ(legs[1].kind, RouteLeg::Kind::Transit);
  EXPECT_NEAR(legs[1].x0, 16.0, 1e-12);
  EXPECT_NEAR(legs[1].y0, 3.2, 1e-12);  // 3.0 + 1.2/6
  EXPECT_NEAR(legs[2].y1, 8.3, 1e-12);
  EXPECT_NEAR(legs[3].x1, 20.0, 1e-12);
  EXPECT_NEAR(legs[3].y1, 8.3, 1e-12);  // 8.5 - 1.2/6: the right line driving +x
  for (const auto& l : legs) EXPECT_FALSE(l.connect);
  // A different nav_fraction moves the transits' ends with the lines; the count stays.
  const auto legs2 = expandRoute(spec, 0.25);
  ASSERT_EQ(legs2.size(), 5u);
  EXPECT_NEAR(legs2[1].y0, 3.0 + 1.2 * 0.25, 1e-12);
  // An empty way-point list joins the two lines directly.
  const auto direct = expandRoute(parseRoute("route:\n"
                                             "  - {kind: aisle, start: [3, 3], end: [16, 3], width: 1.2, line: left}\n"
                                             "  - {kind: transit, via: []}\n"
                                             "  - {kind: aisle, start: [17, 3.4], end: [30, 3.4], width: 1.2, line: right}\n",
                                             "r.yaml"),
                                  1.0 / 3.0);
  ASSERT_EQ(direct.size(), 3u);
  EXPECT_NEAR(direct[1].y1, 3.4 - 0.2, 1e-12);
  // A way point on the line's end gives a zero-length transit: refused.
  EXPECT_THROW(expandRoute(parseRoute("route:\n"
                                      "  - {kind: aisle, start: [3, 3], end: [16, 3], width: 1.2, line: left}\n"
                                      "  - {kind: transit, via: [[16, 3.2]]}\n"
                                      "  - {kind: aisle, start: [16, 8], end: [30, 8], width: 1.2, line: left}\n",
                                      "r.yaml"),
                           1.0 / 3.0),
               RouteError);
}

TEST(Route, ShippedRoutesLoadAndExpand) {
  for (const char* name : {"sim_aisle1.yaml", "sim_short.yaml", "sim_house.yaml", "strong_light.yaml",
                           "waterlogged.yaml", "nominal.yaml", "mixed_house.yaml"}) {
    const std::string path = std::string(CN_SOURCE_DIR) + "/config/routes/" + name;
    EXPECT_NO_THROW({
      const auto r = expandRoute(loadRouteFile(path), 1.0 / 3.0);
      EXPECT_FALSE(r.empty()) << path;
    }) << path;
  }
}
