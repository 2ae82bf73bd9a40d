<!-- One run of the navigation benchmark (test/bench/bench_nav.py): the live simulator on
     aisle 1 of the default house (config/routes/sim_aisle1.yaml: x 3 -> 16 on the right
     line, monitoring points at 4 m and 9 m), driven by
       own      the package's own line follower (fusion nodelet -> /cmd_vel)
       wrapper  move_base + navfn + CompositeLocalPlanner around TEB
       teb      move_base + navfn + TEB alone
     and a recorder that writes the run's samples to ~out when the aisle's end is reached. -->
<launch>
  <arg name="config" doc="own | wrapper | teb"/>
  <arg name="seed" default="0"/>
  <arg name="out"/>
  <arg name="timeout" default="120.0" doc="sim s"/>
  <include file="$(find composite_nav)/launch/sim_world.launch">
    <arg name="scenario" value="nominal"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>
  <group if="$(eval config == 'own')">
    <include file="$(find composite_nav)/launch/jackal.launch">
      <arg name="map_file" value="$(find composite_nav)/maps/default_house.yaml"/>
      <arg name="route_file" value="$(find composite_nav)/config/routes/sim_aisle1.yaml"/>
      <arg name="nav_line" value="1"/>
      <arg name="odom" value="/odom"/>
      <arg name="initial_pose_x" value="3.0"/>
      <arg name="initial_pose_y" value="5.5333"/>
    </include>
  </group>
  <group unless="$(eval config == 'own')">
    <include file="$(find composite_nav)/launch/jackal_nav.launch">
      <arg name="map_file" value="$(find composite_nav)/maps/default_house.yaml"/>
      <arg name="route_file" value="$(find composite_nav)/config/routes/sim_aisle1.yaml"/>
      <arg name="nav_line" value="1"/>
      <arg name="initial_pose_x" value="3.0"/>
      <arg name="initial_pose_y" value="5.5333"/>
      <arg name="local_planner" value="$(eval 'teb' if config == 'teb' else 'wrapper')"/>
    </include>
    <node pkg="composite_nav" type="send_goal.py" name="send_goal" output="screen">
      <rosparam>{goal: [16.0, 5.5333, 0.0], delay: 4.0}</rosparam>
    </node>
  </group>
  <param name="vision/expected_width" value="1.3"/>
  <node pkg="composite_nav" type="nav_recorder.py" name="nav_recorder" output="screen" required="true">
    <param name="out" value="$(arg out)"/>
    <param name="timeout" value="$(arg timeout)"/>
    <rosparam>{line: [3.0, 5.5333, 16.0, 5.5333], along_end: 12.6}</rosparam>
  </node>
</launch>
