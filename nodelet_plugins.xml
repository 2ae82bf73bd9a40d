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
