/**
 * @file base_local_planner.h (interface double)
 * @brief Minimal stand-in for nav_core 1.17's nav_core::BaseLocalPlanner, so that the
 *        composite_nav plugin adapter compiles and is tested where the navigation stack is
 *        not installed (Debian, CI). Same signatures as the real header; nothing else.
 *        Only ever on the include path of test targets: never installed.
 */
#ifndef NAV_CORE_BASE_LOCAL_PLANNER_H
#define NAV_CORE_BASE_LOCAL_PLANNER_H

#include <costmap_2d/costmap_2d_ros.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/Twist.h>
#include <tf2_ros/buffer.h>

#include <string>
#include <vector>

namespace nav_core {
class BaseLocalPlanner {
 public:
  virtual bool computeVelocityCommands(geometry_msgs::Twist& cmd_vel) = 0;
  virtual bool isGoalReached() = 0;
  virtual bool setPlan(const std::vector<geometry_msgs::PoseStamped>& plan) = 0;
  virtual void initialize(std::string name, tf2_ros::Buffer* tf, costmap_2d::Costmap2DROS* costmap_ros) = 0;
  virtual ~BaseLocalPlanner() {}

 protected:
  BaseLocalPlanner() {}
};
}  // namespace nav_core

#endif  // NAV_CORE_BASE_LOCAL_PLANNER_H
