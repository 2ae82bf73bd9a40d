/**
 * @file costmap_2d_ros.h (interface double)
 * @brief Minimal stand-in for costmap_2d::Costmap2DROS: the adapter passes the pointer to the
 *        inner planner and asks it for its frames, nothing else.
 */
#ifndef COSTMAP_2D_COSTMAP_2D_ROS_H_
#define COSTMAP_2D_COSTMAP_2D_ROS_H_
#include <string>
namespace costmap_2d {
class Costmap2DROS {
 public:
  const std::string& getGlobalFrameID() const { return global_frame_; }
  const std::string& getBaseFrameID() const { return base_frame_; }
  std::string global_frame_ = "odom", base_frame_ = "base_link";
};
}  // namespace costmap_2d
#endif
