# teb_local_planner for the Jackal in a poultry house: loaded as the wrapper's inner planner
# (move_base/CompositeLocalPlanner/TebLocalPlannerROS) or, for comparison, as move_base's own
# local planner (launch/jackal_nav.launch local_planner:=teb).
odom_topic: /odom
map_frame: odom
# Trajectory
teb_autosize: true
dt_ref: 0.3
dt_hysteresis: 0.1
global_plan_overwrite_orientation: true
max_global_plan_lookahead_dist: 3.0
feasibility_check_no_poses: 4
# Robot: Jackal (differential drive), the package's cruise speed and limits
max_vel_x: 0.4
max_vel_x_backwards: 0.1
max_vel_theta: 1.0
acc_lim_x: 0.5
acc_lim_theta: 2.0
min_turning_radius: 0.0
footprint_model: {type: polygon, vertices: [[-0.254, -0.215], [-0.254, 0.215], [0.254, 0.215], [0.254, -0.215]]}
# Goal
xy_goal_tolerance: 0.15
yaw_goal_tolerance: 0.3
free_goal_vel: false
# Obstacles: the cage rows are 0.2-0.4 m from the robot's sides in an aisle
min_obstacle_dist: 0.08
inflation_dist: 0.15
include_costmap_obstacles: true
costmap_obstacles_behind_robot_dist: 0.5
obstacle_poses_affected: 15
# Optimisation: follow the path closely (weight_viapoint pulls towards the fed plan)
global_plan_viapoint_sep: 0.3
weight_viapoint: 5.0
weight_obstacle: 20.0
weight_kinematics_forward_drive: 100.0
no_inner_iterations: 5
no_outer_iterations: 4
enable_homotopy_class_planning: false
enable_multithreading: false
