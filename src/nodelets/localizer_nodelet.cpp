// Localizer nodelet: LaserScan + tf odom->base_link + a grid map in; amcl_pose,
// map->odom, particlecloud, composite_nav/LocalizerStatus and diagnostics out (amcl's
// topics and tf, so it drops in for amcl). All estimation is in
// composite_nav::Localizer (MRPT core, doc/LOCALIZER.md); this file maps the config, checks and
// converts messages, looks up tf, serialises every core call under one mutex, and publishes.
//
// Bad input (malformed scans, scans in the map or odom frame, scans older than the last,
// missing tf, absurd odometry, bad maps, absurd initial poses) is dropped with an error that
// names the field and the value, throttled per distinct problem (one line per problem and 5 s),
// counted by cause in diagnostics, and never reaches the filter. Scans wait (bounded, in stamp order) for
// their odom -> base_link transform as amcl's tf2 message filter lets them; a clock jump back
// restarts the time line (doc/LOCALIZER.md, "Bad input and faults").
#include <composite_nav/LocalizerStatus.h>
#include <composite_nav/LocalizerConfig.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseArray.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_srvs/Empty.h>
#include <tf2/LinearMath/Matrix3x3.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2/exceptions.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <boost/make_shared.hpp>
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "composite_nav/grid_map.h"
#include "composite_nav/localizer.h"
#include "composite_nav/ros/messages.h"
#include "composite_nav/ros/params.h"

namespace composite_nav {

namespace {
// The one mapping from the reconfigure config (cfg/Localizer.cfg, generated from
// params/localizer.def) to the core struct.
LocalizerParams paramsFromConfig(const LocalizerConfig& c) { return ros_conv::paramsFromConfig<LocalizerParams>(c); }

bool fin(double x) { return std::isfinite(x); }

std::string stripSlash(const std::string& f) { return (!f.empty() && f[0] == '/') ? f.substr(1) : f; }

// Yaw of a quaternion; roll/pitch returned for the level check. False if not finite or ~zero norm.
bool quatToRpy(const geometry_msgs::Quaternion& q, double* roll, double* pitch, double* yaw) {
  if (!fin(q.x) || !fin(q.y) || !fin(q.z) || !fin(q.w)) return false;
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (n < 1e-6) return false;
  tf2::Quaternion tq(q.x / n, q.y / n, q.z / n, q.w / n);
  tf2::Matrix3x3(tq).getRPY(*roll, *pitch, *yaw);
  return fin(*roll) && fin(*pitch) && fin(*yaw);
}

geometry_msgs::Quaternion yawToQuat(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(0.5 * yaw);
  q.w = std::cos(0.5 * yaw);
  return q;
}

Pose2 pose2FromTransform(const geometry_msgs::TransformStamped& t, double* roll, double* pitch, bool* ok) {
  Pose2 p;
  double y = 0.0;
  *ok = fin(t.transform.translation.x) && fin(t.transform.translation.y) &&
        quatToRpy(t.transform.rotation, roll, pitch, &y);
  p.x = t.transform.translation.x;
  p.y = t.transform.translation.y;
  p.yaw = y;
  return p;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// Counters of dropped messages, by cause (the diagnostics list every key, zeros included).
const char* const kCauses[] = {"scan_invalid",       "scan_out_of_order", "scan_queue_full", "clock_jump",
                               "tf_odom",            "tf_laser",          "scan_rejected_core",
                               "map_invalid",        "initialpose_invalid"};

// The initial-pose fields as the user wrote them, for the messages.
const InitialPoseFields kParamFields{"~initial_pose_x", "~initial_pose_y", "~initial_pose_a",
                                     "~initial_cov_xx", "~initial_cov_yy", "~initial_cov_aa"};
const InitialPoseFields kMsgFields{"initialpose pose.pose.position.x", "initialpose pose.pose.position.y",
                                   "initialpose yaw",                  "initialpose pose.covariance[0]",
                                   "initialpose pose.covariance[7]",   "initialpose pose.covariance[35]"};
}  // namespace

class LocalizerNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    for (const char* c : kCauses) dropped_[c] = 0;

    pnh.param<std::string>("odom_frame_id", odom_frame_, "odom");
    pnh.param<std::string>("base_frame_id", base_frame_, "base_link");
    pnh.param<std::string>("global_frame_id", global_frame_, "map");
    odom_frame_ = stripSlash(odom_frame_);
    base_frame_ = stripSlash(base_frame_);
    global_frame_ = stripSlash(global_frame_);
    pnh.param("transform_tolerance", transform_tolerance_, 0.1);
    if (!fin(transform_tolerance_) || transform_tolerance_ < 0.0) {
      NODELET_ERROR("~transform_tolerance must be finite and >= 0 (got %g): using 0.1", transform_tolerance_);
      transform_tolerance_ = 0.1;
    }
    // Scans wait for their odometry (tf2 message filter style): at most ~scan_queue_size of
    // them, each at most ~scan_wait_max s of ROS time.
    int queue_size = 20;
    double wait_max = 1.0;
    pnh.param("scan_queue_size", queue_size, 20);
    pnh.param("scan_wait_max", wait_max, 1.0);
    if (queue_size < 1 || queue_size > 1000) {
      NODELET_ERROR("~scan_queue_size = %d must be in [1, 1000]: using 20", queue_size);
      queue_size = 20;
    }
    if (!fin(wait_max) || wait_max < 0.0 || wait_max > 60.0) {
      NODELET_ERROR("~scan_wait_max = %s s must be in [0, 60]: using 1.0", num(wait_max).c_str());
      wait_max = 1.0;
    }
    ScanQueue<sensor_msgs::LaserScanConstPtr>::Config qc;
    qc.capacity = static_cast<size_t>(queue_size);
    qc.max_wait = std::max(wait_max, transform_tolerance_);
    qc.jump_back = 1.0;
    queue_.setConfig(qc);
    pnh.param("tf_broadcast", tf_broadcast_, true);
    pnh.param("first_map_only", first_map_only_, false);
    pnh.param("publish_map", publish_map_, true);

    // Initial pose (amcl names); the covariance defaults are amcl's.
    have_initial_ = pnh.hasParam("initial_pose_x") || pnh.hasParam("initial_pose_y") || pnh.hasParam("initial_pose_a");
    pnh.param("initial_pose_x", init_.x, 0.0);
    pnh.param("initial_pose_y", init_.y, 0.0);
    pnh.param("initial_pose_a", init_.yaw, 0.0);
    pnh.param("initial_cov_xx", init_cov_[0], 0.5 * 0.5);
    pnh.param("initial_cov_yy", init_cov_[1], 0.5 * 0.5);
    pnh.param("initial_cov_aa", init_cov_[2], (M_PI / 12.0) * (M_PI / 12.0));
    // The position is checked against the map when it arrives; everything else now.
    if (have_initial_) {
      const std::string bad = Localizer::checkInitialPose(nullptr, init_.x, init_.y, init_.yaw, init_cov_[0],
                                                          init_cov_[1], init_cov_[2], kParamFields);
      if (!bad.empty()) {
        drop("initialpose_invalid", "ignoring the configured initial pose: " + bad +
                                        "; waiting for initialpose or global_localization");
        have_initial_ = false;
      }
    }

    localizer_ = std::make_unique<Localizer>();

    tf_buffer_ = std::make_unique<tf2_ros::Buffer>(ros::Duration(30.0));
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh, true);
    tf_broadcaster_ = std::make_unique<tf2_ros::TransformBroadcaster>();

    pose_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("amcl_pose", 5, true);
    cloud_pub_ = nh.advertise<geometry_msgs::PoseArray>("particlecloud", 2, true);
    status_pub_ = nh.advertise<LocalizerStatus>("localizer_status", 10);

    diag_.setHardwareID("composite_nav_localizer");
    diag_.add("localizer", this, &LocalizerNodelet::diagnose);
    // Wall-clock timer: a ROS timer (and the updater's own schedule) would stall for as long
    // as ROS time went back; after a jump the updater is re-armed on the new time line.
    diag_timer_ = nh.createSteadyTimer(ros::WallDuration(1.0), [this](const ros::SteadyTimerEvent&) {
      if (diag_rearm_.exchange(false))
        diag_.force_update();
      else
        diag_.update();
    });

    config_ = LocalizerConfig::__getDefault__();
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<LocalizerConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback([this](LocalizerConfig& c, uint32_t level) { onReconfigure(c, level); });

    std::string map_file;
    pnh.param<std::string>("map_file", map_file, "");
    if (!map_file.empty()) {
      try {
        const OccupancyGridData g = loadMapYaml(map_file);
        std::lock_guard<std::mutex> lock(mutex_);
        applyMap(g, "~map_file " + map_file);
        if (publish_map_) {
          map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
          map_pub_.publish(toMsg(g));
        }
      } catch (const std::exception& e) {
        NODELET_ERROR("cannot load ~map_file %s (%s): waiting for a map on %s", map_file.c_str(), e.what(),
                      nh.resolveName("map").c_str());
      }
    }
    if (!localizer_->hasMap()) map_sub_ = nh.subscribe("map", 1, &LocalizerNodelet::onMap, this);

    // Each initialpose is an operator's command, and rviz or a script may send several at once:
    // a queue of 2 lost the first of three sent back to back while the filter was busy.
    initialpose_sub_ = nh.subscribe("initialpose", 10, &LocalizerNodelet::onInitialPose, this);
    global_srv_ = nh.advertiseService("global_localization", &LocalizerNodelet::onGlobalLocalization, this);
    // Scans waiting for a late transform are retried here (the tf listener has its own thread).
    // The timer runs only while a scan waits (drainLocked starts and stops it): running at
    // 100 Hz all the time, it woke three threads (timer, callback manager, worker) four times
    // between two 25 Hz scans that had their transforms on arrival.
    queue_timer_ = nh.createSteadyTimer(
        ros::WallDuration(0.01),
        [this](const ros::SteadyTimerEvent&) {
          std::lock_guard<std::mutex> lock(mutex_);
          drainLocked();
        },
        false, false);
    scan_sub_ = nh.subscribe("scan", 10, &LocalizerNodelet::onScan, this);
    NODELET_INFO("localizer: frames %s -> %s -> %s, transform_tolerance %.3f s, %s", global_frame_.c_str(),
                 odom_frame_.c_str(), base_frame_.c_str(), transform_tolerance_,
                 have_initial_ ? "initial pose from ~initial_pose_*" : "waiting for initialpose / global_localization");
  }

  // ------------------------------------------------------------------ reconfigure
  void onReconfigure(LocalizerConfig& config, uint32_t /*level*/) {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      const LocalizerParams p = paramsFromConfig(config);
      const bool reinit = localizer_->setParams(p);  // validates; throws leaving the old params
      config_ = config;
      ++reconfigure_count_;
      if (reinit) NODELET_INFO("localizer reconfigure: particle set re-initialised at the current estimate");
    } catch (const std::exception& e) {
      // Rejected, not clamped: the previous parameters stay in force and are what the server reports.
      NODELET_ERROR("localizer reconfigure rejected, keeping previous parameters: %s", e.what());
      ++reconfigure_rejected_;
      config = config_;
    }
  }

  // ------------------------------------------------------------------ helpers
  // Message dropped and counted under `cause`; the error is throttled per distinct problem
  // (the cause and the text with its numbers masked: one line per problem and 5 s, whichever
  // call site, so a second bad field is reported while the first repeats). Caller may hold
  // mutex_ or not: the counters have their own lock.
  void drop(const std::string& cause, const std::string& what) {
    std::lock_guard<std::mutex> lock(count_mutex_);
    ++dropped_[cause];
    if (dueLocked("E " + cause + ": " + maskNumbers(what)))
      NODELET_ERROR("%s (%s, %lu so far)", what.c_str(), cause.c_str(), static_cast<unsigned long>(dropped_[cause]));
  }
  // A warning throttled the same way (events that are not drops: odometry jumps, not ready).
  void warn(const std::string& cause, const std::string& what) {
    std::lock_guard<std::mutex> lock(count_mutex_);
    if (dueLocked("W " + cause + ": " + maskNumbers(what))) NODELET_WARN("%s", what.c_str());
  }
  // Called with count_mutex_ held: true (and the time noted) when `key` may log again.
  bool dueLocked(const std::string& key) {
    const ros::WallTime now = ros::WallTime::now();
    auto it = last_log_.find(key);
    if (it != last_log_.end() && (now - it->second).toSec() < 5.0) return false;
    if (last_log_.size() > 1000) last_log_.clear();  // bounded, whatever the input
    last_log_[key] = now;
    return true;
  }
  // The text with every number that stands alone ("= 1e+300", "stamp 1003.2") replaced by '#';
  // digits inside a name or an index ("covariance[7]", "base_link2") are kept.
  static std::string maskNumbers(const std::string& s) {
    std::string out;
    out.reserve(s.size());
    for (size_t i = 0; i < s.size();) {
      const char prev = out.empty() ? ' ' : out.back();
      const bool starts = std::isdigit(static_cast<unsigned char>(s[i])) &&
                          !(std::isalnum(static_cast<unsigned char>(prev)) || prev == '_' || prev == '[');
      if (!starts) {
        out += s[i++];
        continue;
      }
      if (!out.empty() && (out.back() == '-' || out.back() == '+')) out.pop_back();
      while (i < s.size() && (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.' || s[i] == 'e' ||
                              ((s[i] == '+' || s[i] == '-') && (s[i - 1] == 'e'))))
        ++i;
      out += '#';
    }
    return out;
  }

  static nav_msgs::OccupancyGrid toMsg(const OccupancyGridData& g) {
    nav_msgs::OccupancyGrid m;
    m.header.stamp = ros::Time::now();
    m.info.map_load_time = m.header.stamp;
    m.info.resolution = static_cast<float>(g.resolution);
    m.info.width = static_cast<uint32_t>(g.width);
    m.info.height = static_cast<uint32_t>(g.height);
    m.info.origin.position.x = g.origin_x;
    m.info.origin.position.y = g.origin_y;
    m.info.origin.orientation = yawToQuat(g.origin_yaw);
    m.data = g.data;
    return m;
  }

  // Called with mutex_ held. Throws std::invalid_argument for a bad grid (filter untouched).
  void applyMap(const OccupancyGridData& g, const std::string& source) {
    // The same map again (a latched topic re-sent, map_server restarted): nothing changes,
    // neither the filter nor a pending initial pose.
    if (localizer_->hasMap() && identical(localizer_->map()->data(), g)) {
      ++maps_unchanged_;
      NODELET_INFO("localizer: map from %s is identical to the current one: kept, filter untouched", source.c_str());
      return;
    }
    const LocalizerEstimate before = localizer_->last();
    const bool was_init = localizer_->state() != LocalizerState::Uninitialized;
    localizer_->setMap(g);
    ++maps_applied_;
    laser_cache_.clear();
    NODELET_INFO("localizer: map from %s, %d x %d cells at %.3f m, origin (%.2f, %.2f, %.3f)", source.c_str(), g.width,
                 g.height, g.resolution, g.origin_x, g.origin_y, g.origin_yaw);
    // A new map leaves the filter Uninitialized. Restart at the last estimate (like amcl keeps
    // its pose); without one (no scan yet) at an initialpose received before the map, else as
    // the filter was last initialised (initialpose, ~initial_pose_* or global), else at the
    // configured initial pose, else wait.
    if (was_init && before.valid) {
      const double c[3] = {std::clamp(before.covariance(0, 0), 1e-4, Localizer::kMaxInitialVarXY),
                           std::clamp(before.covariance(1, 1), 1e-4, Localizer::kMaxInitialVarXY),
                           std::clamp(before.covariance(2, 2), 1e-4, Localizer::kMaxInitialVarYaw)};
      initGaussianLocked(before.pose, c, "the last estimate", InitialPoseFields{});
    } else if (have_pending_msg_) {
      initGaussianLocked(pending_, pending_cov_, "initialpose received before the map", kMsgFields);
    } else if (last_init_ == InitKind::Global) {
      initGlobalLocked();
    } else if (last_init_ == InitKind::Gaussian) {
      initGaussianLocked(last_init_pose_, last_init_cov_, "the last initial pose", last_init_fields_);
    } else if (have_initial_) {
      initGaussianLocked(init_, init_cov_, "~initial_pose_*", kParamFields);
    }
  }

  // Called with mutex_ held. Refuses (counted, filter untouched) what checkInitialPose refuses.
  bool initGaussianLocked(const Pose2& p, const double cov[3], const char* what, const InitialPoseFields& fields) {
    const std::string bad =
        Localizer::checkInitialPose(localizer_->map(), p.x, p.y, p.yaw, cov[0], cov[1], cov[2], fields);
    if (!bad.empty()) {
      drop("initialpose_invalid", std::string("initial pose from ") + what + " rejected: " + bad);
      return false;
    }
    try {
      localizer_->initGaussian(p.x, p.y, p.yaw, cov[0], cov[1], cov[2]);
    } catch (const std::exception& e) {
      drop("initialpose_invalid", std::string("initial pose from ") + what + " rejected by the filter: " + e.what());
      return false;
    }
    have_pending_msg_ = false;
    last_init_ = InitKind::Gaussian;
    last_init_pose_ = p;
    std::copy(cov, cov + 3, last_init_cov_);
    last_init_fields_ = fields;
    ++inits_;
    NODELET_INFO("localizer: initialised from %s at (%.3f, %.3f, %.3f) std (%.3f m, %.3f m, %.3f rad)", what, p.x,
                 p.y, p.yaw, std::sqrt(cov[0]), std::sqrt(cov[1]), std::sqrt(cov[2]));
    publishCloud(ros::Time::now());
    return true;
  }

  // Called with mutex_ held.
  bool initGlobalLocked() {
    try {
      localizer_->initGlobal();
    } catch (const std::exception& e) {
      NODELET_ERROR("global_localization failed: %s", e.what());
      return false;
    }
    have_pending_msg_ = false;
    last_init_ = InitKind::Global;
    ++inits_;
    NODELET_INFO("localizer: global localization, %d particles over the free space",
                 static_cast<int>(localizer_->particles().size()));
    publishCloud(ros::Time::now());
    return true;
  }

  // ------------------------------------------------------------------ map
  void onMap(const nav_msgs::OccupancyGridConstPtr& msg) {
    if (first_map_only_ && maps_applied_ > 0) return;
    OccupancyGridData g;
    std::string problem;
    double r = 0, p = 0, yaw = 0;
    if (msg->info.width == 0 || msg->info.height == 0)
      problem = "zero size (" + std::to_string(msg->info.width) + " x " + std::to_string(msg->info.height) + ")";
    else if (msg->info.width > 200000 || msg->info.height > 200000 ||
             static_cast<uint64_t>(msg->info.width) * msg->info.height > 400000000ull)
      problem = "too large (" + std::to_string(msg->info.width) + " x " + std::to_string(msg->info.height) + ")";
    else if (!fin(msg->info.resolution) || msg->info.resolution <= 0.0f)
      problem = "resolution must be finite and > 0 (got " + std::to_string(msg->info.resolution) + ")";
    else if (msg->data.size() != static_cast<size_t>(msg->info.width) * msg->info.height)
      problem = "data has " + std::to_string(msg->data.size()) + " cells, width x height = " +
                std::to_string(static_cast<uint64_t>(msg->info.width) * msg->info.height);
    else if (!fin(msg->info.origin.position.x) || !fin(msg->info.origin.position.y) ||
             !quatToRpy(msg->info.origin.orientation, &r, &p, &yaw))
      problem = "origin not finite";
    else if (std::abs(r) > 1e-3 || std::abs(p) > 1e-3)
      problem = "origin is not planar (roll/pitch non-zero)";
    else if (!msg->header.frame_id.empty() && stripSlash(msg->header.frame_id) != global_frame_)
      problem = "frame_id " + msg->header.frame_id + " is not ~global_frame_id " + global_frame_;
    if (problem.empty()) {
      g.width = static_cast<int>(msg->info.width);
      g.height = static_cast<int>(msg->info.height);
      g.resolution = msg->info.resolution;
      g.origin_x = msg->info.origin.position.x;
      g.origin_y = msg->info.origin.position.y;
      g.origin_yaw = yaw;
      g.data = msg->data;
      std::lock_guard<std::mutex> lock(mutex_);
      try {
        applyMap(g, "topic " + map_sub_.getTopic());
        return;
      } catch (const std::exception& e) {
        problem = e.what();
      }
    }
    drop("map_invalid", "dropping map: " + problem + " (filter keeps its current map)");
  }

  // ------------------------------------------------------------------ initial pose / service
  void onInitialPose(const geometry_msgs::PoseWithCovarianceStampedConstPtr& msg) {
    const auto& pp = msg->pose.pose;
    const auto& c = msg->pose.covariance;
    double r = 0, p = 0, yaw = 0;
    std::string problem;
    const std::string frame = stripSlash(msg->header.frame_id);
    if (!frame.empty() && frame != global_frame_)
      problem = "frame_id " + msg->header.frame_id + " is not ~global_frame_id " + global_frame_;
    else if (!fin(pp.position.x) || !fin(pp.position.y))
      problem = "position not finite";
    else if (!quatToRpy(pp.orientation, &r, &p, &yaw))
      problem = "orientation not finite or zero quaternion";
    std::lock_guard<std::mutex> lock(mutex_);
    // Bounds (finite; within the map plus a margin once there is one; variances in (0, 100] m^2
    // and (0, (2 pi)^2] rad^2): a covariance of 1e300 would scatter the particles to 1e150 m.
    if (problem.empty())
      problem = Localizer::checkInitialPose(localizer_->map(), pp.position.x, pp.position.y, yaw, c[0], c[7], c[35],
                                            kMsgFields);
    if (!problem.empty()) {
      drop("initialpose_invalid", "dropping initialpose: " + problem + " (filter untouched)");
      return;
    }
    const Pose2 pose{pp.position.x, pp.position.y, yaw};
    const double cov[3] = {c[0], c[7], c[35]};
    if (!localizer_->hasMap()) {
      pending_ = pose;
      std::copy(cov, cov + 3, pending_cov_);
      have_pending_msg_ = true;
      NODELET_WARN("initialpose received before a map: applied when the map arrives");
      return;
    }
    initGaussianLocked(pose, cov, "initialpose", kMsgFields);
  }

  bool onGlobalLocalization(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!localizer_->hasMap()) {
      NODELET_ERROR("global_localization: no map yet");
      return false;
    }
    return initGlobalLocked();
  }

  // ------------------------------------------------------------------ scans
  // Laser pose in base_link, cached per frame (the mounting is static). Called with mutex_
  // held, once the transform is known to be there (no waiting).
  bool laserPose(const std::string& frame, Pose2* out, std::string* err) {
    auto it = laser_cache_.find(frame);
    if (it != laser_cache_.end()) {
      *out = it->second;
      return true;
    }
    geometry_msgs::TransformStamped t;
    try {
      t = tf_buffer_->lookupTransform(base_frame_, frame, ros::Time(0));
    } catch (const tf2::TransformException& e) {
      *err = "no tf " + base_frame_ + " -> " + frame + ": " + e.what();
      return false;
    }
    double roll = 0, pitch = 0;
    bool ok = false;
    const Pose2 p = pose2FromTransform(t, &roll, &pitch, &ok);
    if (!ok) {
      *err = "tf " + base_frame_ + " -> " + frame + " is not finite (x = " + num(t.transform.translation.x) +
             ", y = " + num(t.transform.translation.y) + ")";
      return false;
    }
    if (std::abs(roll) > 0.1 || std::abs(pitch) > 0.1) {
      // An upside-down or tilted scanner would need the beams mirrored / projected: not supported.
      char b[200];
      std::snprintf(b, sizeof b, "laser frame %s is not level in %s (roll %.3f, pitch %.3f rad): not supported",
                    frame.c_str(), base_frame_.c_str(), roll, pitch);
      *err = b;
      return false;
    }
    laser_cache_[frame] = p;
    *out = p;
    return true;
  }

  static ScanInput scanInput(const sensor_msgs::LaserScan& msg) {
    ScanInput in;
    in.ranges = msg.ranges.empty() ? nullptr : msg.ranges.data();
    in.n = msg.ranges.size();
    in.angle_min = msg.angle_min;
    in.angle_max = msg.angle_max;
    in.angle_increment = msg.angle_increment;
    in.range_min = msg.range_min;
    in.range_max = msg.range_max;
    in.stamp = msg.header.stamp.toSec();
    return in;
  }

  void onScan(const sensor_msgs::LaserScanConstPtr& msg) {
    {
      std::lock_guard<std::mutex> lock(count_mutex_);
      ++scans_received_;
    }
    const ScanInput in = scanInput(*msg);
    std::string bad = Localizer::checkScan(in);
    const std::string frame = stripSlash(msg->header.frame_id);
    if (bad.empty() && frame.empty()) bad = "empty frame_id";
    // A scan is taken in a sensor frame: base_link -> map would go through the map -> odom
    // this node publishes (the scan would correct the filter with its own estimate).
    if (bad.empty() && (frame == global_frame_ || frame == odom_frame_))
      bad = "frame_id '" + msg->header.frame_id + "' is the " +
            (frame == global_frame_ ? "global frame (~global_frame_id)" : "odometry frame (~odom_frame_id)") +
            ": a scan must be in a sensor frame";
    if (bad.empty() && msg->header.stamp.isZero()) bad = "zero stamp";
    if (!bad.empty()) {
      drop("scan_invalid", "dropping scan: " + bad);
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = ros::Time::now().toSec();
    const double stamp = msg->header.stamp.toSec();
    const double newest = queue_.newestStamp();
    std::vector<sensor_msgs::LaserScanConstPtr> evicted, flushed;
    const auto pushed = queue_.push(stamp, now, msg, &evicted, &flushed);
    if (pushed == ScanQueue<sensor_msgs::LaserScanConstPtr>::Pushed::OutOfOrder) {
      drop("scan_out_of_order",
           "dropping scan: stamp " + num(stamp) + " is not newer than the last one " + num(newest));
    } else if (pushed == ScanQueue<sensor_msgs::LaserScanConstPtr>::Pushed::ClockJumpBack) {
      onClockJumpLocked(stamp, newest, now);
      for (size_t k = 0; k < flushed.size(); ++k)
        drop("clock_jump", "dropping scan of the old time line after a clock jump back");
    }
    for (const auto& m : evicted)
      drop("scan_queue_full", "dropping scan " + num(m->header.stamp.toSec()) + ": " +
                                  std::to_string(queue_.config().capacity) +
                                  " newer scans are waiting for odometry (~scan_queue_size)");
    last_now_ = now;
    drainLocked();
  }

  // Called with mutex_ held. ROS time went back (a bag loop, a simulator restart): forget the
  // old time line with one warning; the filter and its pose are kept, the odometry decides
  // (continuous: tracking goes on; a jump: the core handles it as one). The tf buffer: under
  // use_sim_time the tf2 listener clears it itself when /clock goes back, before it inserts
  // the first transform of the new line (clearing it here too could drop that one); with wall
  // time the stamps went back on their own, so it is cleared here.
  void onClockJumpLocked(double stamp, double newest, double now) {
    ++clock_jumps_;
    diag_rearm_ = true;
    const bool sim = ros::Time::isSimTime();
    if (!sim) tf_buffer_->clear();
    old_tf_line_ = true;
    localizer_->resetClock();
    warn("clock_jump", "localizer: ROS time jumped back (scan stamp " + num(stamp) + " after " + num(newest) +
                           ", now " + num(now) + " after " + num(last_now_) + "): " +
                           (sim ? "the tf listener clears its buffer" : "tf buffer cleared") +
                           ", time line restarted, filter kept (" + std::to_string(clock_jumps_) +
                           " clock jumps so far)");
  }

  // Called with mutex_ held: true when the filter would use a scan now (else it is reported
  // not ready at once, without waiting for tf).
  bool filterReadyLocked() const {
    return localizer_->hasMap() && localizer_->state() != LocalizerState::Uninitialized;
  }

  // Called with mutex_ held. Processes the waiting scans whose transforms are there, oldest
  // first; expires those that waited longer than the limit.
  void drainLocked() {
    const double now = ros::Time::now().toSec();
    auto ready = [&](double stamp, const sensor_msgs::LaserScanConstPtr& m) {
      if (!filterReadyLocked()) return true;
      const std::string frame = stripSlash(m->header.frame_id);
      if (!laser_cache_.count(frame) && !tf_buffer_->canTransform(base_frame_, frame, ros::Time(0))) return false;
      if (old_tf_line_ && !oldTfLineGoneLocked(stamp)) return false;
      return tf_buffer_->canTransform(odom_frame_, base_frame_, m->header.stamp);
    };
    auto expire = [&](const sensor_msgs::LaserScanConstPtr& m) {
      const std::string frame = stripSlash(m->header.frame_id);
      std::string err;
      const double waited = queue_.config().max_wait;
      if (!laser_cache_.count(frame) && !tf_buffer_->canTransform(base_frame_, frame, ros::Time(0), &err)) {
        drop("tf_laser", "dropping scan: no tf " + base_frame_ + " -> " + frame + " within " + num(waited) +
                             " s (~scan_wait_max): " + err);
        return;
      }
      if (old_tf_line_) {
        drop("tf_odom", "dropping scan: after the clock jump back, no tf " + odom_frame_ + " -> " + base_frame_ +
                            " of the new time line within " + num(waited) + " s (~scan_wait_max)");
        return;
      }
      tf_buffer_->canTransform(odom_frame_, base_frame_, m->header.stamp, &err);
      drop("tf_odom", "dropping scan: no tf " + odom_frame_ + " -> " + base_frame_ + " at the scan stamp " +
                          num(m->header.stamp.toSec()) + " within " + num(waited) + " s (~scan_wait_max): " + err);
    };
    auto take = [&](const sensor_msgs::LaserScanConstPtr& m) { processScanLocked(m); };
    queue_.drain(now, ready, take, expire);
    if (queue_.empty())
      queue_timer_.stop();
    else
      queue_timer_.start();
  }

  // Called with mutex_ held, after a clock jump back. Under use_sim_time the tf listener
  // clears its buffer only when the next transform arrives after the jump: until then the
  // buffer still holds the old time line, which covers the new line's first stamps too, and
  // a scan of the new line would be composed with the odometry of the old one at the same
  // stamp (a rostest saw a Tracking pose 1.9 m off, the distance driven in the 5 s the clock
  // went back). The old line is gone once the newest odometry transform is no longer
  // beyond this scan by more than a jump.
  bool oldTfLineGoneLocked(double stamp) {
    try {
      const double newest = tf_buffer_->lookupTransform(odom_frame_, base_frame_, ros::Time(0)).header.stamp.toSec();
      if (newest > stamp + queue_.config().jump_back) return false;
    } catch (const tf2::TransformException&) {
      return false;  // cleared and nothing of the new line yet
    }
    old_tf_line_ = false;
    return true;
  }

  // Called with mutex_ held, with the transforms available.
  void processScanLocked(const sensor_msgs::LaserScanConstPtr& msg) {
    const ros::Time stamp = msg->header.stamp;
    // Not ready: the scan is fine but there is nothing to estimate yet; localizer_status
    // says so (valid = false) so the fusion sees the laser as unusable at scan rate.
    std::string not_ready;
    if (!localizer_->hasMap())
      not_ready = "no map";
    else if (localizer_->state() == LocalizerState::Uninitialized)
      not_ready = "not initialised: waiting for initialpose or global_localization";
    if (!not_ready.empty()) {
      ++not_ready_;
      warn("not_ready", "localizer: " + not_ready);
      publishInvalid(stamp, not_ready);
      return;
    }
    Pose2 laser;
    std::string err;
    if (!laserPose(stripSlash(msg->header.frame_id), &laser, &err)) {
      drop("tf_laser", "dropping scan: " + err);
      return;
    }
    geometry_msgs::TransformStamped t;
    try {
      t = tf_buffer_->lookupTransform(odom_frame_, base_frame_, stamp);
    } catch (const tf2::TransformException& e) {
      drop("tf_odom", "dropping scan: no tf " + odom_frame_ + " -> " + base_frame_ + " at the scan stamp " +
                          num(stamp.toSec()) + ": " + e.what());
      return;
    }
    double roll = 0, pitch = 0;
    bool ok = false;
    const Pose2 odom = pose2FromTransform(t, &roll, &pitch, &ok);
    if (!ok) {
      drop("tf_odom", "dropping scan: tf " + odom_frame_ + " -> " + base_frame_ + " is not finite (x = " +
                          num(t.transform.translation.x) + ", y = " + num(t.transform.translation.y) + ")");
      return;
    }

    const ScanInput in = scanInput(*msg);
    const ros::WallTime w0 = ros::WallTime::now();
    const LocalizerEstimate e = localizer_->update(odom, in, laser);
    const double ms = (ros::WallTime::now() - w0).toSec() * 1e3;
    if (!e.valid) {
      // The core refused it (absurd odometry, no valid return among the selected beams, a
      // failed step); the filter is as it was. Say so at scan rate, as while not ready.
      drop("scan_rejected_core", "dropping scan: " + e.reason);
      publishInvalid(stamp, e.reason);
      return;
    }
    if (e.odom_jump) {
      ++odom_jumps_;
      warn("odom_jump", "localizer: " + e.reason);
    }
    ++accepted_;
    if (e.filter_updated) {
      ++filter_updates_;
      last_update_ms_ = ms;
      max_update_ms_ = std::max(max_update_ms_, ms);
    }
    last_ = e;
    publish(e, stamp);
  }

  // Called with mutex_ held.
  void publishInvalid(const ros::Time& stamp, const std::string& reason) {
    LocalizerStatus y;
    y.header.stamp = stamp;
    y.header.frame_id = global_frame_;
    y.valid = false;
    y.reason = reason;
    y.state = static_cast<uint8_t>(localizer_->state());
    y.ellipse_major = y.ellipse_minor = y.ellipse_angle = y.match_score = NAN;
    status_pub_.publish(y);
  }

  // Called with mutex_ held.
  void publish(const LocalizerEstimate& e, const ros::Time& stamp) {
    auto y = boost::make_shared<LocalizerStatus>();
    y->header.stamp = stamp;
    y->header.frame_id = global_frame_;
    ros_conv::toMsg(e, y.get());
    // The core never returns a valid non-finite estimate; nothing non-finite leaves this node.
    const std::string nf = ros_conv::checkStatus(*y);
    if (!nf.empty() || !fin(e.map_to_odom.x) || !fin(e.map_to_odom.y) || !fin(e.map_to_odom.yaw)) {
      drop("scan_rejected_core",
           "not publishing the estimate: " + (nf.empty() ? std::string("map -> odom not finite") : nf));
      return;
    }
    // map -> odom, future-dated by transform_tolerance like amcl; republished on every accepted scan.
    if (tf_broadcast_) {
      geometry_msgs::TransformStamped tr;
      tr.header.stamp = stamp + ros::Duration(transform_tolerance_);
      tr.header.frame_id = global_frame_;
      tr.child_frame_id = odom_frame_;
      tr.transform.translation.x = e.map_to_odom.x;
      tr.transform.translation.y = e.map_to_odom.y;
      tr.transform.rotation = yawToQuat(e.map_to_odom.yaw);
      tf_broadcaster_->sendTransform(tr);
    }

    auto pose = boost::make_shared<geometry_msgs::PoseWithCovarianceStamped>();
    pose->header.stamp = stamp;
    pose->header.frame_id = global_frame_;
    pose->pose.pose.position.x = e.pose.x;
    pose->pose.pose.position.y = e.pose.y;
    pose->pose.pose.orientation = yawToQuat(e.pose.yaw);
    const int idx[3] = {0, 1, 5};  // x, y, yaw in the 6x6 (x y z roll pitch yaw)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) pose->pose.covariance[idx[i] * 6 + idx[j]] = e.covariance(i, j);
    pose_pub_.publish(pose);
    status_pub_.publish(y);

    if (e.filter_updated) publishCloud(stamp);
  }

  // Called with mutex_ held.
  void publishCloud(const ros::Time& stamp) {
    if (cloud_pub_.getNumSubscribers() == 0) return;
    auto a = boost::make_shared<geometry_msgs::PoseArray>();
    a->header.stamp = stamp;
    a->header.frame_id = global_frame_;
    for (const Pose2& p : localizer_->particles()) {
      geometry_msgs::Pose q;
      q.position.x = p.x;
      q.position.y = p.y;
      q.orientation = yawToQuat(p.yaw);
      a->poses.push_back(q);
    }
    cloud_pub_.publish(a);
  }

  // ------------------------------------------------------------------ diagnostics
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::lock_guard<std::mutex> lock(mutex_);
    const LocalizerState s = localizer_->state();
    using DS = diagnostic_msgs::DiagnosticStatus;
    if (!localizer_->hasMap())
      stat.summary(DS::ERROR, "no map");
    else if (s == LocalizerState::Uninitialized)
      stat.summary(DS::WARN, "waiting for initialpose or global_localization");
    else if (accepted_ == 0)
      stat.summary(DS::WARN, std::string(toString(s)) + ", no scan accepted yet");
    else if (s == LocalizerState::Tracking)
      stat.summary(DS::OK, "tracking");
    else
      stat.summary(DS::WARN, toString(s));
    stat.add("state", toString(s));
    stat.add("particles", static_cast<int>(last_.valid ? last_.particles : 0));
    stat.add("match score", last_.valid ? last_.match_score : 0.0);
    stat.add("ellipse major (m)", last_.valid ? last_.ellipse_major : 0.0);
    stat.add("last update reason", last_.reason);
    stat.add("filter update ms (last)", last_update_ms_);
    stat.add("filter update ms (max)", max_update_ms_);
    stat.add("filter updates", filter_updates_);
    stat.add("scans accepted", accepted_);
    stat.add("scans while not ready", not_ready_);
    stat.add("initialisations", inits_);
    stat.add("maps applied", maps_applied_);
    stat.add("maps unchanged (identical, kept)", maps_unchanged_);
    stat.add("odometry jumps", odom_jumps_);
    stat.add("clock jumps back", clock_jumps_);
    stat.add("scans waiting for tf", static_cast<uint64_t>(queue_.size()));
    stat.add("reconfigures applied", reconfigure_count_);
    stat.add("reconfigures rejected", reconfigure_rejected_);
    std::lock_guard<std::mutex> lock2(count_mutex_);
    stat.add("scans received", scans_received_);
    uint64_t total = 0;
    for (const auto& kv : dropped_) {
      stat.add("dropped " + kv.first, kv.second);
      total += kv.second;
    }
    stat.add("dropped total", total);
  }

  // State (mutex_ guards the localizer and everything below except the counters of count_mutex_).
  std::mutex mutex_;
  std::mutex count_mutex_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<Localizer> localizer_;
  LocalizerConfig config_;  // last accepted
  LocalizerEstimate last_;
  std::map<std::string, Pose2> laser_cache_;
  ScanQueue<sensor_msgs::LaserScanConstPtr> queue_;  // scans waiting for their odometry
  double last_now_ = 0.0;                             // ROS time at the last scan (for the warning)
  std::string odom_frame_, base_frame_, global_frame_;
  double transform_tolerance_ = 0.1;
  // A clock jump back was seen and the tf buffer may still hold the old time line.
  bool old_tf_line_ = false;
  bool tf_broadcast_ = true, first_map_only_ = false, publish_map_ = true;
  // ~initial_pose_* (have_initial_), an initialpose received before the map (have_pending_msg_),
  // and how the filter was last initialised (re-applied when a new map arrives before a scan).
  bool have_initial_ = false, have_pending_msg_ = false;
  Pose2 init_, pending_;
  double init_cov_[3] = {0.25, 0.25, 0.0685}, pending_cov_[3] = {0.25, 0.25, 0.0685};
  enum class InitKind { None, Gaussian, Global } last_init_ = InitKind::None;
  Pose2 last_init_pose_;
  double last_init_cov_[3] = {0.25, 0.25, 0.0685};
  InitialPoseFields last_init_fields_;
  uint64_t accepted_ = 0, filter_updates_ = 0, not_ready_ = 0, inits_ = 0, maps_applied_ = 0, maps_unchanged_ = 0;
  uint64_t odom_jumps_ = 0, clock_jumps_ = 0;
  uint64_t reconfigure_count_ = 0, reconfigure_rejected_ = 0, scans_received_ = 0;
  double last_update_ms_ = 0.0, max_update_ms_ = 0.0;
  std::map<std::string, uint64_t> dropped_;
  std::map<std::string, ros::WallTime> last_log_;

  // ROS (the listener is destroyed before the buffer: declared after it).
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;
  ros::Publisher pose_pub_, cloud_pub_, status_pub_, map_pub_;
  ros::Subscriber scan_sub_, map_sub_, initialpose_sub_;
  ros::ServiceServer global_srv_;
  diagnostic_updater::Updater diag_;
  ros::SteadyTimer diag_timer_, queue_timer_;
  std::atomic<bool> diag_rearm_{false};  // set at a clock jump back
  std::unique_ptr<dynamic_reconfigure::Server<LocalizerConfig>> reconfigure_;
};

}  // namespace composite_nav

PLUGINLIB_EXPORT_CLASS(composite_nav::LocalizerNodelet, nodelet::Nodelet)
