// nav_core::BaseLocalPlanner plugin composite_nav/CompositeLocalPlanner: loads an inner
// local planner through pluginlib (~inner_planner, e.g. teb_local_planner/TebLocalPlannerROS)
// and, from the latest composite_nav/FusionState, hands it a local plan along the fused
// navigation line within aisles (plan_feeder.h); dwelling at a monitoring point is a zero
// command. (Correcting the inner planner's command with the fused yaw instead was measured
// and dropped: the inner planner fights the added term, README "Inside move_base".)
// Built when nav_core is found; without it, compiled against test/nav_core_double.
#include <composite_nav/FusionState.h>
#include <costmap_2d/costmap_2d_ros.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_core/base_local_planner.h>
#include <pluginlib/class_list_macros.hpp>
#include <pluginlib/class_loader.hpp>
#include <ros/ros.h>
#include <tf2/exceptions.h>
#include <tf2_ros/buffer.h>

#include <cmath>
#include <memory>
#include <string>

#include "plan_feeder.h"

namespace composite_nav {

namespace {
geometry_msgs::Quaternion yawQuat(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(0.5 * yaw);
  q.w = std::cos(0.5 * yaw);
  return q;
}
}  // namespace

class CompositeLocalPlanner : public nav_core::BaseLocalPlanner {
 public:
  CompositeLocalPlanner() : loader_("nav_core", "nav_core::BaseLocalPlanner") {}
  ~CompositeLocalPlanner() override {
    fusion_sub_.shutdown();
    feeder_.reset();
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
    PlanFeederParams fp;
    pnh.param("fusion_timeout", fp.timeout, fp.timeout);
    pnh.param("plan_spacing", fp.spacing, fp.spacing);
    pnh.param("plan_max_length", fp.max_length, fp.max_length);
    fp.validate();  // throws naming the bad parameter

    // The inner planner reads its parameters from its own namespace (~<name>/<inner short name>).
    const std::string inner_ns = name + "/" + loader_.getName(inner_name);
    try {
      inner_ = loader_.createInstance(inner_name);
    } catch (const pluginlib::PluginlibException& e) {
      throw std::runtime_error("CompositeLocalPlanner: cannot load inner planner " + inner_name + ": " + e.what());
    }
    inner_->initialize(inner_ns, tf, costmap_ros);
    tf_ = tf;
    global_frame_ = costmap_ros->getGlobalFrameID();
    base_frame_ = costmap_ros->getBaseFrameID();
    feeder_ = std::make_unique<PlanFeeder<nav_core::BaseLocalPlanner>>(
        inner_.get(), &fusion_, fp,
        [this](const std::vector<PlanPose>& plan, double stamp, std::vector<geometry_msgs::PoseStamped>* out) {
          return toGlobal(plan, stamp, out);
        });

    std::string topic;
    pnh.param<std::string>("fusion_topic", topic, "/composite_nav/fusion");
    fusion_sub_ = pnh.subscribe<FusionState>(topic, 5, [this](const FusionState::ConstPtr& m) {
      FusionSnapshot s;
      s.stamp = m->header.stamp.toSec();
      s.valid = m->valid;
      s.phase = m->phase <= FusionState::PHASE_DONE ? static_cast<NavPhase>(m->phase) : NavPhase::Idle;
      s.on_aisle = m->on_aisle;
      s.lateral = m->lateral_fused;
      s.heading_error = m->heading_error;
      s.remaining = m->remaining;
      fusion_.update(s);
    });
    ROS_INFO("CompositeLocalPlanner %s: inner %s, fusion from %s, plans in %s", name.c_str(), inner_name.c_str(),
             topic.c_str(), global_frame_.c_str());
    initialized_ = true;
  }

  bool setPlan(const std::vector<geometry_msgs::PoseStamped>& plan) override {
    return initialized_ && feeder_->setPlan(plan);
  }

  bool isGoalReached() override {
    return initialized_ && feeder_->isGoalReached();
  }

  bool computeVelocityCommands(geometry_msgs::Twist& cmd_vel) override {
    if (!initialized_) {
      ROS_ERROR_THROTTLE(5, "CompositeLocalPlanner: not initialized");
      return false;
    }
    const double now = ros::Time::now().toSec();
    const bool ok = feeder_->computeVelocityCommands(cmd_vel, now);
    const CycleDecision& d = feeder_->lastDecision();
    if (d.kind != last_kind_) {
      ROS_INFO("CompositeLocalPlanner: %s", d.why.c_str());
      last_kind_ = d.kind;
    }
    return ok;
  }

 private:
  // The fused line (base_link at the fusion stamp) in the inner planner's frame: one tf
  // lookup at that stamp, so the plan is where the robot was when the fusion measured it.
  bool toGlobal(const std::vector<PlanPose>& plan, double stamp, std::vector<geometry_msgs::PoseStamped>* out) {
    geometry_msgs::TransformStamped t;
    try {
      t = tf_->lookupTransform(global_frame_, base_frame_, ros::Time(stamp), ros::Duration(0.05));
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5, "CompositeLocalPlanner: no tf %s -> %s at the fusion stamp: %s", global_frame_.c_str(),
                        base_frame_.c_str(), e.what());
      return false;
    }
    const auto& q = t.transform.rotation;
    const double yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
    const double c = std::cos(yaw), s = std::sin(yaw);
    out->clear();
    for (const PlanPose& p : plan) {
      geometry_msgs::PoseStamped ps;
      ps.header.frame_id = global_frame_;
      ps.header.stamp = t.header.stamp;
      ps.pose.position.x = t.transform.translation.x + c * p.x - s * p.y;
      ps.pose.position.y = t.transform.translation.y + s * p.x + c * p.y;
      ps.pose.orientation = yawQuat(yaw + p.yaw);
      out->push_back(ps);
    }
    return true;
  }

  pluginlib::ClassLoader<nav_core::BaseLocalPlanner> loader_;
  boost::shared_ptr<nav_core::BaseLocalPlanner> inner_;
  FusionLatest fusion_;
  std::unique_ptr<PlanFeeder<nav_core::BaseLocalPlanner>> feeder_;
  ros::Subscriber fusion_sub_;
  tf2_ros::Buffer* tf_ = nullptr;
  std::string global_frame_, base_frame_;
  bool initialized_ = false;
  CycleDecision::Kind last_kind_ = CycleDecision::Kind::GlobalPlan;
};

}  // namespace composite_nav

PLUGINLIB_EXPORT_CLASS(composite_nav::CompositeLocalPlanner, nav_core::BaseLocalPlanner)
