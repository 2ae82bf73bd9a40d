# Fusion + control (issue 5): navigation core, bindings, fusion nodelet, route loader,
# nav_core plugin adapter, gtests. Needs laser_yaw.cpp from the localizer fragment
# (included before this one).
target_sources(composite_nav_core PRIVATE src/core/navigation.cpp)

if(TARGET _core)
  target_sources(_core PRIVATE src/python/bind_control.cpp)
  target_compile_definitions(_core PRIVATE CN_HAVE_CONTROL)
endif()

# Route files are read with libyaml (C) when present; without it ~route_file is refused
# with a message and routes come from ~route only.
find_path(CN_YAML_INCLUDE_DIR yaml.h)
find_library(CN_YAML_LIBRARY yaml)
set(CN_ROUTE_IO_SRC src/nodelets/route_io.cpp)
function(cn_use_libyaml target)
  if(CN_YAML_INCLUDE_DIR AND CN_YAML_LIBRARY)
    target_include_directories(${target} PRIVATE ${CN_YAML_INCLUDE_DIR})
    target_compile_definitions(${target} PRIVATE CN_HAVE_LIBYAML)
    target_link_libraries(${target} ${CN_YAML_LIBRARY})
  endif()
endfunction()
if(NOT (CN_YAML_INCLUDE_DIR AND CN_YAML_LIBRARY))
  message(WARNING "libyaml not found: the fusion nodelet's ~route_file will be refused (use ~route)")
endif()

foreach(src fusion_nodelet)
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/nodelets/${src}.cpp)
    target_sources(composite_nav_nodelets PRIVATE src/nodelets/${src}.cpp ${CN_ROUTE_IO_SRC})
    cn_use_libyaml(composite_nav_nodelets)
  endif()
endforeach()

# nav_core plugin: only where the navigation stack is installed (not Debian, not CI).
find_package(nav_core QUIET)
find_package(costmap_2d QUIET)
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

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_navigation test/gtest/test_navigation.cpp)
  target_link_libraries(test_navigation composite_nav_core gtest_main)

  catkin_add_gtest(test_route_io test/gtest/test_route_io.cpp ${CN_ROUTE_IO_SRC})
  target_link_libraries(test_route_io composite_nav_core ${catkin_LIBRARIES} gtest_main)
  target_compile_definitions(test_route_io PRIVATE CN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  cn_use_libyaml(test_route_io)

  # The adapter against the nav_core interface double. Without nav_core the plugin source
  # itself is compiled against the double too, so CI catches a signature drift.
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
endif()
