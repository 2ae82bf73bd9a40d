<library path="lib/libcomposite_nav_local_planner">
  <class name="composite_nav/CompositeLocalPlanner" type="composite_nav::CompositeLocalPlanner" base_class_type="nav_core::BaseLocalPlanner">
    <description>Wraps an inner local planner (~inner_planner, e.g. teb_local_planner/TebLocalPlannerROS) and corrects its angular velocity with the fused vision/laser yaw (composite_nav/FusionState).</description>
  </class>
</library>
