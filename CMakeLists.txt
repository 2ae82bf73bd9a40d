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
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
# Route files (libyaml, C): read by the core's route parser.
find_path(YAML_INCLUDE_DIR yaml.h REQUIRED)
find_library(YAML_LIBRARY yaml REQUIRED)
# The navigation stack is optional (not in Debian): the nav_core plugin is built when it is
# found (e.g. after `source /opt/navstack/setup.bash`).
find_package(nav_core QUIET)
find_package(costmap_2d QUIET)

catkin_python_setup()

add_message_files(FILES AisleObservation.msg LocalizerStatus.msg FusionState.msg AisleAhead.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
generate_dynamic_reconfigure_options(cfg/Vision.cfg cfg/Localizer.cfg cfg/Fusion.cfg)
# The .cfg files read the parameter tables (cfg/param_table.py): a changed table regenerates them.
file(GLOB CN_PARAM_TABLES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/composite_nav/params/*.def)
foreach(cfg Vision Localizer Fusion)
  add_custom_command(OUTPUT ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_INCLUDE_DESTINATION}/${cfg}Config.h APPEND
    DEPENDS ${CN_PARAM_TABLES} ${PROJECT_SOURCE_DIR}/cfg/param_table.py)
endforeach()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES composite_nav_core
  CATKIN_DEPENDS roscpp nodelet std_msgs sensor_msgs geometry_msgs nav_msgs message_runtime dynamic_reconfigure
  DEPENDS OpenCV
)

include_directories(include ${catkin_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR})

# --- composite_nav_core: ROS-free (OpenCV, Eigen, MRPT, libyaml) ------------------------
add_library(composite_nav_core
  src/core/camera_model.cpp
  src/core/vision.cpp
  src/core/fusion.cpp
  src/core/grid_map.cpp
  src/core/laser_yaw.cpp
  src/core/localizer.cpp
  src/core/navigation.cpp
  src/core/noise_estimator.cpp
  src/core/navigator_inputs.cpp
  src/core/route.cpp
)
target_include_directories(composite_nav_core PRIVATE ${YAML_INCLUDE_DIR})
target_link_libraries(composite_nav_core ${OpenCV_LIBS} mrpt::slam mrpt::maps ${YAML_LIBRARY})

# --- composite_nav_ros: message <-> core conversions, routes from the parameter server ---
add_library(composite_nav_ros src/ros/conversions.cpp src/ros/messages.cpp src/ros/route_io.cpp)
target_link_libraries(composite_nav_ros composite_nav_core ${catkin_LIBRARIES})
add_dependencies(composite_nav_ros ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})

# --- composite_nav_nodelets: one class per component ---------------------------------------
add_library(composite_nav_nodelets
  src/nodelets/vision_nodelet.cpp
  src/nodelets/localizer_nodelet.cpp
  src/nodelets/fusion_nodelet.cpp)
target_link_libraries(composite_nav_nodelets composite_nav_ros composite_nav_core ${catkin_LIBRARIES} ${OpenCV_LIBS})
add_dependencies(composite_nav_nodelets ${PROJECT_NAME}_gencfg ${PROJECT_NAME}_generate_messages_cpp
  ${catkin_EXPORTED_TARGETS})

# --- composite_nav_local_planner: the nav_core plugin (with the navigation stack only) -----
if(nav_core_FOUND)
  add_library(composite_nav_local_planner src/plugin/composite_local_planner.cpp)
  target_include_directories(composite_nav_local_planner PRIVATE ${nav_core_INCLUDE_DIRS} ${costmap_2d_INCLUDE_DIRS})
  target_link_libraries(composite_nav_local_planner composite_nav_core ${catkin_LIBRARIES} ${nav_core_LIBRARIES})
  add_dependencies(composite_nav_local_planner ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})
  install(TARGETS composite_nav_local_planner
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  install(FILES nav_core_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
else()
  message(STATUS "nav_core not found: composite_nav/CompositeLocalPlanner is not built "
                 "(its logic is tested against test/nav_core_double)")
endif()

# --- composite_nav_synthetic: the synthetic aisle renderer (tests, benchmarks, tools) ------
add_library(composite_nav_synthetic test/support/synthetic_aisle.cpp)
target_include_directories(composite_nav_synthetic PUBLIC ${PROJECT_SOURCE_DIR}/test/support)
target_link_libraries(composite_nav_synthetic composite_nav_core)

# --- Python bindings: composite_nav._core -----------------------------------------------
pybind11_add_module(_core src/python/bindings.cpp src/python/bind_localizer.cpp src/python/bind_control.cpp)
target_link_libraries(_core PRIVATE composite_nav_core composite_nav_synthetic)
set_target_properties(_core PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
install(TARGETS _core LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})

# --- Benchmarks ----------------------------------------------------------------------
add_executable(bench_vision test/bench/bench_vision.cpp)
target_link_libraries(bench_vision composite_nav_core composite_nav_synthetic)
add_executable(bench_localizer test/bench/bench_localizer.cpp)
target_link_libraries(bench_localizer composite_nav_core composite_nav_synthetic)
# The latency benchmark's in-manager source/sink (bench_latency.py --source nodelet).
add_library(composite_nav_bench_nodelets test/bench/latency_probe_nodelet.cpp)
target_link_libraries(composite_nav_bench_nodelets composite_nav_core composite_nav_synthetic ${catkin_LIBRARIES}
  ${OpenCV_LIBS})
add_dependencies(composite_nav_bench_nodelets ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})

# --- Install ---------------------------------------------------------------------------
install(TARGETS composite_nav_core composite_nav_ros composite_nav_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
file(GLOB CN_SCRIPTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/scripts/*.py)
catkin_install_python(PROGRAMS ${CN_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# --- Tests -----------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  foreach(t test_vision test_fusion test_navigation test_localizer test_localizer_mrpt test_localizer_faults test_route)
    catkin_add_gtest(${t} test/gtest/${t}.cpp)
    target_link_libraries(${t} composite_nav_core composite_nav_synthetic gtest_main)
  endforeach()
  # The real-data test reads mrpt-common's datasets (installed by scripts/setup.sh).
  target_compile_definitions(test_localizer_mrpt PRIVATE CN_MRPT_DATASETS="/usr/share/mrpt/datasets")
  target_compile_definitions(test_route PRIVATE CN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

  catkin_add_gtest(test_ros_glue test/gtest/test_ros_glue.cpp)
  target_link_libraries(test_ros_glue composite_nav_ros gtest_main)
  add_dependencies(test_ros_glue ${PROJECT_NAME}_generate_messages_cpp)

  # The adapter against the nav_core interface double; without nav_core the plugin source
  # itself is compiled against the double too, so a signature drift is caught.
  set(CN_ADAPTER_SRCS test/gtest/test_plugin_adapter.cpp)
  if(NOT nav_core_FOUND)
    list(APPEND CN_ADAPTER_SRCS src/plugin/composite_local_planner.cpp)
  endif()
  catkin_add_gtest(test_plugin_adapter ${CN_ADAPTER_SRCS})
  if(nav_core_FOUND)
    target_include_directories(test_plugin_adapter PRIVATE ${nav_core_INCLUDE_DIRS} ${costmap_2d_INCLUDE_DIRS})
  else()
    target_include_directories(test_plugin_adapter BEFORE PRIVATE ${PROJECT_SOURCE_DIR}/test/nav_core_double)
  endif()
  target_include_directories(test_plugin_adapter PRIVATE ${PROJECT_SOURCE_DIR}/src/plugin)
  target_link_libraries(test_plugin_adapter composite_nav_core ${catkin_LIBRARIES} gtest_main)
  add_dependencies(test_plugin_adapter ${PROJECT_NAME}_generate_messages_cpp)

  file(GLOB CN_ROSTESTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/rostest/*.test)
  # The navigation-stack tier: move_base + TEB + the plugin, where they are installed.
  find_package(move_base QUIET)
  find_package(teb_local_planner QUIET)
  if(nav_core_FOUND AND move_base_FOUND AND teb_local_planner_FOUND)
    file(GLOB CN_NAV_ROSTESTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/rostest_navstack/*.test)
    foreach(t ${CN_NAV_ROSTESTS})
      add_rostest(${t} DEPENDENCIES composite_nav_nodelets composite_nav_local_planner)
    endforeach()
  else()
    message(STATUS "move_base / teb_local_planner not found: the navigation-stack rostests are not built")
  endif()
  foreach(t ${CN_ROSTESTS})
    add_rostest(${t} DEPENDENCIES composite_nav_nodelets _core)
  endforeach()
endif()
