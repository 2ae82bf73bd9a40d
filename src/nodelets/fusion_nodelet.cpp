// Fusion nodelet: vision observation + localizer status (or amcl_pose) + odometry in,
// cmd_vel + FusionState + diagnostics out. All fusion and control is in
// composite_nav::Navigator, fed through the same input functions as the Python closed loop
// (navigator_inputs.h); this file maps the config, converts and checks messages, steps the
// core on a ROS-time timer (so it works with /clock) under one mutex, and publishes.
// Hostile input (doc/FUSION.md, "Bad input and faults") is refused here, before the core
// sees it: every refusal is counted per cause and logged once per cause per 5 s.
#include <composite_nav/AisleAhead.h>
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

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <sstream>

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

constexpr double kCmdInTimeout = 0.5;  // s, wrapper mode: older cmd_vel_in -> zero
constexpr double kLogPeriod = 5.0;     // s, one log line per cause per period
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
    // Latched: a vision nodelet started later still learns the aisle it is in. The first
    // control step announces the first aisle.
    aisle_pub_ = nh.advertise<AisleAhead>("aisle_ahead", 1, true);

    diag_.setHardwareID("composite_nav_fusion");
    diag_.add("fusion", this, &FusionNodelet::diagnose);
    // force_update: update() waits for ROS time to pass its last publication plus the period,
    // which after a jump back of the clock is seconds to minutes away.
    diag_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { diag_.force_update(); });

    // The reconfigure callback runs once here with the ~parameters (or the .cfg defaults)
    // and creates the control timer; if it rejects them the nodelet does not start.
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

  // The node's own rules on a config: every double finite and in its .cfg range (the server
  // lets NaN through), and odometry allowed to report the turn rate the robot is asked for.
  std::string configProblem(const FusionConfig& c) const {
    const ros_conv::InputProblem d = ros_conv::checkConfigDoubles(c);
    if (!d.ok()) return d.detail;
    if (!(c.max_vel_theta < c.max_odom_rate))
      return ros_conv::joined("max_vel_theta = ", c.max_vel_theta, " must be below max_odom_rate = ", c.max_odom_rate,
                 " (odometry beyond max_odom_rate is dropped as unphysical)");
    return "";
  }

  void onReconfigure(FusionConfig& config, uint32_t /*level*/) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string problem = configProblem(config);
    if (problem.empty()) {
      try {
        navigator_->setParams(paramsFromConfig(config));  // validates; throws leaving the old params
      } catch (const std::exception& e) {
        problem = e.what();
      }
    }
    if (!problem.empty()) {
      ++rejected_;
      if (!have_config_) {
        // At start-up there is nothing in force to fall back on but the defaults, which would
        // silently drop what the launch file asked for (wrapper_mode, speeds).
        NODELET_FATAL("fusion: the initial parameters are rejected, not starting: %s", problem.c_str());
        throw std::invalid_argument(problem);
      }
      // Rejected, not clamped: the parameters in force stay, and writing them back into
      // `config` makes the server report and keep them, so the next change starts from them.
      NODELET_ERROR("fusion reconfigure rejected, keeping the parameters in force: %s", problem.c_str());
      config = config_;
      return;
    }
    if (wrapper_mode_ != config.wrapper_mode)
      NODELET_INFO("fusion: %s mode", config.wrapper_mode ? "wrapper (correcting cmd_vel_in)" : "line following");
    wrapper_mode_ = config.wrapper_mode;
    step_on_input_ = config.step_on_input;
    max_odom_rate_ = config.max_odom_rate;
    if (config.control_rate != control_rate_ || !timer_.isValid()) {
      control_rate_ = config.control_rate;  // finite and in [1, 200]: configProblem
      timer_ = getNodeHandle().createTimer(ros::Duration(1.0 / control_rate_), &FusionNodelet::onTimer, this);
    }
    config_ = config;
    have_config_ = true;
    ++reconfigure_count_;
  }

  // ---- time and refusals ----------------------------------------------------------
  // Called with mutex_ held, first thing in every callback: ROS time now, after handling a
  // jump back of the clock.
  double rosNow() {
    const double now = ros::Time::now().toSec();
    const double back = clock_.update(now);
    if (back > 0) resetTime(back);
    return now;
  }

  // Called with mutex_ held. After ROS time went back (a bag loop, a simulator restart) every
  // stamp and receive time seen lies in the future: forget them all (as tf2 clears its
  // buffer), so new messages are not "older than the last" and no age comes out negative,
  // and restart the route, whose progress belongs to the old timeline.
  void resetTime(double back) {
    NODELET_WARN("fusion: ROS time jumped back by %.3f s (bag loop or clock reset): restarting the route, "
                 "forgetting the last stamps and receive times",
                 back);
    navigator_->setRoute(navigator_->route());
    navigator_->setVision(VisionInput{});
    navigator_->setLaser(LaserInput{});
    navigator_->setYawRate(0.0);
    navigator_->setSpeed(NAN);
    vision_gate_.reset();
    laser_gate_.reset();
    last_vision_rx_ = last_laser_rx_ = last_odom_rx_ = last_cmd_in_rx_ = -1;
    last_step_ = 0;
    cmd_in_v_ = cmd_in_w_ = 0;
    ++time_jumps_;
  }

  // Called with mutex_ held: counts a refused message under "<topic>: <cause>" and logs it
  // unless that cause was logged in the last kLogPeriod s (distinct causes are each logged).
  void drop(const char* topic, const ros::Subscriber& sub, const ros_conv::InputProblem& p) {
    const auto n = drops_.add(std::string(topic) + ": " + p.cause, ros::WallTime::now().toSec());
    if (n.log)
      NODELET_ERROR("dropping %s on %s: %s (%lu so far)", topic, sub.getTopic().c_str(), p.text().c_str(),
                    static_cast<unsigned long>(n.count));
  }

  // ---- inputs -------------------------------------------------------------------
  void onVision(const AisleObservationConstPtr& msg) {
    const ros::WallTime rx = ros::WallTime::now();  // for the latency debug log only
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = rosNow();
    ros_conv::InputProblem problem = vision_gate_.check(msg->header.stamp, now);
    if (problem.ok()) problem = ros_conv::checkObservation(*msg);
    if (!problem.ok()) {
      drop("aisle_observation", vision_sub_, problem);
      ++vision_dropped_;
      return;
    }
    vision_gate_.accept(msg->header.stamp);
    last_vision_rx_ = now;
    ++vision_count_;
    YawMode yaw_mode = YawMode::LookAhead;
    const VisionResult r = ros_conv::fromMsg(*msg, &yaw_mode);
    // An invalid observation is not steered by: the navigator drops the vision at once
    // instead of using the previous observation until it goes stale.
    const VisionInput in = visionInput(r, msg->header.stamp.toSec(), yaw_mode);
    if (!msg->valid) {
      ++vision_invalid_;
      if (invalid_.add("aisle_observation: " + msg->reason, rx.toSec()).log)
        NODELET_WARN("aisle_observation invalid (%s): vision not used", msg->reason.c_str());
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
    const double now = rosNow();
    if (!msg->valid) {
      ++laser_invalid_;
      if (invalid_.add("localizer_status: " + msg->reason, rx.toSec()).log)
        NODELET_WARN("localizer_status invalid (%s): laser not used", msg->reason.c_str());
    }
    useLaser(ros_conv::fromMsg(*msg), msg->header.stamp, ros_conv::checkStatus(*msg), "localizer_status", rx, now);
  }

  void onAmclPose(const geometry_msgs::PoseWithCovarianceStampedConstPtr& msg) {
    const ros::WallTime rx = ros::WallTime::now();
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = rosNow();
    useLaser(ros_conv::fromAmclPose(*msg), msg->header.stamp, ros_conv::checkAmclPose(*msg), "amcl_pose", rx, now);
  }

  // Called with mutex_ held: one path for both laser sources. A stamp problem is reported
  // before a content problem.
  void useLaser(const LocalizerEstimate& e, const ros::Time& stamp, ros_conv::InputProblem problem, const char* topic,
                const ros::WallTime& rx, double now) {
    const ros_conv::InputProblem stamp_problem = laser_gate_.check(stamp, now);
    if (!stamp_problem.ok()) problem = stamp_problem;
    if (!problem.ok()) {
      drop(topic, laser_sub_, problem);
      ++laser_dropped_;
      return;
    }
    laser_gate_.accept(stamp);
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
    const double now = rosNow();
    // The odometry rate predicts the fused yaw between samples: 50 rad/s, finite, turned a
    // fused yaw of two sources saying 0 into 3 rad.
    ros_conv::InputProblem problem;
    if (!finite(w))
      problem = {"non-finite angular velocity", ""};
    else if (std::abs(w) > max_odom_rate_)
      problem = {"angular velocity beyond max_odom_rate",
                 ros_conv::joined("angular.z = ", w, " rad/s, ~max_odom_rate = ", max_odom_rate_, " rad/s")};
    if (!problem.ok()) {
      drop("odom", odom_sub_, problem);
      ++odom_dropped_;
      return;
    }
    last_odom_rx_ = now;
    navigator_->setYawRate(w);
    // The forward speed feeds the fusion's noise estimator (dead reckoning); a bad one is
    // left out (the navigator then uses its own command) rather than dropping the message.
    const double v = msg->twist.twist.linear.x;
    navigator_->setSpeed(finite(v) && std::abs(v) < 10.0 ? v : NAN);
  }

  void onCmdIn(const geometry_msgs::TwistConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = rosNow();
    if (!finite(msg->linear.x) || !finite(msg->angular.z)) {
      drop("cmd_vel_in", cmd_in_sub_, {"non-finite velocity", ros_conv::joined("linear.x = ", msg->linear.x, ", angular.z = ",
                                                                   msg->angular.z)});
      ++cmd_in_dropped_;
      return;
    }
    // Stored as sent; bounded when published (the limits may change in between).
    cmd_in_v_ = msg->linear.x;
    cmd_in_w_ = msg->angular.z;
    last_cmd_in_rx_ = now;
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
    const double now = rosNow();
    // With step_on_input the inputs drive the loop; the timer only keeps it going (and
    // ramps down) when they stop.
    if (step_on_input_ && last_step_ > 0 && now - last_step_ < 0.9 / control_rate_) return;
    stepAndPublish(now);
  }

  // Called with mutex_ held. Steps the core even without new messages: that is what
  // makes stale sources ramp the robot down.
  void stepAndPublish(double now) {
    // Any step back restarts (a jump of more than kTimeJumpBack was already handled by rosNow).
    if (last_step_ > 0 && now < last_step_ - 1e-6) resetTime(last_step_ - now);
    const double dt = last_step_ > 0 ? std::min(now - last_step_, 0.5) : 1.0 / control_rate_;
    last_step_ = now;
    // Odometry older than the staleness limit predicts nothing.
    if (now - last_odom_rx_ > navigator_->params().stale_timeout) {
      navigator_->setYawRate(0.0);
      navigator_->setSpeed(NAN);
    }
    const NavOutput out = navigator_->step(now, dt);
    announceAisle(now);

    double v = out.v, w = out.w;
    std::string reason = std::string(phaseName(out.phase)) + ": " + out.reason;
    if (out.phase == NavPhase::Stopping) {
      // Say which source is missing and for how long (the core only says that none is usable).
      // "never": not since the start or since ROS time last jumped back.
      auto age = [&](double rx) {
        if (rx < 0) return std::string("never");
        char buf[48];
        std::snprintf(buf, sizeof buf, "last %.1f s ago", now - rx);
        return std::string(buf);
      };
      reason += " (vision " + age(last_vision_rx_) + ", laser " + age(last_laser_rx_) + ")";
    }
    if (wrapper_mode_) {
      if (last_cmd_in_rx_ < 0 || now - last_cmd_in_rx_ > kCmdInTimeout) {
        // The upstream planner is gone: a stop, at once.
        v = w = 0.0;
        reason = "wrapper: cmd_vel_in stale, publishing zero";
      } else {
        // What the planner asks is first bounded to the robot's limits (1e308 would overflow
        // the correction), then corrected, then rate-limited from the last published command:
        // a start from standstill ramps up at acc_lim_x / acc_lim_theta like any other change,
        // and a hostile reversal (0.4 -> -50 m/s) takes the deceleration the robot has. Only
        // the loss of the planner (above) stops at once.
        const NavigationParams& p = navigator_->params();
        const double v_in = std::clamp(cmd_in_v_, -p.max_vel_x, p.max_vel_x);
        const double w_in = std::clamp(cmd_in_w_, -p.max_vel_theta, p.max_vel_theta);
        double v_target = 0, w_target = 0;
        correctCommand(v_in, w_in, out.yaw_fused, out.fused_valid, p, &v_target, &w_target);
        wrapper_cmd_.apply(v_target, w_target, dt, p, &v, &w);
        reason = out.fused_valid
                     ? "wrapper: corrected by the fused yaw"
                     : "wrapper: no fused yaw, passing cmd_vel_in through within the limits (" + out.reason + ")";
      }
    }
    wrapper_cmd_.hold(v, w);  // rate limits in wrapper mode start from what was last published
    last_out_ = out;
    last_reason_ = reason;
    const double yaw_rate_used = navigator_->yawRate();
    const double speed_used = navigator_->speed();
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
    st->along_std = out.along_std;
    st->progress_gated = out.progress_gated;
    st->lateral_laser = out.lateral_laser;
    st->lateral_vision = out.lateral_vision;
    st->laser_excess_std = out.laser_excess_std;
    st->on_aisle = out.on_aisle;
    st->remaining = out.remaining;
    st->heading_error = out.heading_error;
    st->now = now;
    st->dt = dt;
    st->yaw_rate = yaw_rate_used;
    st->speed = speed_used;
    st->vision_stamp = vision_gate_.last();
    st->laser_stamp = laser_gate_.last();
    state_pub_.publish(st);
  }

  // Called with mutex_ held: publishes the aisle ahead when it
  // is not the one last announced (a new leg, a restarted route). Nothing when no aisle is
  // left: the vision keeps the last width.
  void announceAisle(double now) {
    const int a = navigator_->aisleAhead();
    if (a < 0 || a == announced_aisle_) return;
    const RouteLeg& leg = navigator_->route()[a];
    AisleAhead msg;
    msg.header.stamp.fromSec(now);
    msg.leg = a;
    msg.width = leg.width;
    msg.nav_line = leg.line == NavLine::Left ? AisleObservation::LINE_LEFT : AisleObservation::LINE_RIGHT;
    aisle_pub_.publish(msg);
    announced_aisle_ = a;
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
    stat.add("max_odom_rate (rad/s)", max_odom_rate_);
    stat.add("time jumps back", time_jumps_);
    for (const auto& kv : drops_.counts()) stat.add("dropped " + kv.first, kv.second);
  }

  std::mutex mutex_;  // guards navigator_, the inputs and the counters
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<Navigator> navigator_;
  FusionConfig config_;  // the last accepted configuration (valid once have_config_)
  bool have_config_ = false;
  bool wrapper_mode_ = false, step_on_input_ = false;
  double control_rate_ = 0.0;
  double max_odom_rate_ = 0.0;  // rad/s, set by the first reconfigure
  ros_conv::StampGate vision_gate_, laser_gate_;
  ros_conv::ClockWatch clock_;
  ros_conv::CauseCounter drops_{kLogPeriod}, invalid_{kLogPeriod};
  double last_vision_rx_ = -1, last_laser_rx_ = -1, last_odom_rx_ = -1, last_cmd_in_rx_ = -1, last_step_ = 0;
  double cmd_in_v_ = 0, cmd_in_w_ = 0;
  LimitedCommand wrapper_cmd_;              // the last published command; limits wrapper mode
  NavOutput last_out_;
  std::string last_reason_ = "none";
  uint64_t vision_count_ = 0, vision_invalid_ = 0, vision_dropped_ = 0, laser_count_ = 0, laser_invalid_ = 0,
           laser_dropped_ = 0, odom_dropped_ = 0, cmd_in_dropped_ = 0, steps_ = 0, reconfigure_count_ = 0,
           rejected_ = 0, time_jumps_ = 0;

  ros::Publisher cmd_pub_, state_pub_, aisle_pub_;
  int announced_aisle_ = -1;  // route index last published on aisle_ahead
  ros::Subscriber vision_sub_, laser_sub_, odom_sub_, cmd_in_sub_;
  ros::Timer timer_, diag_timer_;
  ros::WallTime cmd_wall_;  // when the last cmd_vel was published (latency debug log)
  diagnostic_updater::Updater diag_;
  std::unique_ptr<dynamic_reconfigure::Server<FusionConfig>> reconfigure_;
};

}  // namespace composite_nav

PLUGINLIB_EXPORT_CLASS(composite_nav::FusionNodelet, nodelet::Nodelet)
