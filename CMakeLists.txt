cmake_minimum_required(VERSION 3.16)
project(composite_nav)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

set(ROS_DEPS roscpp nodelet pluginlib std_msgs std_srvs sensor_msgs geometry_msgs nav_msgs
  diagnostic_msgs diagnostic_updater dynamic_reconfigure cv_bridge image_transport
  tf2 tf2_ros tf2_geometry_msgs message_generation)
find_package(catkin REQUIRED COMPONENTS ${ROS_DEPS})
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Eigen3 REQUIRED)
find_package(mrpt-slam REQUIRED)
find_package(mrpt-maps REQUIRED)
# pluginlib already ran FindPython3 for the interpreter only; pybind11 needs the module part.
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)

catkin_python_setup()

add_message_files(FILES AisleObservation.msg LaserYaw.msg FusionState.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

# One .cfg per component; a component's cfg may land before or after its code.
set(CN_CFGS)
foreach(cfg Vision Localizer Fusion)
  if(EXISTS ${PROJECT_SOURCE_DIR}/cfg/${cfg}.cfg)
    list(APPEND CN_CFGS cfg/${cfg}.cfg)
  endif()
endforeach()
generate_dynamic_reconfigure_options(${CN_CFGS})

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES composite_nav_core
  CATKIN_DEPENDS roscpp nodelet std_msgs sensor_msgs geometry_msgs nav_msgs message_runtime dynamic_reconfigure
  DEPENDS OpenCV
)

include_directories(include ${catkin_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR})

# --- ROS-free core -------------------------------------------------------------
add_library(composite_nav_core
  src/core/camera_model.cpp
  src/core/vision.cpp
  src/core/fusion.cpp
  src/core/synthetic_aisle.cpp
)
target_link_libraries(composite_nav_core ${OpenCV_LIBS} mrpt::slam mrpt::maps)

# --- Nodelets (one library, one class per component) ------------------------------
add_library(composite_nav_nodelets src/nodelets/conversions.cpp src/nodelets/vision_nodelet.cpp)
target_link_libraries(composite_nav_nodelets composite_nav_core ${catkin_LIBRARIES} ${OpenCV_LIBS})
add_dependencies(composite_nav_nodelets ${PROJECT_NAME}_gencfg ${PROJECT_NAME}_generate_messages_cpp
  ${catkin_EXPORTED_TARGETS})

# --- Python bindings: composite_nav._core ---------------------------------------
if(pybind11_FOUND)
  pybind11_add_module(_core src/python/bindings.cpp)
  target_link_libraries(_core PRIVATE composite_nav_core)
  set_target_properties(_core PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
  install(TARGETS _core LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})
else()
  message(WARNING "pybind11 not found: composite_nav._core (Python bindings) will not be built")
endif()

# --- Benchmarks ----------------------------------------------------------------
add_executable(bench_vision test/bench/bench_vision.cpp)
target_link_libraries(bench_vision composite_nav_core)
# The latency benchmark's in-manager source/sink (bench_latency.py --source nodelet).
add_library(composite_nav_bench_nodelets test/bench/latency_probe_nodelet.cpp)
target_link_libraries(composite_nav_bench_nodelets composite_nav_core ${catkin_LIBRARIES} ${OpenCV_LIBS})
add_dependencies(composite_nav_bench_nodelets ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})

# --- Components that live in their own fragment --------------------------------
foreach(frag localizer control)
  if(EXISTS ${PROJECT_SOURCE_DIR}/cmake/${frag}.cmake)
    include(${PROJECT_SOURCE_DIR}/cmake/${frag}.cmake)
  endif()
endforeach()

# --- Install -------------------------------------------------------------------
install(TARGETS composite_nav_core composite_nav_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
file(GLOB CN_SCRIPTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/scripts/*.py)
if(CN_SCRIPTS)
  catkin_install_python(PROGRAMS ${CN_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# --- Tests ---------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  catkin_add_gtest(test_vision test/gtest/test_vision.cpp)
  target_link_libraries(test_vision composite_nav_core gtest_main)
  catkin_add_gtest(test_fusion test/gtest/test_fusion.cpp)
  target_link_libraries(test_fusion composite_nav_core gtest_main)
  file(GLOB CN_ROSTESTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/rostest/*.test)
  foreach(t ${CN_ROSTESTS})
    add_rostest(${t} DEPENDENCIES composite_nav_nodelets)
  endforeach()
endif()
