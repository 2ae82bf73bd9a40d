<!-- Real robot: Clearpath Jackal, Orbbec Astra Pro (colour), SICK LMS111. One nodelet manager
     with the vision, localizer and fusion nodelets (zero-copy between them).
     roslaunch composite_nav jackal.launch map_file:=/path/house.yaml route_file:=/path/route.yaml
     With a twist_mux: cmd_vel:=/composite_nav/cmd_vel. -->
<launch>
  <arg name="manager" default="composite_nav_manager"/>
  <!-- The vision takes the Astra's raw colour image and undistorts it with camera_info's D
       (distortion_model plumb_bob etc.); an image_rect needs a camera_info with zero D. -->
  <arg name="image" default="/camera/color/image_raw" doc="Astra colour image, raw (D honoured) or image_rect with zero D"/>
  <arg name="camera_info" default="/camera/color/camera_info" doc="K, D and distortion_model of that image"/>
  <arg name="scan" default="/scan" doc="LMS111"/>
  <arg name="odom" default="/jackal_velocity_controller/odom"/>
  <arg name="amcl_pose" default="/amcl_pose" doc="the localizer's pose, on amcl's topic (it drops in for amcl)"/>
  <arg name="map_file" doc="map_server YAML of the house (origin at the south-west floor corner)"/>
  <arg name="route_file" doc="route YAML (format: doc/ROUTES.md)"/>
  <arg name="mode" default="0" doc="0 fusion, 1 vision_only, 2 laser_only"/>
  <arg name="variant" default="improved" doc="improved | paper (the paper's pipeline as published)"/>
  <arg name="reliability_model" default="" doc="0 paper, 1 improved; empty: the variant's"/>
  <arg name="cmd_vel" default="/cmd_vel" doc="/composite_nav/cmd_vel for a twist_mux"/>
  <arg name="wrapper_mode" default="false" doc="true: correct cmd_vel_in from an upstream planner"/>
  <arg name="cmd_vel_in" default="/composite_nav/cmd_vel_in"/>
  <arg name="nav_line" default="0" doc="vision: 0 left, 1 right, until the fusion announces the first aisle on aisle_ahead (both lines are published; the route picks)"/>
  <!-- Camera mounting in base_link (doc/CONVENTIONS.md) -->
  <arg name="cam_x" default="0.20"/>
  <arg name="cam_y" default="0.0"/>
  <arg name="cam_z" default="0.50"/>
  <arg name="cam_pitch" default="0.40" doc="rad, positive looks down"/>
  <arg name="cam_roll" default="0.0"/>
  <arg name="floor_calibration" default="" doc="YAML from scripts/calibrate_floor (overrides the mounting)"/>
  <arg name="vision_params" default=""/>
  <arg name="localizer_params" default="" doc="optional YAML of localizer parameters"/>
  <arg name="initial_pose_x" default="" doc="map; empty: wait for initialpose (rviz) or global_localization"/>
  <arg name="initial_pose_y" default=""/>
  <arg name="initial_pose_a" default="0.0"/>
  <arg name="fusion_params" default="$(find composite_nav)/config/fusion.yaml"/>
  <!-- What the fusion listens to (a test may insert relays between the nodelets) -->
  <arg name="fusion_observation" default="/composite_nav/aisle_observation"/>
  <arg name="fusion_localizer_status" default="/composite_nav/localizer_status"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen">
    <param name="num_worker_threads" value="4"/>
  </node>

  <include file="$(find composite_nav)/launch/vision.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
    <arg name="image" value="$(arg image)"/>
    <arg name="camera_info" value="$(arg camera_info)"/>
    <arg name="nav_line" value="$(arg nav_line)"/>
    <arg name="variant" value="$(arg variant)"/>
    <arg name="cam_x" value="$(arg cam_x)"/>
    <arg name="cam_y" value="$(arg cam_y)"/>
    <arg name="cam_z" value="$(arg cam_z)"/>
    <arg name="cam_pitch" value="$(arg cam_pitch)"/>
    <arg name="cam_roll" value="$(arg cam_roll)"/>
    <arg name="floor_calibration" value="$(arg floor_calibration)"/>
    <arg name="params" value="$(arg vision_params)"/>
  </include>

  <node pkg="nodelet" type="nodelet" name="localizer" args="load composite_nav/LocalizerNodelet $(arg manager)" output="screen">
    <remap from="scan" to="$(arg scan)"/>
    <remap from="odom" to="$(arg odom)"/>
    <remap from="amcl_pose" to="$(arg amcl_pose)"/>
    <remap from="localizer_status" to="/composite_nav/localizer_status"/>
    <param name="map_file" value="$(arg map_file)"/>
    <param if="$(eval initial_pose_x != '')" name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <param if="$(eval initial_pose_y != '')" name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <param if="$(eval initial_pose_x != '')" name="initial_pose_a" value="$(arg initial_pose_a)"/>
    <rosparam if="$(eval localizer_params != '')" command="load" file="$(arg localizer_params)"/>
  </node>

  <include file="$(find composite_nav)/launch/fusion.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
    <arg name="route_file" value="$(arg route_file)"/>
    <arg name="observation" value="$(arg fusion_observation)"/>
    <arg name="localizer_status" value="$(arg fusion_localizer_status)"/>
    <arg name="odom" value="$(arg odom)"/>
    <arg name="cmd_vel" value="$(arg cmd_vel)"/>
    <arg name="cmd_vel_in" value="$(arg cmd_vel_in)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="reliability_model" value="$(arg reliability_model)"/>
    <arg name="variant" value="$(arg variant)"/>
    <arg name="wrapper_mode" value="$(arg wrapper_mode)"/>
    <arg name="params" value="$(arg fusion_params)"/>
  </include>
</launch>
