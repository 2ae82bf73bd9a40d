# move_base with navfn + composite_nav/CompositeLocalPlanner around teb_local_planner, for a
# Clearpath Jackal in a poultry house (launch/jackal_nav.launch loads this into move_base).
base_global_planner: navfn/NavfnROS
base_local_planner: composite_nav/CompositeLocalPlanner
controller_frequency: 10.0
planner_frequency: 1.0
controller_patience: 5.0
planner_patience: 5.0
oscillation_timeout: 0.0
recovery_behavior_enabled: false   # in an aisle a rotate/clear recovery helps nothing; the fusion says why it stops
clearing_rotation_allowed: false
shutdown_costmaps: false

NavfnROS:
  allow_unknown: false
  default_tolerance: 0.1

CompositeLocalPlanner:
  inner_planner: teb_local_planner/TebLocalPlannerROS
  fusion_topic: /composite_nav/fusion
  fusion_timeout: 0.5
  plan_spacing: 0.1
  plan_max_length: 3.0
