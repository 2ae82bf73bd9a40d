<!-- Vision nodelet: aisle edges -> composite_nav/AisleObservation (+ debug overlay).
     roslaunch composite_nav vision.launch image:=/camera/color/image_raw -->
<launch>
  <arg name="manager" default="composite_nav_manager"/>
  <arg name="start_manager" default="true" doc="false: load into an existing manager"/>
  <!-- Lens distortion: the vision subscribes to the RAW image and its camera_info, and honours
       camera_info's D / distortion_model (plumb_bob, rational_polynomial, equidistant): each
       frame is undistorted onto K before the edges and the floor geometry. To feed a rectified
       image (image_proc's image_rect) instead, pair it with a camera_info whose D is zero
       (image_proc republishes the raw camera_info, whose D would undistort a second time). -->
  <arg name="image" default="/camera/color/image_raw" doc="raw image (D honoured) or image_rect with a zero-D camera_info"/>
  <arg name="camera_info" default="/camera/color/camera_info" doc="K, D and distortion_model of that image"/>
  <arg name="observation" default="/composite_nav/aisle_observation"/>
  <arg name="debug_image" default="/composite_nav/vision_debug"/>
  <arg name="aisle_ahead" default="/composite_nav/aisle_ahead" doc="the fusion's announcement of the aisle ahead (width, line)"/>
  <arg name="follow_route" default="true" doc="pair edges for the announced aisle's width (false: expected_width throughout)"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="nav_line" default="0" doc="0 left, 1 right"/>
  <arg name="variant" default="improved" doc="improved | paper: edge rule and yaw preset (README)"/>
  <arg name="cam_x" default="0.20"/>
  <arg name="cam_y" default="0.0"/>
  <arg name="cam_z" default="0.50"/>
  <arg name="cam_pitch" default="0.40" doc="rad, positive looks down"/>
  <arg name="cam_roll" default="0.0"/>
  <arg name="floor_calibration" default="" doc="YAML from scripts/calibrate_floor; sets H_img_from_floor and use_mounting:=false"/>
  <arg name="params" default="" doc="optional YAML of Vision.cfg values (e.g. from scripts/tune_gamma)"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="vision" args="load composite_nav/VisionNodelet $(arg manager)" output="screen">
    <remap from="image" to="$(arg image)"/>
    <remap from="camera_info" to="$(arg camera_info)"/>
    <remap from="aisle_observation" to="$(arg observation)"/>
    <remap from="vision_debug" to="$(arg debug_image)"/>
    <remap from="aisle_ahead" to="$(arg aisle_ahead)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="nav_line" value="$(arg nav_line)"/>
    <param name="follow_route" value="$(arg follow_route)"/>
    <param name="variant" value="$(arg variant)"/>
    <param name="cam_x" value="$(arg cam_x)"/>
    <param name="cam_y" value="$(arg cam_y)"/>
    <param name="cam_z" value="$(arg cam_z)"/>
    <param name="cam_pitch" value="$(arg cam_pitch)"/>
    <param name="cam_roll" value="$(arg cam_roll)"/>
    <rosparam if="$(eval floor_calibration != '')" command="load" file="$(arg floor_calibration)"/>
    <param if="$(eval floor_calibration != '')" name="use_mounting" value="false"/>
    <rosparam if="$(eval params != '')" command="load" file="$(arg params)"/>
  </node>
</launch>
