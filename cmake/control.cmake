# Fusion + control (issue 5): navigation core, bindings, gtests.
# Needs laser_yaw.cpp from the localizer fragment (included before this one).
target_sources(composite_nav_core PRIVATE src/core/navigation.cpp)

if(TARGET _core)
  target_sources(_core PRIVATE src/python/bind_control.cpp)
  target_compile_definitions(_core PRIVATE CN_HAVE_CONTROL)
endif()

foreach(src fusion_nodelet)
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/nodelets/${src}.cpp)
    target_sources(composite_nav_nodelets PRIVATE src/nodelets/${src}.cpp)
  endif()
endforeach()

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_navigation test/gtest/test_navigation.cpp)
  target_link_libraries(test_navigation composite_nav_core gtest_main)
endif()
