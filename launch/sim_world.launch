<launch>
  <!-- composite_nav poultry-house simulator: publishes /clock, /tf, /tf_static,
       /scan, /camera/color/*, /odom, /ground_truth/odom; listens on /cmd_vel. -->
  <arg name="scenario" default="nominal"/>
  <arg name="seed" default="0"/>
  <arg name="realtime_factor" default="1.0"/>
  <param name="/use_sim_time" value="true"/>
  <node pkg="composite_nav" type="sim_node.py" name="composite_nav_sim" output="screen" required="true">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="realtime_factor" value="$(arg realtime_factor)"/>
  </node>
</launch>
