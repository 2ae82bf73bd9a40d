// Route loading from XmlRpc (the ~route parameter) and from YAML files (config/routes).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "composite_nav/ros/route_io.h"

using composite_nav::NavLine;
using composite_nav::RouteLeg;
using composite_nav::ros_conv::routeFromXmlRpc;
using composite_nav::ros_conv::routeFromYamlFile;
using XmlRpc::XmlRpcValue;

namespace {
XmlRpcValue pt(double x, double y) {
  XmlRpcValue v;
  v[0] = x;
  v[1] = y;
  return v;
}
XmlRpcValue aisleLeg() {
  XmlRpcValue l;
  l["kind"] = std::string("aisle");
  l["start"] = pt(3.0, 5.75);
  l["end"] = pt(16.0, 5.75);
  l["width"] = 1.3;
  l["line"] = std::string("right");
  XmlRpcValue stops;
  XmlRpcValue s0;
  s0[0] = 2;  // int accepted
  s0[1] = 1.5;
  stops[0] = s0;
  l["stops"] = stops;
  return l;
}
std::string writeTemp(const std::string& text) {
  char name[] = "/tmp/cn_route_XXXXXX";
  const int fd = mkstemp(name);
  if (fd >= 0) close(fd);
  std::ofstream(name) << text;
  return name;
}
}  // namespace

TEST(RouteIo, ParsesAisleAndTransit) {
  XmlRpcValue r;
  r[0] = aisleLeg();
  XmlRpcValue t;
  t["kind"] = std::string("transit");
  t["start"] = pt(16, 5.5);
  t["end"] = pt(18, 8.0);
  r[1] = t;
  const auto route = routeFromXmlRpc(r);
  ASSERT_EQ(route.size(), 2u);
  EXPECT_EQ(route[0].kind, RouteLeg::Kind::Aisle);
  EXPECT_DOUBLE_EQ(route[0].x0, 3.0);
  EXPECT_DOUBLE_EQ(route[0].y1, 5.75);
  EXPECT_DOUBLE_EQ(route[0].width, 1.3);
  EXPECT_EQ(route[0].line, NavLine::Right);
  ASSERT_EQ(route[0].stops.size(), 1u);
  EXPECT_DOUBLE_EQ(route[0].stops[0].first, 2.0);
  EXPECT_DOUBLE_EQ(route[0].stops[0].second, 1.5);
  EXPECT_EQ(route[1].kind, RouteLeg::Kind::Transit);
  EXPECT_DOUBLE_EQ(route[1].width, RouteLeg{}.width);  // default kept
}

TEST(RouteIo, RejectsBadRoutesNamingTheField) {
  auto expectMsg = [](XmlRpcValue r, const std::string& needle) {
    try {
      routeFromXmlRpc(r);
      ADD_FAILURE() << "no exception, expected: " << needle;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectMsg(XmlRpcValue(3), "list of legs");
  XmlRpcValue empty;
  empty.setSize(0);
  expectMsg(empty, "empty");
  XmlRpcValue r;
  r[0] = aisleLeg();
  r[0]["kind"] = std::string("corridor");
  expectMsg(r, "leg 0: kind");
  r[0] = aisleLeg();
  r[0]["line"] = std::string("middle");
  expectMsg(r, "leg 0: line");
  r[0] = aisleLeg();
  r[0]["start"] = pt(16.0, 5.75);
  expectMsg(r, "coincide");
  r[0] = aisleLeg();
  r[0]["width"] = -1.0;
  expectMsg(r, "width");
  r[0] = aisleLeg();
  r[0]["end"] = std::string("far");
  expectMsg(r, "end must be [x, y]");
  r[0] = aisleLeg();
  r[0]["start"][0] = std::nan("");
  expectMsg(r, "finite");
  r[0] = aisleLeg();
  r[1] = aisleLeg();
  r[1].clear();
  r[1]["start"] = pt(0, 0);
  expectMsg(r, "leg 1: start and end are required");
  r = XmlRpcValue();
  r[0] = aisleLeg();
  XmlRpcValue s1;
  s1[0] = 1.0;
  s1[1] = 1.0;
  r[0]["stops"][1] = s1;  // 1.0 after 2.0
  expectMsg(r, "increasing");
}

#ifdef CN_HAVE_LIBYAML
TEST(RouteIo, YamlFileListOrRouteKey) {
  const std::string a = writeTemp(
      "route:\n"
      "  - {kind: aisle, start: [3, 5.75], end: [16.0, 5.75], width: 1.3, line: right, stops: [[4.0, 2.0], [8, 2]]}\n"
      "  - kind: transit\n"
      "    start: [16.0, 5.5]\n"
      "    end: [18.0, 8.5]\n");
  const auto r1 = routeFromYamlFile(a);
  ASSERT_EQ(r1.size(), 2u);
  EXPECT_EQ(r1[0].line, NavLine::Right);
  EXPECT_DOUBLE_EQ(r1[0].x0, 3.0);
  ASSERT_EQ(r1[0].stops.size(), 2u);
  EXPECT_DOUBLE_EQ(r1[0].stops[1].first, 8.0);
  EXPECT_EQ(r1[1].kind, RouteLeg::Kind::Transit);
  EXPECT_DOUBLE_EQ(r1[1].y1, 8.5);
  const std::string b = writeTemp("- {start: [0, 0], end: [10, 0]}\n");
  EXPECT_EQ(routeFromYamlFile(b).size(), 1u);
  const std::string c = writeTemp("route: [ {start: [0, 0], end: [10, 0]\n");
  EXPECT_THROW(routeFromYamlFile(c), std::invalid_argument);  // YAML syntax error
  const std::string d = writeTemp("route: [{start: [0, 0], end: [10, 0], line: \"left\", width: '1.2'}]\n");
  EXPECT_THROW(routeFromYamlFile(d), std::invalid_argument);  // quoted number stays a string
  EXPECT_THROW(routeFromYamlFile("/nonexistent/route.yaml"), std::invalid_argument);
  for (const auto& f : {a, b, c, d}) std::remove(f.c_str());
}

TEST(RouteIo, ShippedRoutesLoad) {
  for (const char* name : {"sim_aisle1.yaml", "sim_short.yaml", "sim_house.yaml"}) {
    const std::string path = std::string(CN_SOURCE_DIR) + "/config/routes/" + name;
    EXPECT_NO_THROW({
      const auto r = routeFromYamlFile(path);
      EXPECT_FALSE(r.empty()) << path;
    }) << path;
  }
}
#endif
