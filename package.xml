<?xml version="1.0"?>
<package format="3">
  <name>composite_nav</name>
  <version>0.1.0</version>
  <description>
    Composite visual-laser navigation for indoor poultry-house inspection robots:
    aisle-edge vision (adaptive gamma, Canny, Hough, bird's-eye view), MRPT particle-filter
    laser localization, reliability-weighted yaw fusion and a line-following controller /
    local-planner wrapper, with Python tools for calibration, ground truth and evaluation.
  </description>
  <maintainer email="dev@composite-nav.invalid">composite_nav developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>message_generation</buildtool_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>cv_bridge</depend>
  <depend>image_transport</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>nav_core</depend>
  <depend>costmap_2d</depend>
  <depend>eigen</depend>
  <depend>libopencv-dev</depend>
  <depend>mrpt2</depend>
  <build_depend>pybind11-dev</build_depend>
  <depend>yaml</depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
    <nav_core plugin="${prefix}/nav_core_plugins.xml"/>
  </export>
</package>
