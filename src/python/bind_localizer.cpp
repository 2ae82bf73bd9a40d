// Python bindings of the localizer core (composite_nav._core): params, maps, the filter,
// laser_yaw / laser_reliability. update() releases the GIL.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bind_params.h"

#include <cstring>

#include "composite_nav/grid_map.h"
#include "composite_nav/laser_yaw.h"
#include "composite_nav/localizer.h"

namespace py = pybind11;
using namespace composite_nav;

namespace {
OccupancyGridData gridFromArray(const py::array_t<int8_t, py::array::c_style | py::array::forcecast>& a,
                                double resolution, double ox, double oy, double oyaw) {
  if (a.ndim() != 2) throw std::invalid_argument("map array must be 2-D (rows = y from the origin, cols = x)");
  OccupancyGridData g;
  g.height = static_cast<int>(a.shape(0));
  g.width = static_cast<int>(a.shape(1));
  g.resolution = resolution;
  g.origin_x = ox;
  g.origin_y = oy;
  g.origin_yaw = oyaw;
  g.data.resize(static_cast<size_t>(a.size()));
  if (a.size()) std::memcpy(g.data.data(), a.data(), g.data.size());
  g.validate();
  return g;
}

py::array_t<int8_t> gridToArray(const OccupancyGridData& g) {
  py::array_t<int8_t> a({g.height, g.width});
  if (!g.data.empty()) std::memcpy(a.mutable_data(), g.data.data(), g.data.size());
  return a;
}

py::tuple poseTuple(const Pose2& p) { return py::make_tuple(p.x, p.y, p.yaw); }
}  // namespace

void bindLocalizer(py::module_& m) {
  py::enum_<LocalizerState>(m, "LocalizerState")
      .value("Uninitialized", LocalizerState::Uninitialized)
      .value("Initializing", LocalizerState::Initializing)
      .value("Tracking", LocalizerState::Tracking)
      .value("Lost", LocalizerState::Lost);

  auto lp = bindParams<LocalizerParams>(m, "LocalizerParams");
  lp.def_static("needs_reinit", &LocalizerParams::needsReinit);

  py::class_<OccupancyGridData>(m, "OccupancyGridData")
      .def_readonly("width", &OccupancyGridData::width)
      .def_readonly("height", &OccupancyGridData::height)
      .def_readonly("resolution", &OccupancyGridData::resolution)
      .def_readonly("origin_x", &OccupancyGridData::origin_x)
      .def_readonly("origin_y", &OccupancyGridData::origin_y)
      .def_readonly("origin_yaw", &OccupancyGridData::origin_yaw)
      .def_property_readonly("data", &gridToArray, "int8 array (height, width), row 0 at the origin");
  m.def("load_map_yaml", &loadMapYaml, py::arg("yaml_path"), "map_server YAML + PGM/PNG -> OccupancyGridData");
  m.def("map_from_array", &gridFromArray, py::arg("data"), py::arg("resolution"), py::arg("origin_x") = 0.0,
        py::arg("origin_y") = 0.0, py::arg("origin_yaw") = 0.0,
        "int8 grid (height, width; -1 unknown, 0..100; row 0 at the origin) -> OccupancyGridData");
  m.def("save_map_yaml", &saveMapYaml, py::arg("grid"), py::arg("yaml_path"), py::arg("pgm_name"));

  // Writable, so that a replay can rebuild an estimate from a recorded LocalizerStatus.
  py::class_<LocalizerEstimate>(m, "LocalizerEstimate")
      .def(py::init<>())
      .def_readwrite("valid", &LocalizerEstimate::valid)
      .def_readwrite("reason", &LocalizerEstimate::reason)
      .def_readwrite("filter_updated", &LocalizerEstimate::filter_updated)
      .def_readwrite("state", &LocalizerEstimate::state)
      .def_readwrite("stamp", &LocalizerEstimate::stamp)
      .def_property("x", [](const LocalizerEstimate& e) { return e.pose.x; }, [](LocalizerEstimate& e, double v) { e.pose.x = v; })
      .def_property("y", [](const LocalizerEstimate& e) { return e.pose.y; }, [](LocalizerEstimate& e, double v) { e.pose.y = v; })
      .def_property("yaw", [](const LocalizerEstimate& e) { return e.pose.yaw; }, [](LocalizerEstimate& e, double v) { e.pose.yaw = v; })
      .def_readwrite("covariance", &LocalizerEstimate::covariance)
      .def_readwrite("ellipse_major", &LocalizerEstimate::ellipse_major)
      .def_readwrite("ellipse_minor", &LocalizerEstimate::ellipse_minor)
      .def_readwrite("ellipse_angle", &LocalizerEstimate::ellipse_angle)
      .def_readwrite("particles", &LocalizerEstimate::particles)
      .def_readwrite("match_score", &LocalizerEstimate::match_score)
      .def_property_readonly("map_to_odom", [](const LocalizerEstimate& e) { return poseTuple(e.map_to_odom); })
      .def_readonly("beams_used", &LocalizerEstimate::beams_used)
      .def_readonly("ess", &LocalizerEstimate::ess)
      .def_readonly("w_slow", &LocalizerEstimate::w_slow)
      .def_readonly("w_fast", &LocalizerEstimate::w_fast)
      .def_readonly("injected", &LocalizerEstimate::injected)
      .def_readonly("tempering_stages", &LocalizerEstimate::tempering_stages);

  py::class_<Localizer>(m, "Localizer")
      .def(py::init<const LocalizerParams&>(), py::arg("params") = LocalizerParams{})
      .def("set_params", &Localizer::setParams, "validates, applies; returns True if it re-initialised")
      .def_property_readonly("params", &Localizer::params)
      .def("set_map", &Localizer::setMap, py::arg("grid"))
      .def("load_map", [](Localizer& l, const std::string& path) { l.setMap(loadMapYaml(path)); }, py::arg("yaml_path"))
      .def("set_map_array",
           [](Localizer& l, const py::array_t<int8_t, py::array::c_style | py::array::forcecast>& a, double res,
              double ox, double oy, double oyaw) { l.setMap(gridFromArray(a, res, ox, oy, oyaw)); },
           py::arg("data"), py::arg("resolution"), py::arg("origin_x") = 0.0, py::arg("origin_y") = 0.0,
           py::arg("origin_yaw") = 0.0)
      .def_property_readonly("has_map", &Localizer::hasMap)
      .def("init_gaussian", &Localizer::initGaussian, py::arg("x"), py::arg("y"), py::arg("yaw"), py::arg("cov_xx"),
           py::arg("cov_yy"), py::arg("cov_aa"))
      .def("init_global", &Localizer::initGlobal)
      .def("update",
           [](Localizer& l, double ox, double oy, double oyaw,
              const py::array_t<float, py::array::c_style | py::array::forcecast>& ranges, double angle_min,
              double angle_increment, double range_min, double range_max, double lx, double ly, double lyaw,
              double stamp) {
             if (ranges.ndim() != 1) throw std::invalid_argument("ranges must be 1-D");
             ScanInput s;
             s.ranges = ranges.data();
             s.n = static_cast<size_t>(ranges.size());
             s.angle_min = angle_min;
             s.angle_increment = angle_increment;
             s.range_min = range_min;
             s.range_max = range_max;
             s.stamp = stamp;
             py::gil_scoped_release nogil;
             return l.update({ox, oy, oyaw}, s, {lx, ly, lyaw});
           },
           py::arg("odom_x"), py::arg("odom_y"), py::arg("odom_yaw"), py::arg("ranges"), py::arg("angle_min"),
           py::arg("angle_increment"), py::arg("range_min"), py::arg("range_max"), py::arg("laser_x") = 0.12,
           py::arg("laser_y") = 0.0, py::arg("laser_yaw") = 0.0, py::arg("stamp") = 0.0,
           "odometry = cumulative odom->base_link pose; returns a LocalizerEstimate (never throws for bad data)")
      .def_property_readonly("state", &Localizer::state)
      .def_property_readonly("last", &Localizer::last)
      .def("particles", [](const Localizer& l) {
        const auto ps = l.particles();
        py::array_t<double> a({static_cast<py::ssize_t>(ps.size()), static_cast<py::ssize_t>(3)});
        auto r = a.mutable_unchecked<2>();
        for (size_t i = 0; i < ps.size(); ++i) {
          r(i, 0) = ps[i].x;
          r(i, 1) = ps[i].y;
          r(i, 2) = ps[i].yaw;
        }
        return a;
      }, "(N, 3) array of x, y, yaw in map")
      .def("raycast", [](const Localizer& l, double sx, double sy, double syaw, double angle_min, double inc, int n,
                         double range_max) {
        if (!l.map()) throw std::invalid_argument("raycast: no map");
        const auto r = l.map()->raycast({sx, sy, syaw}, angle_min, inc, n, range_max);
        return py::array_t<float>(static_cast<py::ssize_t>(r.size()), r.data());
      }, py::arg("sensor_x"), py::arg("sensor_y"), py::arg("sensor_yaw"), py::arg("angle_min"),
         py::arg("angle_increment"), py::arg("n"), py::arg("range_max"),
         "exact ray cast in the loaded map (sensor pose in map; inf = no return)");

  py::class_<LaserYawResult>(m, "LaserYawResult")
      .def_readonly("yaw", &LaserYawResult::yaw)
      .def_readonly("cross_track", &LaserYawResult::cross_track)
      .def_readonly("along", &LaserYawResult::along)
      .def_readonly("target_x", &LaserYawResult::target_x)
      .def_readonly("target_y", &LaserYawResult::target_y);
  m.def("laser_yaw",
        [](double x, double y, double theta, double x0, double y0, double x1, double y1, double lookahead) {
          return laserYaw(x, y, theta, PathSegment{x0, y0, x1, y1}, lookahead);
        },
        py::arg("x"), py::arg("y"), py::arg("theta"), py::arg("path_x0"), py::arg("path_y0"), py::arg("path_x1"),
        py::arg("path_y1"), py::arg("lookahead"), "eq. 5 heading error towards the look-ahead point + cross-track");
  m.def("laser_reliability", &laserReliability, py::arg("major"), py::arg("minor"), py::arg("r_min"), py::arg("r_max"),
        py::arg("match") = 1.0, py::arg("match_min") = 0.0, py::arg("match_good") = 0.0,
        "eq. 11-12 with the sign fixed (x match factor when match_good > match_min)");
  m.def("error_ellipse", [](double cxx, double cxy, double cyy) {
    double a, b, ang;
    errorEllipse(cxx, cxy, cyy, &a, &b, &ang);
    return py::make_tuple(a, b, ang);
  }, py::arg("cov_xx"), py::arg("cov_xy"), py::arg("cov_yy"), "(major, minor, angle) 1-sigma");
}
