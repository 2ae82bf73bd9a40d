// Bindings of the navigation core (fusion + control): the closed-loop evaluation steps
// exactly the C++ code the fusion nodelet runs.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bind_params.h"

#include "composite_nav/navigation.h"
#include "composite_nav/navigator_inputs.h"
#include "composite_nav/route.h"

namespace py = pybind11;
using namespace composite_nav;

void bindControl(py::module_& m) {
  py::enum_<RouteLeg::Kind>(m, "LegKind").value("Aisle", RouteLeg::Kind::Aisle).value("Transit", RouteLeg::Kind::Transit);
  py::enum_<NavPhase>(m, "NavPhase")
      .value("Idle", NavPhase::Idle)
      .value("Following", NavPhase::Following)
      .value("Turning", NavPhase::Turning)
      .value("Dwelling", NavPhase::Dwelling)
      .value("Stopping", NavPhase::Stopping)
      .value("Done", NavPhase::Done);
  py::class_<RouteLeg>(m, "RouteLeg")
      .def(py::init<>())
      .def_readwrite("kind", &RouteLeg::kind)
      .def_readwrite("x0", &RouteLeg::x0)
      .def_readwrite("y0", &RouteLeg::y0)
      .def_readwrite("x1", &RouteLeg::x1)
      .def_readwrite("y1", &RouteLeg::y1)
      .def_readwrite("width", &RouteLeg::width)
      .def_readwrite("line", &RouteLeg::line)
      .def_readwrite("stops", &RouteLeg::stops)
      .def_readwrite("via", &RouteLeg::via)
      .def_readwrite("connect", &RouteLeg::connect)
      .def_readwrite("source_line", &RouteLeg::source_line);
  py::class_<PathSegment>(m, "PathSegment")
      .def(py::init<>())
      .def_readwrite("x0", &PathSegment::x0)
      .def_readwrite("y0", &PathSegment::y0)
      .def_readwrite("x1", &PathSegment::x1)
      .def_readwrite("y1", &PathSegment::y1);
  m.def("leg_path", &legPath);
  py::register_exception<RouteError>(m, "RouteError", PyExc_ValueError);
  m.def("expand_route", &expandRoute, py::arg("spec"), py::arg("nav_fraction"));
  m.def("parse_route", &parseRoute, py::arg("yaml_text"), py::arg("source") = "<string>");
  m.def("load_route_file", &loadRouteFile, py::arg("path"));

  auto np = bindParams<NavigationParams>(m, "NavigationParams");

  py::enum_<Variant>(m, "Variant").value("Improved", Variant::Improved).value("Paper", Variant::Paper);
  m.def("variant_from_string", &variantFromString);
  m.def("vision_preset", &visionPreset, py::arg("variant"), py::arg("base") = VisionParams{});
  m.def("navigation_preset", &navigationPreset, py::arg("variant"), py::arg("base") = NavigationParams{});
  m.def("vision_params_for_aisle", &visionParamsForAisle, py::arg("base"), py::arg("width"), py::arg("line"));
  m.def("vision_input", &visionInput, py::arg("result"), py::arg("stamp"), py::arg("yaw_mode"));
  m.def("laser_input", &laserInput, py::arg("estimate"));
  m.def("laser_reliability_paper", &laserReliabilityPaper, py::arg("laser"), py::arg("params"));
  m.def("laser_reliability_improved", [](const LaserInput& l, const PathSegment& path, const NavigationParams& p) {
    double precision = 1.0;
    const double r = laserReliabilityImproved(l, path, p, &precision);
    return py::make_tuple(r, precision);
  }, py::arg("laser"), py::arg("path"), py::arg("params"));

  py::class_<VisionInput>(m, "VisionInput")
      .def(py::init<>())
      .def_readwrite("valid", &VisionInput::valid)
      .def_readwrite("stamp", &VisionInput::stamp)
      .def_readwrite("yaw", &VisionInput::yaw)
      .def_readwrite("lateral", &VisionInput::lateral)
      .def_readwrite("reliability", &VisionInput::reliability)
      .def_readwrite("reliability_paper", &VisionInput::reliability_paper)
      .def_readwrite("aisle_width", &VisionInput::aisle_width);
  m.def("vision_lateral_variance", &visionLateralVariance, py::arg("measured_width"), py::arg("leg_width"),
        py::arg("params"));
  py::class_<LaserInput>(m, "LaserInput")
      .def(py::init<>())
      .def_readwrite("valid", &LaserInput::valid)
      .def_readwrite("stamp", &LaserInput::stamp)
      .def_readwrite("x", &LaserInput::x)
      .def_readwrite("y", &LaserInput::y)
      .def_readwrite("yaw", &LaserInput::yaw)
      .def_readwrite("cov_xx", &LaserInput::cov_xx)
      .def_readwrite("cov_xy", &LaserInput::cov_xy)
      .def_readwrite("cov_yy", &LaserInput::cov_yy)
      .def_readwrite("match_score", &LaserInput::match_score);
  py::class_<NavOutput>(m, "NavOutput")
      .def_readonly("v", &NavOutput::v)
      .def_readonly("w", &NavOutput::w)
      .def_readonly("phase", &NavOutput::phase)
      .def_readonly("reason", &NavOutput::reason)
      .def_readonly("leg", &NavOutput::leg)
      .def_readonly("along", &NavOutput::along)
      .def_readonly("yaw_vision", &NavOutput::yaw_vision)
      .def_readonly("yaw_laser", &NavOutput::yaw_laser)
      .def_readonly("yaw_fused", &NavOutput::yaw_fused)
      .def_readonly("lateral_fused", &NavOutput::lateral_fused)
      .def_readonly("lateral_laser", &NavOutput::lateral_laser)
      .def_readonly("lateral_vision", &NavOutput::lateral_vision)
      .def_readonly("laser_excess_std", &NavOutput::laser_excess_std)
      .def_readonly("heading_error", &NavOutput::heading_error)
      .def_readonly("on_aisle", &NavOutput::on_aisle)
      .def_readonly("remaining", &NavOutput::remaining)
      .def_readonly("weight_vision", &NavOutput::weight_vision)
      .def_readonly("weight_laser", &NavOutput::weight_laser)
      .def_readonly("vision_fresh", &NavOutput::vision_fresh)
      .def_readonly("laser_fresh", &NavOutput::laser_fresh)
      .def_readonly("vision_gated", &NavOutput::vision_gated)
      .def_readonly("laser_gated", &NavOutput::laser_gated)
      .def_readonly("share_vision", &NavOutput::share_vision)
      .def_readonly("share_vision_lateral", &NavOutput::share_vision_lateral)
      .def_readonly("std_vision_yaw", &NavOutput::std_vision_yaw)
      .def_readonly("std_laser_yaw", &NavOutput::std_laser_yaw)
      .def_readonly("std_vision_lateral", &NavOutput::std_vision_lateral)
      .def_readonly("std_laser_lateral", &NavOutput::std_laser_lateral)
      .def_readonly("laser_outside_aisle", &NavOutput::laser_outside_aisle)
      .def_readonly("progress_gated", &NavOutput::progress_gated)
      .def_readonly("along_std", &NavOutput::along_std)
      .def_readonly("approach", &NavOutput::approach)
      .def_readonly("fused_valid", &NavOutput::fused_valid)
      .def_readonly("dominant", &NavOutput::dominant);
  py::class_<Navigator>(m, "Navigator")
      .def(py::init<const NavigationParams&, const std::vector<RouteLeg>&>())
      .def("set_params", &Navigator::setParams)
      .def_property_readonly("params", &Navigator::params)
      .def("set_route", &Navigator::setRoute)
      .def_property_readonly("route", &Navigator::route)
      .def_property_readonly("route_spec", &Navigator::routeSpec)
      .def("set_vision", &Navigator::setVision)
      .def("set_laser", &Navigator::setLaser)
      .def("set_yaw_rate", &Navigator::setYawRate)
      .def("set_speed", &Navigator::setSpeed)
      .def_property_readonly("yaw_rate", &Navigator::yawRate)
      .def("step", &Navigator::step, py::arg("now"), py::arg("dt"))
      .def_property_readonly("leg", &Navigator::leg)
      .def_property_readonly("aisle_ahead", &Navigator::aisleAhead)
      .def_property_readonly("done", &Navigator::done);
  py::class_<PlanPose>(m, "PlanPose").def_readonly("x", &PlanPose::x).def_readonly("y", &PlanPose::y).def_readonly("yaw", &PlanPose::yaw);
  m.def("fused_line_plan", &fusedLinePlan, py::arg("heading_error"), py::arg("lateral"), py::arg("length"),
        py::arg("spacing"));
  m.def("correct_command", [](double v, double w, double yaw, bool valid, const NavigationParams& p) {
    double vo, wo;
    correctCommand(v, w, yaw, valid, p, &vo, &wo);
    return py::make_tuple(vo, wo);
  });
}
