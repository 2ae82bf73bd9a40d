// nav_core::BaseLocalPlanner plugin composite_nav/CompositeLocalPlanner: loads an inner
// local planner through pluginlib (~inner_planner, e.g. teb_local_planner/TebLocalPlannerROS),
// forwards initialize/setPlan/isGoalReached, and corrects the inner command with the latest
// fused yaw from composite_nav/FusionState (fused_yaw_corrector.h holds the logic).
// Built only when nav_core is found; CI compiles it against test/nav_core_double.
#include <composite_nav/FusionState.h>
#include <nav_core/base_local_planner.h>
#include <pluginlib/class_list_macros.hpp>
#include <pluginlib/class_loader.hpp>
#include <ros/ros.h>

#include <memory>
#include <string>

#include "fused_yaw_corrector.h"

namespace composite_nav {

class CompositeLocalPlanner : public nav_core::BaseLocalPlanner {
 public:
  CompositeLocalPlanner() : loader_("nav_core", "nav_core::BaseLocalPlanner") {}
  ~CompositeLocalPlanner() override {
    fusion_sub_.shutdown();
    inner_.reset();  // before loader_ unloads the library
  }

  void initialize(std::string name, tf2_ros::Buffer* tf, costmap_2d::Costmap2DROS* costmap_ros) override {
    if (initialized_) {
      ROS_WARN("CompositeLocalPlanner %s: already initialized", name.c_str());
      return;
    }
    ros::NodeHandle pnh("~/" + name);
    std::string inner_name;
    if (!pnh.getParam("inner_planner", inner_name) || inner_name.empty())
      throw std::invalid_argument("CompositeLocalPlanner: set ~" + name + "/inner_planner (e.g. teb_local_planner/TebLocalPlannerROS)");
    NavigationParams p;
    pnh.param("steer_gain", p.steer_gain, p.steer_gain);
    pnh.param("lookahead", p.lookahead, p.lookahead);
    pnh.param("max_vel_theta", p.max_vel_theta, p.max_vel_theta);
    double timeout = 0.5;
    pnh.param("fusion_timeout", timeout, timeout);
    corrector_.setParams(p, timeout);  // throws naming a bad parameter

    // The inner planner reads its parameters from its own namespace (~<name>/<inner short name>),
    // as move_base would give it.
    const std::string inner_ns = name + "/" + loader_.getName(inner_name);
    try {
      inner_ = loader_.createInstance(inner_name);
    } catch (const pluginlib::PluginlibException& e) {
      throw std::runtime_error("CompositeLocalPlanner: cannot load inner planner " + inner_name + ": " + e.what());
    }
    inner_->initialize(inner_ns, tf, costmap_ros);
    planner_ = std::make_unique<CorrectedPlanner<nav_core::BaseLocalPlanner>>(inner_.get(), &corrector_);

    std::string topic;
    pnh.param<std::string>("fusion_topic", topic, "/composite_nav/fusion");
    fusion_sub_ = pnh.subscribe<FusionState>(topic, 5, [this](const FusionState::ConstPtr& m) {
      corrector_.update(m->yaw_fused, m->valid, m->header.stamp.toSec());
    });
    ROS_INFO("CompositeLocalPlanner %s: inner %s, fused yaw from %s", name.c_str(), inner_name.c_str(), topic.c_str());
    initialized_ = true;
  }

  bool setPlan(const std::vector<geometry_msgs::PoseStamped>& plan) override {
    return initialized_ && inner_->setPlan(plan);
  }

  bool isGoalReached() override { return initialized_ && inner_->isGoalReached(); }

  bool computeVelocityCommands(geometry_msgs::Twist& cmd_vel) override {
    if (!initialized_) {
      ROS_ERROR_THROTTLE(5, "CompositeLocalPlanner: not initialized");
      return false;
    }
    bool corrected = false;
    const bool ok = planner_->computeVelocityCommands(cmd_vel, ros::Time::now().toSec(), &corrected);
    if (ok && !corrected)
      ROS_WARN_THROTTLE(10, "CompositeLocalPlanner: no fresh valid fused yaw, passing the inner command through");
    return ok;
  }

 private:
  pluginlib::ClassLoader<nav_core::BaseLocalPlanner> loader_;
  boost::shared_ptr<nav_core::BaseLocalPlanner> inner_;
  FusedYawCorrector corrector_;
  std::unique_ptr<CorrectedPlanner<nav_core::BaseLocalPlanner>> planner_;
  ros::Subscriber fusion_sub_;
  bool initialized_ = false;
};

}  // namespace composite_nav

PLUGINLIB_EXPORT_CLASS(composite_nav::CompositeLocalPlanner, nav_core::BaseLocalPlanner)
