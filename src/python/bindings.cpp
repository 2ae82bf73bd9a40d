// pybind11 bindings of the ROS-free core: composite_nav._core. The Python tools and
// the closed-loop evaluation call exactly the C++ code the nodelets run.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bind_params.h"

#include "composite_nav/fusion.h"
#include "composite_nav/synthetic_aisle.h"
#include "composite_nav/vision.h"

namespace py = pybind11;
using namespace composite_nav;

// Components that live in their own binding file register themselves here.
void bindLocalizer(pybind11::module_& m);
void bindControl(pybind11::module_& m);

namespace {

// Copies a uint8 HxW or HxWx3 array into a cv::Mat (the copy keeps the data alive
// whatever pybind11's forcecast did; 0.05 ms for 640x480).
cv::Mat matFromArray(const py::array& arr_in) {
  py::array_t<uint8_t, py::array::c_style | py::array::forcecast> arr(arr_in);
  if (arr.ndim() == 2) return cv::Mat(arr.shape(0), arr.shape(1), CV_8UC1, const_cast<uint8_t*>(arr.data())).clone();
  if (arr.ndim() == 3 && arr.shape(2) == 3)
    return cv::Mat(arr.shape(0), arr.shape(1), CV_8UC3, const_cast<uint8_t*>(arr.data())).clone();
  if (arr.ndim() == 3 && arr.shape(2) == 1)
    return cv::Mat(arr.shape(0), arr.shape(1), CV_8UC1, const_cast<uint8_t*>(arr.data())).clone();
  throw std::invalid_argument("image must be HxW or HxWx3 uint8");
}

py::array arrayFromMat(const cv::Mat& m) {
  cv::Mat c = m.isContinuous() ? m : m.clone();
  if (c.type() == CV_8UC3) {
    py::array_t<uint8_t> out({c.rows, c.cols, 3});
    std::memcpy(out.mutable_data(), c.data, c.total() * 3);
    return out;
  }
  if (c.type() == CV_8UC1) {
    py::array_t<uint8_t> out({c.rows, c.cols});
    std::memcpy(out.mutable_data(), c.data, c.total());
    return out;
  }
  throw std::runtime_error("unsupported Mat type");
}

py::tuple vec4(const cv::Vec4f& v) { return py::make_tuple(v[0], v[1], v[2], v[3]); }

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "composite_nav ROS-free core (vision, fusion) bound with pybind11";

  py::enum_<NavLine>(m, "NavLine").value("Left", NavLine::Left).value("Right", NavLine::Right);
  py::enum_<YawMode>(m, "YawMode").value("LookAhead", YawMode::LookAhead).value("Line", YawMode::Line);
  py::enum_<VisionReliabilityModel>(m, "VisionReliabilityModel")
      .value("Paper", VisionReliabilityModel::Paper)
      .value("Improved", VisionReliabilityModel::Improved);
  py::enum_<FusionMode>(m, "FusionMode")
      .value("Fusion", FusionMode::Fusion)
      .value("VisionOnly", FusionMode::VisionOnly)
      .value("LaserOnly", FusionMode::LaserOnly);
  py::enum_<Source>(m, "Source").value("None_", Source::None).value("Vision", Source::Vision).value("Laser", Source::Laser);

  py::class_<CameraModel>(m, "CameraModel")
      .def(py::init<>())
      .def_readwrite("fx", &CameraModel::fx)
      .def_readwrite("fy", &CameraModel::fy)
      .def_readwrite("cx", &CameraModel::cx)
      .def_readwrite("cy", &CameraModel::cy)
      .def_readwrite("width", &CameraModel::width)
      .def_readwrite("height", &CameraModel::height)
      .def_readwrite("cam_x", &CameraModel::cam_x)
      .def_readwrite("cam_y", &CameraModel::cam_y)
      .def_readwrite("cam_z", &CameraModel::cam_z)
      .def_readwrite("cam_pitch", &CameraModel::cam_pitch)
      .def_readwrite("cam_roll", &CameraModel::cam_roll)
      // The model as its camera_info string ("none", "plumb_bob", "rational_polynomial",
      // "equidistant"); D is copied in and out as a list (assign it whole).
      .def_property("distortion_model",
                    [](const CameraModel& c) { return std::string(distortionModelName(c.distortion_model)); },
                    [](CameraModel& c, const std::string& name) {
                      const auto model = parseDistortionModel(name);
                      if (!model) throw std::invalid_argument("CameraModel.distortion_model: unknown model '" + name + "'");
                      c.distortion_model = *model;
                    })
      .def_readwrite("D", &CameraModel::D)
      .def("has_distortion", &CameraModel::hasDistortion)
      .def("validate", &CameraModel::validate)
      .def("floor_to_image", &CameraModel::floorToImage)
      .def("project", [](const CameraModel& c, const Eigen::Vector3d& p) -> py::object {
        const auto px = c.project(p);
        if (!px) return py::none();
        return py::make_tuple(px->x(), px->y());
      });

  auto vp = bindParams<VisionParams>(m, "VisionParams");

  py::class_<VisionTimings>(m, "VisionTimings")
      .def_readonly("preprocess", &VisionTimings::preprocess)
      .def_readonly("gamma", &VisionTimings::gamma)
      .def_readonly("canny", &VisionTimings::canny)
      .def_readonly("hough", &VisionTimings::hough)
      .def_readonly("select", &VisionTimings::select)
      .def_readonly("reliability", &VisionTimings::reliability)
      .def_readonly("total", &VisionTimings::total)
      .def_readonly("undistort", &VisionTimings::undistort);

  // Writable, so that a replay can rebuild a result from a recorded AisleObservation.
  py::class_<VisionResult>(m, "VisionResult")
      .def(py::init<>())
      .def_readwrite("valid", &VisionResult::valid)
      .def_readwrite("reason", &VisionResult::reason)
      .def_readwrite("nav_line", &VisionResult::nav_line)
      .def_readwrite("yaw", &VisionResult::yaw)
      .def_readwrite("yaw_line", &VisionResult::yaw_line)
      .def_readwrite("yaw_lookahead", &VisionResult::yaw_lookahead)
      .def_readwrite("lateral_offset", &VisionResult::lateral_offset)
      .def_readwrite("aisle_width", &VisionResult::aisle_width)
      .def_property("lateral_offsets", [](const VisionResult& r) { return py::make_tuple(r.lateral_offsets[0], r.lateral_offsets[1]); },
                    [](VisionResult& r, const std::array<double, 2>& v) { r.lateral_offsets = v; })
      .def_property("yaw_lookaheads", [](const VisionResult& r) { return py::make_tuple(r.yaw_lookaheads[0], r.yaw_lookaheads[1]); },
                    [](VisionResult& r, const std::array<double, 2>& v) { r.yaw_lookaheads = v; })
      .def_readwrite("reliability", &VisionResult::reliability)
      .def_readwrite("reliability_paper", &VisionResult::reliability_paper)
      .def_readwrite("reliability_improved", &VisionResult::reliability_improved)
      .def_readonly("width_variance", &VisionResult::width_variance)
      .def_readonly("saturated_fraction", &VisionResult::saturated_fraction)
      .def_readonly("edge_parallelism", &VisionResult::edge_parallelism)
      .def_readonly("edge_residual", &VisionResult::edge_residual)
      .def_readonly("gamma", &VisionResult::gamma)
      .def_readonly("roi_mean", &VisionResult::roi_mean)
      .def_readonly("n_lines", &VisionResult::n_lines)
      .def_readonly("band_search", &VisionResult::band_search)
      .def_readonly("tracked", &VisionResult::tracked)
      .def_readonly("refined_edges", &VisionResult::refined_edges)
      .def_readonly("pair_consistent", &VisionResult::pair_consistent)
      .def_readonly("full_search", &VisionResult::full_search)
      .def_readonly("has_left_edge", &VisionResult::has_left_edge)
      .def_readonly("has_right_edge", &VisionResult::has_right_edge)
      .def_readonly("timings", &VisionResult::timings)
      .def_property_readonly("left_edge", [](const VisionResult& r) { return vec4(r.left_edge); })
      .def_property_readonly("right_edge", [](const VisionResult& r) { return vec4(r.right_edge); })
      .def_property_readonly("left_nav", [](const VisionResult& r) { return vec4(r.left_nav); })
      .def_property_readonly("right_nav", [](const VisionResult& r) { return vec4(r.right_nav); })
      .def_property_readonly("roi", [](const VisionResult& r) {
        return py::make_tuple(r.roi.x, r.roi.y, r.roi.width, r.roi.height);
      });

  py::class_<VisionPipeline>(m, "VisionPipeline")
      .def(py::init<const VisionParams&, const CameraModel&>(), py::arg("params"), py::arg("camera"))
      .def("set_params", &VisionPipeline::setParams)
      .def("set_camera", &VisionPipeline::setCamera)
      .def("set_homography", &VisionPipeline::setHomography, py::arg("H_img_from_floor"))
      .def("reset_tracking", &VisionPipeline::resetTracking)
      .def_property_readonly("params", &VisionPipeline::params)
      .def_property_readonly("camera", &VisionPipeline::camera)
      .def_property_readonly("homography", &VisionPipeline::homography)
      .def("process", [](VisionPipeline& p, const py::array& img) {
        const cv::Mat m = matFromArray(img);
        py::gil_scoped_release nogil;
        return p.process(m);
      }, py::arg("image"))
      .def("render_overlay", [](const VisionPipeline& p, const py::array& img, const VisionResult& r) {
        return arrayFromMat(p.renderOverlay(matFromArray(img), r));
      });

  py::class_<SyntheticAisle> sa(m, "SyntheticAisle");
  sa.def(py::init<>())
      .def_readwrite("width", &SyntheticAisle::width)
      .def_readwrite("robot_y", &SyntheticAisle::robot_y)
      .def_readwrite("robot_yaw", &SyntheticAisle::robot_yaw)
      .def_readwrite("cage_height", &SyntheticAisle::cage_height)
      .def_readwrite("floor_grey", &SyntheticAisle::floor_grey)
      .def_readwrite("cage_grey", &SyntheticAisle::cage_grey)
      .def_readwrite("draw_left", &SyntheticAisle::draw_left)
      .def_readwrite("draw_right", &SyntheticAisle::draw_right)
      .def_readwrite("noise_sigma", &SyntheticAisle::noise_sigma)
      .def_readwrite("glare", &SyntheticAisle::glare)
      .def_readwrite("seed", &SyntheticAisle::seed);
  m.def("render_synthetic_aisle", [](const CameraModel& c, const SyntheticAisle& a) {
    return arrayFromMat(renderSyntheticAisle(c, a));
  });

  m.def("adaptive_gamma", &adaptiveGamma, py::arg("mean"), py::arg("gamma_min") = 0.0, py::arg("gamma_max") = 1e9);
  m.def("gamma_lut", [](double g) { return arrayFromMat(gammaLut(g)).attr("ravel")(); });
  m.def("normalize_decreasing", &normalizeDecreasing);

  py::class_<YawSample>(m, "YawSample")
      .def(py::init<>())
      .def(py::init([](bool valid, double yaw, double lateral, double reliability, double stamp) {
             YawSample s;
             s.valid = valid; s.yaw = yaw; s.lateral = lateral; s.reliability = reliability; s.stamp = stamp;
             return s;
           }), py::arg("valid"), py::arg("yaw"), py::arg("lateral"), py::arg("reliability"), py::arg("stamp"))
      .def_readwrite("valid", &YawSample::valid)
      .def_readwrite("yaw", &YawSample::yaw)
      .def_readwrite("lateral", &YawSample::lateral)
      .def_readwrite("reliability", &YawSample::reliability)
      .def_readwrite("stamp", &YawSample::stamp);
  py::class_<FusionParams>(m, "FusionParams")
      .def(py::init<>())
      .def_readwrite("mode", &FusionParams::mode)
      .def_readwrite("stale_timeout", &FusionParams::stale_timeout)
      .def_readwrite("min_reliability", &FusionParams::min_reliability)
      .def("validate", &FusionParams::validate);
  py::class_<FusedYaw>(m, "FusedYaw")
      .def_readonly("valid", &FusedYaw::valid)
      .def_readonly("reason", &FusedYaw::reason)
      .def_readonly("yaw", &FusedYaw::yaw)
      .def_readonly("lateral", &FusedYaw::lateral)
      .def_readonly("weight_vision", &FusedYaw::weight_vision)
      .def_readonly("weight_laser", &FusedYaw::weight_laser)
      .def_readonly("vision_fresh", &FusedYaw::vision_fresh)
      .def_readonly("laser_fresh", &FusedYaw::laser_fresh)
      .def_readonly("dominant", &FusedYaw::dominant)
      .def_readonly("laser_excess_std", &FusedYaw::laser_excess_std);
  m.def("fuse_eq13", &fuseEq13);
  m.def("fuse_yaw", &fuseYaw, py::arg("vision"), py::arg("laser"), py::arg("now"), py::arg("params"));

  bindLocalizer(m);
  bindControl(m);
}
