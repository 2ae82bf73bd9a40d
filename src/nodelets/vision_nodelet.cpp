// Vision nodelet: image + camera_info in, composite_nav/AisleObservation out, debug
// overlay only while someone subscribes. All work is in composite_nav::VisionPipeline;
// this file converts messages, checks input, and guards the pipeline with a mutex. Hostile
// input (doc/VISION.md, "Bad input and faults") is refused here: every refusal is counted
// per cause and logged once per cause per 5 s.
#include <composite_nav/AisleAhead.h>
#include <composite_nav/AisleObservation.h>
#include <composite_nav/VisionConfig.h>
#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/publisher.h>
#include <dynamic_reconfigure/server.h>
#include <image_transport/image_transport.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>

#include <memory>
#include <mutex>
#include <string>

#include "composite_nav/navigator_inputs.h"
#include "composite_nav/ros/conversions.h"
#include "composite_nav/ros/messages.h"
#include "composite_nav/ros/params.h"
#include "composite_nav/vision.h"

namespace composite_nav {

namespace {
// The one mapping from the reconfigure config (cfg/Vision.cfg, generated from
// params/vision.def) to the core struct.
VisionParams paramsFromConfig(const VisionConfig& c) { return ros_conv::paramsFromConfig<VisionParams>(c); }

constexpr double kLogPeriod = 5.0;  // s, one log line per cause per period

void mountingFromConfig(const VisionConfig& c, CameraModel* cam) {
  cam->cam_x = c.cam_x;
  cam->cam_y = c.cam_y;
  cam->cam_z = c.cam_z;
  cam->cam_pitch = c.cam_pitch;
  cam->cam_roll = c.cam_roll;
}
}  // namespace

class VisionNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    std::vector<double> H;
    if (pnh.getParam("H_img_from_floor", H)) {
      if (H.size() != 9) {
        NODELET_ERROR("~H_img_from_floor must have 9 entries (row-major 3x3), got %zu: ignored", H.size());
      } else {
        for (int i = 0; i < 9; ++i) H_given_(i / 3, i % 3) = H[i];
        have_H_ = true;
      }
    }
    // ~variant: the variant's preset (the edge rule, the yaw and the speed levers) for what the
    // user did not set.
    std::string variant = "improved";
    pnh.param<std::string>("variant", variant, variant);
    try {
      const VisionParams preset = visionPreset(variantFromString(variant));
      if (!pnh.hasParam("edge_pairing")) pnh.setParam("edge_pairing", preset.edge_pairing);
      if (!pnh.hasParam("yaw_mode")) pnh.setParam("yaw_mode", static_cast<int>(preset.yaw_mode));
      if (!pnh.hasParam("decimation")) pnh.setParam("decimation", preset.decimation);
      if (!pnh.hasParam("track_band_px")) pnh.setParam("track_band_px", preset.track_band_px);
    } catch (const std::exception& e) {
      NODELET_FATAL("vision: ~variant: %s", e.what());
      throw;
    }
    pipeline_ = std::make_unique<VisionPipeline>(VisionParams{}, camera_);

    it_ = std::make_unique<image_transport::ImageTransport>(nh);
    obs_pub_ = nh.advertise<AisleObservation>("aisle_observation", 10);
    debug_pub_ = it_->advertise("vision_debug", 1);

    diag_.setHardwareID("composite_nav_vision");
    diag_.add("vision", this, &VisionNodelet::diagnose);
    // force_update: update() waits for ROS time to pass its last publication plus the period,
    // which after a jump back of the clock is seconds to minutes away.
    diag_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { diag_.force_update(); });

    // Rejected initial parameters leave these (the .cfg defaults, which VisionParams{} and the
    // camera's mounting defaults equal) in force, and the server reports them.
    config_ = VisionConfig::__getDefault__();
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<VisionConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback([this](VisionConfig& c, uint32_t level) { onReconfigure(c, level); });

    info_sub_ = nh.subscribe("camera_info", 5, &VisionNodelet::onCameraInfo, this);
    image_sub_ = it_->subscribe("image", 5, &VisionNodelet::onImage, this);
    aisle_sub_ = nh.subscribe("aisle_ahead", 2, &VisionNodelet::onAisleAhead, this);
  }

  // Called with mutex_ held: the config's parameters, with the announced aisle's width and
  // line when follow_route is on and an aisle was announced.
  VisionParams effectiveParams(const VisionConfig& config) const {
    const VisionParams p = paramsFromConfig(config);
    if (!config.follow_route || !have_aisle_) return p;
    return visionParamsForAisle(p, aisle_width_, aisle_line_);
  }

  void onAisleAhead(const AisleAheadConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    rosNow();
    auto refuse = [&](const ros_conv::InputProblem& problem) {
      drop("aisle_ahead", aisle_sub_.getTopic(), problem);
      ++dropped_;
    };
    if (msg->nav_line != AisleObservation::LINE_LEFT && msg->nav_line != AisleObservation::LINE_RIGHT)
      return refuse({"unknown nav_line", "nav_line " + std::to_string(msg->nav_line)});
    const NavLine line = msg->nav_line == AisleObservation::LINE_LEFT ? NavLine::Left : NavLine::Right;
    // A width the vision cannot pair for is refused, not clamped: the width in force stays.
    // The range is visionParamsForAisle's (expected_width's, vision.def); config_ is valid, so
    // only the width can make it throw.
    VisionParams p;
    try {
      p = visionParamsForAisle(paramsFromConfig(config_), msg->width, line);
    } catch (const std::exception& e) {
      return refuse({"width out of range", e.what()});
    }
    have_aisle_ = true;
    aisle_width_ = msg->width;
    aisle_line_ = line;
    ++aisles_;
    if (config_.follow_route) pipeline_->setParams(p);
  }

  void onReconfigure(VisionConfig& config, uint32_t /*level*/) {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      // The server lets NaN through its range clamp: name the field here (the mounting's
      // doubles are the node's, not VisionParams').
      const ros_conv::InputProblem d = ros_conv::checkConfigDoubles(config);
      if (!d.ok()) throw std::invalid_argument(d.detail);
      const VisionParams p = effectiveParams(config);
      p.validate();
      CameraModel cam = camera_;
      mountingFromConfig(config, &cam);
      cam.validate();
      // setCamera can still refuse (a singular homography): try it on a copy first, so a
      // rejection leaves the pipeline as it was.
      VisionPipeline trial(p, cam);
      (void)trial;
      pipeline_->setParams(p);
      camera_ = cam;
      use_mounting_ = config.use_mounting;
      applyCamera();
      config_ = config;
      ++reconfigure_count_;
    } catch (const std::exception& e) {
      // Rejected, not clamped: the parameters in force stay, and writing them back into
      // `config` makes the server report and keep them, so the next change starts from them.
      NODELET_ERROR("vision reconfigure rejected, keeping the parameters in force: %s", e.what());
      ++rejected_;
      config = config_;
    }
  }

  // ---- time and refusals ----------------------------------------------------------
  // Called with mutex_ held, first thing in every callback: ROS time now, after handling a
  // jump back of the clock (a bag loop, a simulator restart): the last stamp then lies in
  // the future and every new frame would be "older than the last" until time caught up.
  double rosNow() {
    const double now = ros::Time::now().toSec();
    const double back = clock_.update(now);
    if (back > 0) {
      NODELET_WARN("vision: ROS time jumped back by %.3f s (bag loop or clock reset): forgetting the last stamp", back);
      gate_.reset();
      ++time_jumps_;
    }
    return now;
  }

  // Called with mutex_ held: counts a refused message under "<topic>: <cause>" and logs it
  // unless that cause was logged in the last kLogPeriod s (distinct causes are each logged).
  // `expected`: a start-up race (frames before the first camera_info), a warning.
  void drop(const char* topic, const std::string& resolved, const ros_conv::InputProblem& p, bool expected = false) {
    const auto n = drops_.add(std::string(topic) + ": " + p.cause, ros::WallTime::now().toSec());
    if (!n.log) return;
    if (expected)
      NODELET_WARN("dropping %s on %s: %s (%lu so far)", topic, resolved.c_str(), p.text().c_str(),
                   static_cast<unsigned long>(n.count));
    else
      NODELET_ERROR("dropping %s on %s: %s (%lu so far)", topic, resolved.c_str(), p.text().c_str(),
                    static_cast<unsigned long>(n.count));
  }

  // Called with mutex_ held.
  void applyCamera() {
    pipeline_->setCamera(camera_);
    if (!use_mounting_) {
      if (have_H_)
        pipeline_->setHomography(H_given_);
      else
        NODELET_WARN_THROTTLE(10, "use_mounting is false but ~H_img_from_floor is not set: using the mounting");
    }
  }

  void onCameraInfo(const sensor_msgs::CameraInfoConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    rosNow();
    const ros_conv::InputProblem problem = ros_conv::checkCameraInfo(*msg);
    if (!problem.ok()) {
      drop("camera_info", info_sub_.getTopic(), problem);
      ++dropped_;
      return;
    }
    CameraModel cam = camera_;
    ros_conv::applyCameraInfo(*msg, &cam);
    if (cam.fx == camera_.fx && cam.fy == camera_.fy && cam.cx == camera_.cx && cam.cy == camera_.cy &&
        cam.width == camera_.width && cam.height == camera_.height && cam.distortion_model == camera_.distortion_model &&
        cam.D == camera_.D && have_info_)
      return;
    try {
      cam.validate();
      camera_ = cam;
      applyCamera();
      have_info_ = true;
    } catch (const std::exception& e) {
      drop("camera_info", info_sub_.getTopic(), {"refused by the camera model", e.what()});
      ++dropped_;
    }
  }

  void onImage(const sensor_msgs::ImageConstPtr& msg) {
    const ros::WallTime rx = ros::WallTime::now();  // for the latency debug log only
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = rosNow();
    ros_conv::InputProblem problem = ros_conv::checkImage(*msg);
    if (problem.ok() && !have_info_) problem = {"no valid camera_info yet", "waiting for " + info_sub_.getTopic()};
    // A frame stamped beyond the future tolerance is refused without becoming the last
    // stamp (one frame stamped 1e6 s ahead locked every later one out), and a frame with
    // the last stamp again is a duplicate: processed once.
    if (problem.ok()) problem = gate_.check(msg->header.stamp, now);
    const bool size_differs =
        static_cast<int>(msg->width) != camera_.width || static_cast<int>(msg->height) != camera_.height;
    if (problem.ok() && size_differs)
      problem = {"size differs from camera_info", std::to_string(msg->width) + "x" + std::to_string(msg->height) +
                                                      ", camera_info " + std::to_string(camera_.width) + "x" +
                                                      std::to_string(camera_.height)};
    if (!problem.ok()) {
      drop("image", image_sub_.getTopic(), problem, !have_info_ && problem.cause == "no valid camera_info yet");
      ++dropped_;
      return;
    }
    cv_bridge::CvImageConstPtr cv;
    try {
      namespace enc = sensor_msgs::image_encodings;
      // mono8 and bgr8 are shared without a copy; the others are converted once.
      const std::string target = msg->encoding == enc::MONO8 ? enc::MONO8 : enc::BGR8;
      cv = cv_bridge::toCvShare(msg, target);
    } catch (const std::exception& e) {
      drop("image", image_sub_.getTopic(), {"conversion failed", e.what()});
      ++dropped_;
      return;
    }
    VisionResult r;
    try {
      r = pipeline_->process(cv->image);
    } catch (const std::exception& e) {
      drop("image", image_sub_.getTopic(), {"processing failed", e.what()});
      ++dropped_;
      return;
    }
    gate_.accept(msg->header.stamp);
    ++processed_;
    if (r.valid) ++valid_;
    last_reason_ = r.reason;
    last_reliability_ = r.reliability;

    auto obs = boost::make_shared<AisleObservation>();
    obs->header.stamp = msg->header.stamp;
    obs->header.frame_id = base_frame_;
    ros_conv::toMsg(r, pipeline_->params().yaw_mode, obs.get());
    obs_pub_.publish(obs);
    // Off by default (a disabled debug log costs one branch). test/bench/bench_latency.py
    // enables it to split its end-to-end latency into its own transport and the time
    // spent in the manager (callback entry -> publish, wall clock).
    NODELET_DEBUG_NAMED("latency", "latency image stamp %.6f rx %.6f aisle_observation %.6f",
                        msg->header.stamp.toSec(), rx.toSec(), ros::WallTime::now().toSec());

    if (debug_pub_.getNumSubscribers() > 0) {
      cv_bridge::CvImage out(msg->header, sensor_msgs::image_encodings::BGR8, pipeline_->renderOverlay(cv->image, r));
      debug_pub_.publish(out.toImageMsg());
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::lock_guard<std::mutex> lock(mutex_);
    const double valid_frac = processed_ ? static_cast<double>(valid_) / processed_ : 0.0;
    if (!have_info_)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "waiting for camera_info");
    else if (processed_ == 0)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no images processed");
    else if (last_reason_ != "ok")
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "last frame invalid: " + last_reason_);
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "tracking aisle edges");
    stat.add("frames processed", processed_);
    stat.add("frames valid", valid_);
    stat.add("valid fraction", valid_frac);
    stat.add("messages dropped", dropped_);
    stat.add("last reliability", last_reliability_);
    stat.add("expected width in use (m)", pipeline_->params().expected_width);
    stat.add("aisles announced", aisles_);
    stat.add("reconfigures applied", reconfigure_count_);
    stat.add("reconfigures rejected", rejected_);
    stat.add("time jumps back", time_jumps_);
    for (const auto& kv : drops_.counts()) stat.add("dropped " + kv.first, kv.second);
  }

  std::mutex mutex_;  // guards the pipeline, camera_ and the counters
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<VisionPipeline> pipeline_;
  CameraModel camera_;
  Eigen::Matrix3d H_given_ = Eigen::Matrix3d::Identity();
  bool have_H_ = false, use_mounting_ = true, have_info_ = false;
  // The last aisle announced on aisle_ahead (used when config_.follow_route).
  bool have_aisle_ = false;
  double aisle_width_ = 0.0;
  NavLine aisle_line_ = NavLine::Left;
  std::string base_frame_;
  VisionConfig config_;  // the last accepted configuration
  ros_conv::StampGate gate_{true};  // images: a repeated stamp is a duplicate
  ros_conv::ClockWatch clock_;
  ros_conv::CauseCounter drops_{kLogPeriod};
  std::string last_reason_ = "none";
  double last_reliability_ = 0.0;
  uint64_t aisles_ = 0;
  uint64_t processed_ = 0, valid_ = 0, dropped_ = 0, reconfigure_count_ = 0, rejected_ = 0, time_jumps_ = 0;

  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::Subscriber image_sub_;
  image_transport::Publisher debug_pub_;
  ros::Subscriber info_sub_, aisle_sub_;
  ros::Publisher obs_pub_;
  diagnostic_updater::Updater diag_;
  ros::Timer diag_timer_;
  std::unique_ptr<dynamic_reconfigure::Server<VisionConfig>> reconfigure_;
};

}  // namespace composite_nav

PLUGINLIB_EXPORT_CLASS(composite_nav::VisionNodelet, nodelet::Nodelet)
