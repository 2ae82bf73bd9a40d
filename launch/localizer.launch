<!-- Localizer nodelet: /scan + tf odom->base_link + a map -> amcl_pose, map->odom,
     particlecloud, composite_nav/LocalizerStatus, diagnostics; service global_localization.
     roslaunch composite_nav localizer.launch initial_pose_x:=3.0 initial_pose_y:=5.533 initial_pose_a:=0.0
     map_server is not in Debian: the nodelet loads ~map_file itself and republishes it (latched) on map.
     Tunables: cfg/Localizer.cfg (amcl names); optional YAML of them via params:=... -->
<launch>
  <arg name="manager" default="composite_nav_manager"/>
  <arg name="start_manager" default="true" doc="false: load into an existing manager"/>
  <arg name="manager_prefix" default="" doc="launch-prefix of the manager started here (gdb, valgrind, env LD_PRELOAD=...)"/>
  <arg name="scan" default="/scan"/>
  <arg name="map" default="/map"/>
  <arg name="map_file" default="$(find composite_nav)/maps/default_house.yaml" doc="map_server YAML; empty: subscribe to map"/>
  <arg name="localizer_status" default="/composite_nav/localizer_status"/>
  <arg name="amcl_pose" default="/amcl_pose"/>
  <arg name="particlecloud" default="/particlecloud"/>
  <arg name="initialpose" default="/initialpose"/>
  <arg name="global_frame_id" default="map"/>
  <arg name="odom_frame_id" default="odom"/>
  <arg name="base_frame_id" default="base_link"/>
  <arg name="transform_tolerance" default="0.1"/>
  <arg name="initial_pose_x" default="" doc="empty: wait for initialpose or global_localization"/>
  <arg name="initial_pose_y" default="0.0"/>
  <arg name="initial_pose_a" default="0.0"/>
  <arg name="initial_cov_xx" default="0.25"/>
  <arg name="initial_cov_yy" default="0.25"/>
  <arg name="initial_cov_aa" default="0.0685"/>
  <arg name="params" default="" doc="optional YAML of Localizer.cfg values"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"
        launch-prefix="$(arg manager_prefix)"/>
  <node pkg="nodelet" type="nodelet" name="localizer" args="load composite_nav/LocalizerNodelet $(arg manager)" output="screen">
    <remap from="scan" to="$(arg scan)"/>
    <remap from="map" to="$(arg map)"/>
    <remap from="localizer_status" to="$(arg localizer_status)"/>
    <remap from="amcl_pose" to="$(arg amcl_pose)"/>
    <remap from="particlecloud" to="$(arg particlecloud)"/>
    <remap from="initialpose" to="$(arg initialpose)"/>
    <rosparam if="$(eval params != '')" command="load" file="$(arg params)"/>
    <param name="map_file" value="$(arg map_file)"/>
    <param name="global_frame_id" value="$(arg global_frame_id)"/>
    <param name="odom_frame_id" value="$(arg odom_frame_id)"/>
    <param name="base_frame_id" value="$(arg base_frame_id)"/>
    <param name="transform_tolerance" value="$(arg transform_tolerance)"/>
    <param if="$(eval initial_pose_x != '')" name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <param if="$(eval initial_pose_x != '')" name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <param if="$(eval initial_pose_x != '')" name="initial_pose_a" value="$(arg initial_pose_a)"/>
    <param if="$(eval initial_pose_x != '')" name="initial_cov_xx" value="$(arg initial_cov_xx)"/>
    <param if="$(eval initial_pose_x != '')" name="initial_cov_yy" value="$(arg initial_cov_yy)"/>
    <param if="$(eval initial_pose_x != '')" name="initial_cov_aa" value="$(arg initial_cov_aa)"/>
  </node>
</launch>
