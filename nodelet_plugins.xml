<class_libraries>
<library path="lib/libcomposite_nav_nodelets">
  <class name="composite_nav/VisionNodelet" type="composite_nav::VisionNodelet" base_class_type="nodelet::Nodelet">
    <description>Aisle-edge vision: adaptive gamma, Canny, Hough, bird's-eye yaw, lateral offset and reliability.</description>
  </class>
  <class name="composite_nav/LocalizerNodelet" type="composite_nav::LocalizerNodelet" base_class_type="nodelet::Nodelet">
    <description>MRPT particle-filter localization on a grid map, laser yaw and reliability.</description>
  </class>
  <class name="composite_nav/FusionNodelet" type="composite_nav::FusionNodelet" base_class_type="nodelet::Nodelet">
    <description>Reliability-weighted yaw fusion and line-following control (cmd_vel or wrapper mode).</description>
  </class>
</library>
<library path="lib/libcomposite_nav_bench_nodelets">
  <class name="composite_nav/LatencyProbe" type="composite_nav::LatencyProbe" base_class_type="nodelet::Nodelet">
    <description>Benchmark only: publishes synthetic camera, localizer_status and odom in the manager and times aisle_observation and cmd_vel (test/bench/bench_latency.py --source nodelet).</description>
  </class>
</library>
</class_libraries>
