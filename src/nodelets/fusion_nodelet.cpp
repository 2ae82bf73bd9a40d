// Fusion nodelet: vision observation + localizer status (or amcl_pose) + odometry in,
// cmd_vel + FusionState + diagnostics out. All fusion and control is in
// composite_nav::Navigator, fed through the same input functions as the Python closed loop
// (navigator_inputs.h); this file maps the config, converts and checks messages, steps the
// core on a ROS-time timer (so it works with /clock) under one mutex, and publishes.
#include <composite_nav/AisleObservation.h>
#include <composite_nav/FusionConfig.h>
#include <composite_nav/FusionState.h>
#include <composite_nav/LocalizerStatus.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>

#include "composite_nav/navigation.h"
#include "composite_nav/navigator_inputs.h"
#include "composite_nav/ros/messages.h"
#include "composite_nav/ros/params.h"
#include "composite_nav/ros/route_io.h"

namespace composite_nav {

namespace {
// The one mapping from the reconfigure config (cfg/Fusion.cfg, the source of truth) to
// the core struct.
NavigationParams paramsFromConfig(const FusionConfig& c) { return ros_conv::paramsFromConfig<NavigationParams>(c); }

// ~variant: the variant's preset values go to the parameter server for every tunable the
// user did not set, before the reconfigure server reads it; explicit values win.
void applyVariantDefaults(ros::NodeHandle& pnh, Variant v) { ros_conv::setUnsetParams(pnh, navigationPreset(v)); }

const char* phaseName(NavPhase p) {
  switch (p) {
    case NavPhase::Idle: return "idle";
    case NavPhase::Following: return "following";
    case NavPhase::Turning: return "turning";
    case NavPhase::Dwelling: return "dwelling";
    case NavPhase::Stopping: return "stopping";
    case NavPhase::Done: return "done";
  }
  return "?";
}

bool finite(double x) { return std::isfinite(x); }

// Stamps more than this ahead of ros::Time::now() are rejected (clock skew between
// machines stays well below it; a bag replayed without --clock does not).
constexpr double kFutureTolerance = 0.2;  // s
constexpr double kCmdInTimeout = 0.5;     // s, wrapper mode: older cmd_vel_in -> zero
}  // namespace

class FusionNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string variant = "improved";
    pnh.param<std::string>("variant", variant, variant);
    try {
      applyVariantDefaults(pnh, variantFromString(variant));
    } catch (const std::exception& e) {
      NODELET_FATAL("fusion: ~variant: %s", e.what());
      throw;
    }
    std::vector<RouteLeg> route;
    try {
      route = ros_conv::loadRoute(pnh);
      navigator_ = std::make_unique<Navigator>(NavigationParams{}, route);
    } catch (const std::exception& e) {
      NODELET_FATAL("fusion: no usable route, not starting: %s", e.what());
      throw;  // a nodelet without a route must not drive; the manager reports the load failure
    }
    NODELET_INFO("fusion: %s variant, route of %zu legs (%zu after expanding transits)", variant.c_str(), route.size(),
                 navigator_->route().size());

    cmd_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 5);
    state_pub_ = nh.advertise<FusionState>("fusion", 10);

    diag_.setHardwareID("composite_nav_fusion");
    diag_.add("fusion", this, &FusionNodelet::diagnose);
    diag_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { diag_.update(); });

    // The reconfigure callback runs once here with the ~parameters (or the .cfg defaults)
    // and creates the control timer.
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<FusionConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback([this](FusionConfig& c, uint32_t level) { onReconfigure(c, level); });

    vision_sub_ = nh.subscribe("aisle_observation", 5, &FusionNodelet::onVision, this,
                               ros::TransportHints().tcpNoDelay());
    std::string laser_source = "localizer";
    pnh.param<std::string>("laser_source", laser_source, laser_source);
    if (laser_source == "amcl") {
      laser_sub_ = nh.subscribe("amcl_pose", 5, &FusionNodelet::onAmclPose, this, ros::TransportHints().tcpNoDelay());
    } else if (laser_source == "localizer") {
      laser_sub_ = nh.subscribe("localizer_status", 5, &FusionNodelet::onLaser, this, ros::TransportHints().tcpNoDelay());
    } else {
      NODELET_FATAL("fusion: ~laser_source must be localizer or amcl, got '%s'", laser_source.c_str());
      throw std::invalid_argument("~laser_source");
    }
    odom_sub_ = nh.subscribe("odom", 10, &FusionNodelet::onOdom, this, ros::TransportHints().tcpNoDelay());
    cmd_in_sub_ = nh.subscribe("cmd_vel_in", 5, &FusionNodelet::onCmdIn, this, ros::TransportHints().tcpNoDelay());
  }

  void onReconfigure(FusionConfig& config, uint32_t /*level*/) {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      const NavigationParams p = paramsFromConfig(config);
      navigator_->setParams(p);  // validates; throws on a bad combination
    } catch (const std::exception& e) {
      // Rejected, not clamped: the previous parameters stay in force.
      NODELET_ERROR("fusion reconfigure rejected, keeping previous parameters: %s", e.what());
      ++rejected_;
      return;
    }
    if (wrapper_mode_ != config.wrapper_mode)
      NODELET_INFO("fusion: %s mode", config.wrapper_mode ? "wrapper (correcting cmd_vel_in)" : "line following");
    wrapper_mode_ = config.wrapper_mode;
    step_on_input_ = config.step_on_input;
    if (config.control_rate != control_rate_ || !timer_.isValid()) {
      control_rate_ = config.control_rate;
      timer_ = getNodeHandle().createTimer(ros::Duration(1.0 / control_rate_), &FusionNodelet::onTimer, this);
    }
    ++reconfigure_count_;
  }

  // ---- inputs -------------------------------------------------------------------
  // Checks shared by both sources: returns an empty string when the stamp is usable.
  std::string checkStamp(const ros::Time& stamp, const ros::Time& last, double now) const {
    if (stamp.isZero()) return "zero stamp";
    if (stamp.toSec() > now + kFutureTolerance) return "stamp " + std::to_string(stamp.toSec()) + " is in the future (now " + std::to_string(now) + ")";
    if (!last.isZero() && stamp < last)
      return "stamp " + std::to_string(stamp.toSec()) + " is older than the last one " + std::to_string(last.toSec());
    return "";
  }

  void onVision(const AisleObservationConstPtr& msg) {
    const ros::WallTime rx = ros::WallTime::now();  // for the latency debug log only
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = ros::Time::now().toSec();
    std::string problem = checkStamp(msg->header.stamp, last_vision_stamp_, now);
    if (problem.empty()) problem = ros_conv::checkObservation(*msg);
    if (!problem.empty()) {
      NODELET_ERROR_THROTTLE(5, "dropping aisle_observation: %s", problem.c_str());
      ++vision_dropped_;
      return;
    }
    last_vision_stamp_ = msg->header.stamp;
    last_vision_rx_ = now;
    ++vision_count_;
    YawMode yaw_mode = YawMode::LookAhead;
    const VisionResult r = ros_conv::fromMsg(*msg, &yaw_mode);
    // An invalid observation is not steered by: the navigator drops the vision at once
    // instead of using the previous observation until it goes stale.
    const VisionInput in = visionInput(r, msg->header.stamp.toSec(), yaw_mode);
    if (!msg->valid) {
      ++vision_invalid_;
      NODELET_WARN_THROTTLE(5, "aisle_observation invalid (%s): vision not used", msg->reason.c_str());
    }
    navigator_->setVision(in);
    if (step_on_input_) {
      stepAndPublish(now);
      logLatency("aisle_observation", msg->header.stamp, rx);
    }
  }

  void onLaser(const LocalizerStatusConstPtr& msg) {
    const ros::WallTime rx = ros::WallTime::now();  // for the latency debug log only
    std::lock_guard<std::mutex> lock(mutex_);
    if (!msg->valid) {
      ++laser_invalid_;
      NODELET_WARN_THROTTLE(5, "localizer_status invalid (%s): laser not used", msg->reason.c_str());
    }
    useLaser(ros_conv::fromMsg(*msg), msg->header.stamp, ros_conv::checkStatus(*msg), "localizer_status", rx);
  }

  void onAmclPose(const geometry_msgs::PoseWithCovarianceStampedConstPtr& msg) {
    const ros::WallTime rx = ros::WallTime::now();
    std::lock_guard<std::mutex> lock(mutex_);
    std::string problem;
    for (double c : msg->pose.covariance)
      if (!finite(c)) problem = "non-finite covariance";
    const LocalizerEstimate e = ros_conv::fromAmclPose(*msg);
    if (!finite(e.pose.x) || !finite(e.pose.y) || !finite(e.pose.yaw)) problem = "non-finite pose";
    if (problem.empty() && (e.covariance(0, 0) < 0 || e.covariance(1, 1) < 0)) problem = "negative variance";
    useLaser(e, msg->header.stamp, problem, "amcl_pose", rx);
  }

  // Called with mutex_ held: one path for both laser sources.
  void useLaser(const LocalizerEstimate& e, const ros::Time& stamp, std::string problem, const char* topic,
                const ros::WallTime& rx) {
    const double now = ros::Time::now().toSec();
    const std::string stamp_problem = checkStamp(stamp, last_laser_stamp_, now);
    if (!stamp_problem.empty()) problem = stamp_problem;
    if (!problem.empty()) {
      NODELET_ERROR_THROTTLE(5, "dropping %s: %s", topic, problem.c_str());
      ++laser_dropped_;
      return;
    }
    last_laser_stamp_ = stamp;
    last_laser_rx_ = now;
    ++laser_count_;
    navigator_->setLaser(laserInput(e));
    if (step_on_input_) {
      stepAndPublish(now);
      logLatency(topic, stamp, rx);
    }
  }

  void onOdom(const nav_msgs::OdometryConstPtr& msg) {
    const double w = msg->twist.twist.angular.z;
    std::lock_guard<std::mutex> lock(mutex_);
    if (!finite(w)) {
      NODELET_ERROR_THROTTLE(5, "dropping odom: non-finite angular velocity");
      ++odom_dropped_;
      return;
    }
    last_odom_rx_ = ros::Time::now().toSec();
    navigator_->setYawRate(w);
  }

  void onCmdIn(const geometry_msgs::TwistConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!finite(msg->linear.x) || !finite(msg->angular.z)) {
      NODELET_ERROR_THROTTLE(5, "dropping cmd_vel_in: non-finite velocity");
      ++cmd_in_dropped_;
      return;
    }
    cmd_in_v_ = msg->linear.x;
    cmd_in_w_ = msg->angular.z;
    last_cmd_in_rx_ = ros::Time::now().toSec();
  }

  // Off by default (a disabled debug log costs one branch). test/bench/bench_latency.py
  // enables it to split its end-to-end latency into its own transport and the time spent
  // in the manager (input callback entry -> cmd_vel publish, wall clock).
  void logLatency(const char* input, const ros::Time& stamp, const ros::WallTime& rx) {
    NODELET_DEBUG_NAMED("latency", "latency %s stamp %.6f rx %.6f cmd_vel %.6f", input, stamp.toSec(), rx.toSec(),
                        cmd_wall_.toSec());
  }

  // ---- control ------------------------------------------------------------------
  void onTimer(const ros::TimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = ros::Time::now().toSec();
    // With step_on_input the inputs drive the loop; the timer only keeps it going (and
    // ramps down) when they stop.
    if (step_on_input_ && last_step_ > 0 && now - last_step_ < 0.9 / control_rate_) return;
    stepAndPublish(now);
  }

  // Called with mutex_ held. Steps the core even without new messages: that is what
  // makes stale sources ramp the robot down.
  void stepAndPublish(double now) {
    if (last_step_ > 0 && now < last_step_ - 1e-6) {
      NODELET_WARN("fusion: time jumped back by %.3f s (bag loop or clock reset): restarting the route",
                   last_step_ - now);
      navigator_->setRoute(navigator_->route());
      navigator_->setVision(VisionInput{});
      navigator_->setLaser(LaserInput{});
      last_vision_stamp_ = last_laser_stamp_ = ros::Time();
      last_step_ = 0;
    }
    const double dt = last_step_ > 0 ? std::min(now - last_step_, 0.5) : 1.0 / control_rate_;
    last_step_ = now;
    // Odometry older than the staleness limit predicts nothing.
    if (now - last_odom_rx_ > navigator_->params().stale_timeout) navigator_->setYawRate(0.0);
    const NavOutput out = navigator_->step(now, dt);

    double v = out.v, w = out.w;
    std::string reason = std::string(phaseName(out.phase)) + ": " + out.reason;
    if (out.phase == NavPhase::Stopping) {
      // Say which source is missing and for how long (the core only says that none is usable).
      char buf[96];
      auto age = [&](double rx) { return rx > 0 ? now - rx : -1.0; };
      std::snprintf(buf, sizeof buf, " (vision last %.1f s ago, laser last %.1f s ago; -1 = never)",
                    age(last_vision_rx_), age(last_laser_rx_));
      reason += buf;
    }
    if (wrapper_mode_) {
      if (now - last_cmd_in_rx_ > kCmdInTimeout) {
        v = w = 0.0;
        reason = "wrapper: cmd_vel_in stale, publishing zero";
      } else {
        correctCommand(cmd_in_v_, cmd_in_w_, out.yaw_fused, out.fused_valid, navigator_->params(), &v, &w);
        reason = out.fused_valid ? "wrapper: corrected by the fused yaw"
                                 : "wrapper: no fused yaw, passing cmd_vel_in through (" + out.reason + ")";
      }
    }
    last_out_ = out;
    last_reason_ = reason;
    const double yaw_rate_used = navigator_->yawRate();
    ++steps_;

    geometry_msgs::Twist cmd;
    cmd.linear.x = v;
    cmd.angular.z = w;
    cmd_pub_.publish(cmd);
    cmd_wall_ = ros::WallTime::now();

    auto st = boost::make_shared<FusionState>();
    st->header.stamp.fromSec(now);
    st->mode = static_cast<uint8_t>(navigator_->params().mode);
    st->dominant = static_cast<uint8_t>(out.dominant);
    st->yaw_vision = out.yaw_vision;
    st->yaw_laser = out.yaw_laser;
    st->reliability_vision = out.weight_vision;
    st->reliability_laser = out.weight_laser;
    st->vision_fresh = out.vision_fresh;
    st->laser_fresh = out.laser_fresh;
    st->yaw_fused = out.yaw_fused;
    st->lateral_fused = out.lateral_fused;
    st->valid = out.fused_valid;
    st->reason = reason;
    st->cmd_v = v;
    st->cmd_w = w;
    st->phase = static_cast<uint8_t>(out.phase);
    st->leg = out.leg;
    st->along = out.along;
    st->lateral_laser = out.lateral_laser;
    st->on_aisle = out.on_aisle;
    st->remaining = out.remaining;
    st->heading_error = out.heading_error;
    st->now = now;
    st->dt = dt;
    st->yaw_rate = yaw_rate_used;
    st->vision_stamp = last_vision_stamp_;
    st->laser_stamp = last_laser_stamp_;
    state_pub_.publish(st);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = ros::Time::now().toSec();
    auto age = [&](double t) { return t > 0 ? now - t : -1.0; };
    const NavPhase ph = last_out_.phase;
    if (steps_ == 0)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no control step yet");
    else if (ph == NavPhase::Stopping)
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, last_reason_);
    else if (!last_out_.vision_fresh || !last_out_.laser_fresh)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, last_reason_ + (last_out_.vision_fresh ? " (laser stale)" : " (vision stale)"));
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, last_reason_);
    stat.add("phase", phaseName(ph));
    stat.add("reason", last_reason_);
    stat.add("leg", last_out_.leg);
    stat.add("along (m)", last_out_.along);
    stat.add("wrapper mode", wrapper_mode_);
    stat.add("vision fresh", last_out_.vision_fresh);
    stat.add("laser fresh", last_out_.laser_fresh);
    stat.add("vision age (s)", age(last_vision_rx_));
    stat.add("laser age (s)", age(last_laser_rx_));
    stat.add("odom age (s)", age(last_odom_rx_));
    stat.add("cmd_vel_in age (s)", age(last_cmd_in_rx_));
    stat.add("vision gated", last_out_.vision_gated);
    stat.add("laser gated", last_out_.laser_gated);
    stat.add("vision messages", vision_count_);
    stat.add("vision invalid", vision_invalid_);
    stat.add("vision dropped", vision_dropped_);
    stat.add("laser messages", laser_count_);
    stat.add("laser invalid", laser_invalid_);
    stat.add("laser dropped", laser_dropped_);
    stat.add("odom dropped", odom_dropped_);
    stat.add("cmd_vel_in dropped", cmd_in_dropped_);
    stat.add("control steps", steps_);
    stat.add("reconfigures applied", reconfigure_count_);
    stat.add("reconfigures rejected", rejected_);
  }

  std::mutex mutex_;  // guards navigator_, the inputs and the counters
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<Navigator> navigator_;
  bool wrapper_mode_ = false, step_on_input_ = false;
  double control_rate_ = 0.0;
  ros::Time last_vision_stamp_, last_laser_stamp_;
  double last_vision_rx_ = -1, last_laser_rx_ = -1, last_odom_rx_ = -1, last_cmd_in_rx_ = -1, last_step_ = 0;
  double cmd_in_v_ = 0, cmd_in_w_ = 0;
  NavOutput last_out_;
  std::string last_reason_ = "none";
  uint64_t vision_count_ = 0, vision_invalid_ = 0, vision_dropped_ = 0, laser_count_ = 0, laser_invalid_ = 0,
           laser_dropped_ = 0, odom_dropped_ = 0, cmd_in_dropped_ = 0, steps_ = 0, reconfigure_count_ = 0,
           rejected_ = 0;

  ros::Publisher cmd_pub_, state_pub_;
  ros::Subscriber vision_sub_, laser_sub_, odom_sub_, cmd_in_sub_;
  ros::Timer timer_, diag_timer_;
  ros::WallTime cmd_wall_;  // when the last cmd_vel was published (latency debug log)
  diagnostic_updater::Updater diag_;
  std::unique_ptr<dynamic_reconfigure::Server<FusionConfig>> reconfigure_;
};

}  // namespace composite_nav

PLUGINLIB_EXPORT_CLASS(composite_nav::FusionNodelet, nodelet::Nodelet)
