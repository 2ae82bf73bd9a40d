# Costmaps for move_base in a poultry house (Jackal footprint; the aisles are 1.2-1.3 m wide,
# so inflation stays small or no path fits between the cage rows).
global_costmap:
  global_frame: map
  robot_base_frame: base_link
  update_frequency: 1.0
  publish_frequency: 0.5
  transform_tolerance: 0.5
  rolling_window: false
  footprint: [[-0.254, -0.215], [-0.254, 0.215], [0.254, 0.215], [0.254, -0.215]]
  plugins:
    - {name: static, type: "costmap_2d::StaticLayer"}
    - {name: inflation, type: "costmap_2d::InflationLayer"}
  static: {map_topic: /map, subscribe_to_updates: false}
  inflation: {inflation_radius: 0.3, cost_scaling_factor: 10.0}
local_costmap:
  global_frame: odom
  robot_base_frame: base_link
  update_frequency: 5.0
  publish_frequency: 2.0
  transform_tolerance: 0.5
  rolling_window: true
  width: 6.0
  height: 6.0
  resolution: 0.05
  footprint: [[-0.254, -0.215], [-0.254, 0.215], [0.254, 0.215], [0.254, -0.215]]
  plugins:
    - {name: obstacles, type: "costmap_2d::ObstacleLayer"}
    - {name: inflation, type: "costmap_2d::InflationLayer"}
  obstacles:
    observation_sources: scan
    scan: {sensor_frame: laser, data_type: LaserScan, topic: /scan, marking: true, clearing: true,
           obstacle_range: 5.0, raytrace_range: 6.0, inf_is_valid: true}
  inflation: {inflation_radius: 0.25, cost_scaling_factor: 10.0}
