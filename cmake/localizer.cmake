# Laser localizer (issue 4): core sources, nodelet, bindings hook, gtests, bench.
# Included by CMakeLists.txt after composite_nav_core, composite_nav_nodelets and _core exist.
target_sources(composite_nav_core PRIVATE
  src/core/grid_map.cpp
  src/core/laser_yaw.cpp
  src/core/localizer.cpp)

if(EXISTS ${PROJECT_SOURCE_DIR}/src/nodelets/localizer_nodelet.cpp)
  target_sources(composite_nav_nodelets PRIVATE src/nodelets/localizer_nodelet.cpp)
endif()

if(TARGET _core)
  target_sources(_core PRIVATE src/python/bind_localizer.cpp)
  target_compile_definitions(_core PRIVATE CN_HAVE_LOCALIZER)
endif()

add_executable(bench_localizer test/bench/bench_localizer.cpp)
target_link_libraries(bench_localizer composite_nav_core)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_localizer test/gtest/test_localizer.cpp)
  target_link_libraries(test_localizer composite_nav_core gtest_main)
  catkin_add_gtest(test_localizer_mrpt test/gtest/test_localizer_mrpt.cpp)
  target_link_libraries(test_localizer_mrpt composite_nav_core gtest_main)
  # The real-data test reads mrpt-common's datasets (skips with a message when absent).
  target_compile_definitions(test_localizer_mrpt PRIVATE CN_MRPT_DATASETS="/usr/share/mrpt/datasets")
endif()
