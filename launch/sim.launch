<!-- Live simulator loop: launch/sim_world.launch (/clock, camera, laser, odom, ground truth;
     drives on /cmd_vel) + the same nodelet stack as jackal.launch on the simulated house.
     The map is the simulator's export of the default house (maps/default_house.yaml,
     regenerate with scripts/make_bag.py, options scenario nominal and map-out maps).
     roslaunch composite_nav sim.launch scenario:=nominal route_file:=.../config/routes/sim_aisle1.yaml -->
<launch>
  <arg name="scenario" default="nominal"/>
  <arg name="seed" default="0"/>
  <arg name="realtime_factor" default="1.0"/>
  <arg name="map_file" default="$(find composite_nav)/maps/default_house.yaml"/>
  <arg name="route_file" default="$(find composite_nav)/config/routes/sim_aisle1.yaml"/>
  <arg name="mode" default="0"/>
  <arg name="variant" default="improved"/>
  <arg name="reliability_model" default=""/>
  <!-- Sensor topics as seen by the stack: a test can put relays in between (sim_loop.test). -->
  <arg name="image" default="/camera/color/image_raw"/>
  <arg name="camera_info" default="/camera/color/camera_info"/>
  <arg name="scan" default="/scan"/>
  <arg name="odom" default="/odom"/>
  <arg name="cmd_vel" default="/cmd_vel"/>
  <arg name="fusion_observation" default="/composite_nav/aisle_observation"/>
  <arg name="fusion_localizer_status" default="/composite_nav/localizer_status"/>
  <arg name="start_sim" default="true"/>
  <arg name="initial_pose_x" default="3.0" doc="the scenario's start pose (nominal: right line of aisle 1)"/>
  <arg name="initial_pose_y" default="5.5333"/>
  <arg name="initial_pose_a" default="0.0"/>

  <include if="$(arg start_sim)" file="$(find composite_nav)/launch/sim_world.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="realtime_factor" value="$(arg realtime_factor)"/>
  </include>
  <param name="/use_sim_time" value="true"/>

  <include file="$(find composite_nav)/launch/jackal.launch">
    <arg name="image" value="$(arg image)"/>
    <arg name="camera_info" value="$(arg camera_info)"/>
    <arg name="scan" value="$(arg scan)"/>
    <arg name="odom" value="$(arg odom)"/>
    <arg name="map_file" value="$(arg map_file)"/>
    <arg name="route_file" value="$(arg route_file)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="reliability_model" value="$(arg reliability_model)"/>
    <arg name="variant" value="$(arg variant)"/>
    <arg name="cmd_vel" value="$(arg cmd_vel)"/>
    <arg name="fusion_observation" value="$(arg fusion_observation)"/>
    <arg name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <arg name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <arg name="initial_pose_a" value="$(arg initial_pose_a)"/>
    <arg name="fusion_localizer_status" value="$(arg fusion_localizer_status)"/>
  </include>
</launch>
