<!-- Fusion nodelet (node fusion_nav: a node named like its topic "fusion" loses that remap in nodelet load): aisle_observation + localizer_status (or amcl_pose) + odom -> cmd_vel + composite_nav/FusionState.
     roslaunch composite_nav fusion.launch route_file:=$(rospack find composite_nav)/config/routes/sim_aisle1.yaml
     Parameters: cfg/Fusion.cfg (defaults), config/fusion.yaml (deployment values), args below last. -->
<launch>
  <arg name="manager" default="composite_nav_manager"/>
  <arg name="start_manager" default="true" doc="false: load into an existing manager"/>
  <arg name="route_file" doc="route YAML (config/routes/*.yaml); format: doc/ROUTES.md"/>
  <arg name="variant" default="improved" doc="improved | paper: the preset of every tunable not set explicitly (README)"/>
  <arg name="laser_source" default="localizer" doc="localizer (localizer_status) | amcl (amcl_pose)"/>
  <arg name="amcl_pose" default="/amcl_pose"/>
  <arg name="observation" default="/composite_nav/aisle_observation"/>
  <arg name="localizer_status" default="/composite_nav/localizer_status"/>
  <arg name="odom" default="/odom"/>
  <arg name="cmd_vel" default="/cmd_vel" doc="e.g. /composite_nav/cmd_vel for a twist_mux"/>
  <arg name="cmd_vel_in" default="/composite_nav/cmd_vel_in" doc="upstream planner command (wrapper mode)"/>
  <arg name="fusion" default="/composite_nav/fusion"/>
  <arg name="aisle_ahead" default="/composite_nav/aisle_ahead" doc="latched composite_nav/AisleAhead for the vision"/>
  <arg name="mode" default="0" doc="0 fusion, 1 vision_only, 2 laser_only"/>
  <arg name="reliability_model" default="" doc="0 paper, 1 improved; empty: the variant's"/>
  <arg name="wrapper_mode" default="false"/>
  <arg name="step_on_input" default="false" doc="true: also publish on every input message (lowest latency)"/>
  <arg name="params" default="$(find composite_nav)/config/fusion.yaml" doc="YAML of Fusion.cfg values"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="fusion_nav" args="load composite_nav/FusionNodelet $(arg manager)" output="screen">
    <remap from="aisle_observation" to="$(arg observation)"/>
    <remap from="localizer_status" to="$(arg localizer_status)"/>
    <remap from="amcl_pose" to="$(arg amcl_pose)"/>
    <remap from="odom" to="$(arg odom)"/>
    <remap from="cmd_vel" to="$(arg cmd_vel)"/>
    <remap from="cmd_vel_in" to="$(arg cmd_vel_in)"/>
    <remap from="fusion" to="$(arg fusion)"/>
    <remap from="aisle_ahead" to="$(arg aisle_ahead)"/>
    <rosparam if="$(eval params != '')" command="load" file="$(arg params)"/>
    <param name="route_file" value="$(arg route_file)"/>
    <param name="mode" value="$(arg mode)"/>
    <param if="$(eval reliability_model != '')" name="reliability_model" value="$(arg reliability_model)"/>
    <param name="variant" value="$(arg variant)"/>
    <param name="laser_source" value="$(arg laser_source)"/>
    <param name="wrapper_mode" value="$(arg wrapper_mode)"/>
    <param name="step_on_input" value="$(arg step_on_input)"/>
  </node>
</launch>
