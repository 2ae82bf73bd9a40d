<!-- Shared by the replay-equivalence rostests (replay_*.test): a scenario bag (scripts/
     make_test_bags.sh: 12 s, 10 Hz raw images) through the vision, localizer and fusion
     nodelets in one manager (fusion stepped on every input), and the generic checker's
     replay check: every fusion step is replayed through the bound core (composite_nav.nav.replay)
     from the observations and estimates the fusion consumed, and must give the same fused
     yaw and command to 1e-9. -->
<launch>
  <arg name="scenario"/>
  <arg name="variant"/>
  <arg name="nav_line" doc="vision: 0 left, 1 right"/>
  <arg name="aisle_width"/>
  <arg name="initial_pose_y"/>
  <arg name="min_steps" default="200"/>
  <arg name="min_valid_steps" default="150"/>
  <arg name="bag" default="$(env CN_BAG_DIR)/scenario_$(arg scenario).bag"/>
  <arg name="route_file" default="$(find composite_nav)/config/routes/$(arg scenario).yaml"/>
  <param name="/use_sim_time" value="true"/>
  <include file="$(find composite_nav)/launch/vision.launch">
    <arg name="nav_line" value="$(arg nav_line)"/>
    <arg name="variant" value="$(arg variant)"/>
  </include>
  <param name="vision/expected_width" value="$(arg aisle_width)"/>
  <include file="$(find composite_nav)/launch/localizer.launch">
    <arg name="start_manager" value="false"/>
    <arg name="initial_pose_x" value="3.0"/>
    <arg name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <arg name="initial_pose_a" value="0.0"/>
    <arg name="initial_cov_xx" value="0.09"/>
    <arg name="initial_cov_yy" value="0.09"/>
    <arg name="initial_cov_aa" value="0.01"/>
  </include>
  <param name="localizer/seed" value="3"/>
  <include file="$(find composite_nav)/launch/fusion.launch">
    <arg name="start_manager" value="false"/>
    <arg name="route_file" value="$(arg route_file)"/>
    <arg name="variant" value="$(arg variant)"/>
    <arg name="step_on_input" value="true"/>
    <arg name="odom" value="/odom"/>
    <arg name="cmd_vel" value="/test/cmd_vel"/>
  </include>
  <!-- -d 5: the checker (rospy, the bindings) must be subscribed before the first message. -->
  <node pkg="rosbag" type="play" name="player" args="--clock -d 5 $(arg bag)" required="false"/>
  <test test-name="replay_$(arg scenario)_$(arg variant)" pkg="composite_nav" type="checker.py" time-limit="150">
    <param name="duration" value="11.5"/>
    <rosparam subst_value="true">
      checks:
        - kind: replay
          fusion_topic: /composite_nav/fusion
          observation_topic: /composite_nav/aisle_observation
          status_topic: /composite_nav/localizer_status
          fusion_node: /fusion_nav
          route_file: $(arg route_file)
          tolerance: 1.0e-9
          min_steps: $(arg min_steps)
          min_valid_steps: $(arg min_valid_steps)
    </rosparam>
  </test>
</launch>
