/**
 * @file costmap_2d_ros.h (interface double)
 * @brief Forward declaration only: the adapter passes the pointer through untouched.
 */
#ifndef COSTMAP_2D_COSTMAP_2D_ROS_H_
#define COSTMAP_2D_COSTMAP_2D_ROS_H_
namespace costmap_2d {
class Costmap2DROS;
}  // namespace costmap_2d
#endif
