<!-- The package inside the ROS navigation stack: move_base (navfn + composite_nav/
     CompositeLocalPlanner around teb_local_planner) drives the Jackal; the vision, localizer
     (in place of amcl: amcl_pose, map -> odom, /map) and fusion nodelets run as in
     jackal.launch, and within aisles the wrapper hands TEB the fused navigation line.
     The fusion follows the route (progress, monitoring points) but its own cmd_vel goes to
     ~line_cmd_vel, not to the robot. Send move_base a goal at the route's end.
     Needs the navigation stack and TEB (not in Debian): README, "Inside move_base".
     roslaunch composite_nav jackal_nav.launch map_file:=/path/house.yaml route_file:=/path/route.yaml -->
<launch>
  <arg name="map_file" doc="map_server YAML of the house"/>
  <arg name="route_file" doc="route YAML (doc/ROUTES.md): the aisles move_base's goal leads through"/>
  <arg name="variant" default="improved"/>
  <arg name="image" default="/camera/color/image_raw"/>
  <arg name="camera_info" default="/camera/color/camera_info"/>
  <arg name="scan" default="/scan"/>
  <arg name="odom" default="/odom" doc="also TEB's odom_topic (config/move_base/move_base.yaml)"/>
  <arg name="cmd_vel" default="/cmd_vel"/>
  <arg name="line_cmd_vel" default="/composite_nav/line_cmd_vel" doc="the fusion's own command (not driving)"/>
  <arg name="local_planner" default="wrapper" doc="wrapper: composite_nav/CompositeLocalPlanner around TEB; teb: TEB alone (comparison)"/>
  <arg name="nav_line" default="0"/>
  <arg name="initial_pose_x" default=""/>
  <arg name="initial_pose_y" default=""/>
  <arg name="initial_pose_a" default="0.0"/>
  <arg name="move_base_params" default="$(find composite_nav)/config/move_base/move_base.yaml"/>
  <arg name="costmap_params" default="$(find composite_nav)/config/move_base/costmaps.yaml"/>
  <arg name="teb_params" default="$(find composite_nav)/config/move_base/teb.yaml"/>

  <include file="$(find composite_nav)/launch/jackal.launch">
    <arg name="image" value="$(arg image)"/>
    <arg name="camera_info" value="$(arg camera_info)"/>
    <arg name="scan" value="$(arg scan)"/>
    <arg name="odom" value="$(arg odom)"/>
    <arg name="map_file" value="$(arg map_file)"/>
    <arg name="route_file" value="$(arg route_file)"/>
    <arg name="variant" value="$(arg variant)"/>
    <arg name="nav_line" value="$(arg nav_line)"/>
    <arg name="cmd_vel" value="$(arg line_cmd_vel)"/>
    <arg name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <arg name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <arg name="initial_pose_a" value="$(arg initial_pose_a)"/>
  </include>

  <node pkg="move_base" type="move_base" name="move_base" output="screen">
    <remap from="cmd_vel" to="$(arg cmd_vel)"/>
    <remap from="odom" to="$(arg odom)"/>
    <rosparam command="load" file="$(arg move_base_params)"/>
    <rosparam command="load" file="$(arg costmap_params)"/>
    <rosparam command="load" file="$(arg teb_params)" ns="CompositeLocalPlanner/TebLocalPlannerROS"/>
    <rosparam command="load" file="$(arg teb_params)" ns="TebLocalPlannerROS"/>
    <param if="$(eval local_planner == 'teb')" name="base_local_planner" value="teb_local_planner/TebLocalPlannerROS"/>
  </node>
</launch>
