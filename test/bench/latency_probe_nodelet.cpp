// LatencyProbe: the latency benchmark's sensor source and sink as a nodelet, so that it
// runs in the same manager as the vision and fusion nodelets (test/bench/bench_latency.py
// --source nodelet). Images, camera_info, localizer_status and odom are published as shared
// pointers (no serialisation, no TCP: what a camera or localizer nodelet in the same
// manager would do), aisle_observation and cmd_vel are received the same way. This
// measures the "sensor message -> cmd_vel through the nodelets in one manager"
// without the Python harness's 921 KB serialisation and two loopback hops.
//
// Params (private): duration (s, 20), warmup (s, 3), laser (bool, true: 50 Hz localizer_status),
// odom (bool, true: 50 Hz), out (CSV path, required). Every input is stamped with the wall
// clock right before publishing. After warmup + duration it writes `out`:
//   meta,<cpu s at start>,<cpu s at end>,<wall start>,<wall end>   (this process's utime+stime)
//   img,<stamp>  / las,<stamp>           inputs published in the measured window
//   obs,<stamp>,<rx>                     aisle_observation: its header stamp (= the image's), receipt
//   cmd,<rx>                             cmd_vel receipt
// and publishes nothing more.
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <sys/times.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include "composite_nav/AisleObservation.h"
#include "composite_nav/LocalizerStatus.h"
#include "composite_nav/synthetic_aisle.h"

namespace composite_nav {

class LatencyProbe : public nodelet::Nodelet {
 public:
  ~LatencyProbe() override {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  static double cpuSeconds() {
    struct tms t;
    times(&t);
    return double(t.tms_utime + t.tms_stime) / double(sysconf(_SC_CLK_TCK));
  }

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param("duration", duration_, 20.0);
    pnh.param("warmup", warmup_, 3.0);
    pnh.param("laser", laser_, true);
    pnh.param("odom", odom_, true);
    if (!pnh.getParam("out", out_) || out_.empty()) {
      NODELET_FATAL("LatencyProbe: ~out (CSV path) is required");
      return;
    }
    // The same 30 frames as the Python source: known aisle, slight wobble.
    CameraModel cam;
    for (int i = 0; i < 30; ++i) {
      SyntheticAisle s;
      s.width = 1.2;
      s.robot_y = 0.2 + 0.05 * std::sin(i / 5.0);
      s.robot_yaw = 3.0 * M_PI / 180.0 * std::sin(i / 3.0);
      s.seed = unsigned(i + 1);
      frames_.push_back(renderSyntheticAisle(cam, s));
    }
    info_.height = cam.height;
    info_.width = cam.width;
    info_.distortion_model = "plumb_bob";
    info_.D.assign(5, 0.0);
    info_.K = {cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1};
    info_.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    info_.P = {cam.fx, 0, cam.cx, 0, 0, cam.fy, cam.cy, 0, 0, 0, 1, 0};
    pub_img_ = nh.advertise<sensor_msgs::Image>("image", 2);
    pub_info_ = nh.advertise<sensor_msgs::CameraInfo>("camera_info", 2);
    pub_las_ = nh.advertise<LocalizerStatus>("localizer_status", 5);
    pub_odom_ = nh.advertise<nav_msgs::Odometry>("odom", 5);
    sub_obs_ = nh.subscribe("aisle_observation", 50, &LatencyProbe::onObs, this);
    sub_cmd_ = nh.subscribe("cmd_vel", 50, &LatencyProbe::onCmd, this);
    thread_ = std::thread([this] { run(); });
  }

  void onObs(const AisleObservationConstPtr& m) {
    const double rx = ros::WallTime::now().toSec();
    std::lock_guard<std::mutex> lock(mutex_);
    if (measuring_) obs_.emplace_back(m->header.stamp.toSec(), rx);
  }

  void onCmd(const geometry_msgs::TwistConstPtr&) {
    const double rx = ros::WallTime::now().toSec();
    std::lock_guard<std::mutex> lock(mutex_);
    if (measuring_) cmd_.push_back(rx);
  }

  void sleepUntil(double t) {
    const double dt = t - ros::WallTime::now().toSec();
    if (dt > 0) ros::WallDuration(dt).sleep();
  }

  void run() {
    // Wait (at most 30 s) for the vision nodelet to subscribe, then 1 s for the rest.
    const double w0 = ros::WallTime::now().toSec();
    while (!stop_ && pub_img_.getNumSubscribers() == 0 && ros::WallTime::now().toSec() - w0 < 30)
      ros::WallDuration(0.05).sleep();
    ros::WallDuration(1.0).sleep();
    const double t0 = ros::WallTime::now().toSec() + 0.1;
    const double t_meas = t0 + warmup_, t_end = t_meas + duration_;
    long k_img = 0, k_las = 0, k_odom = 0;
    double cpu0 = 0, wall0 = 0;
    while (!stop_ && ros::ok()) {
      const double t_img = t0 + k_img / 30.0;
      const double t_las = laser_ ? t0 + 0.005 + k_las / 50.0 : 1e18;
      const double t_odom = odom_ ? t0 + 0.012 + k_odom / 50.0 : 1e18;
      const double next = std::min(t_img, std::min(t_las, t_odom));
      sleepUntil(next);
      const double now = ros::WallTime::now().toSec();
      if (!measuring_ && now >= t_meas) {
        std::lock_guard<std::mutex> lock(mutex_);
        measuring_ = true;
        cpu0 = cpuSeconds();
        wall0 = now;
      }
      if (now >= t_end) break;
      if (next == t_img) {
        const cv::Mat& f = frames_[k_img % frames_.size()];
        sensor_msgs::ImagePtr im(new sensor_msgs::Image);
        im->header.frame_id = "camera_color_optical_frame";
        im->height = f.rows;
        im->width = f.cols;
        im->encoding = "bgr8";
        im->step = f.cols * 3;
        im->data.assign(f.data, f.data + f.rows * f.cols * 3);
        sensor_msgs::CameraInfoPtr ci(new sensor_msgs::CameraInfo(info_));
        ci->header.frame_id = im->header.frame_id;
        ci->header.stamp = ros::Time(ros::WallTime::now().toSec());
        pub_info_.publish(ci);
        im->header.stamp = ros::Time(ros::WallTime::now().toSec());
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (measuring_) img_.push_back(im->header.stamp.toSec());
        }
        pub_img_.publish(im);
        ++k_img;
      } else if (next == t_las) {
        LocalizerStatusPtr m(new LocalizerStatus);
        m->header.frame_id = "map";
        m->valid = true;
        m->pose.x = 1.0 + 0.4 * k_las / 50.0;
        m->pose.y = 0.2;
        m->covariance[0] = m->covariance[4] = 0.033 * 0.033;  // improved laser reliability ~0.9
        m->covariance[8] = 0.01;
        m->match_score = 0.9;
        m->header.stamp = ros::Time(ros::WallTime::now().toSec());
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (measuring_) las_.push_back(m->header.stamp.toSec());
        }
        pub_las_.publish(m);
        ++k_las;
      } else {
        nav_msgs::OdometryPtr o(new nav_msgs::Odometry);
        o->header.stamp = ros::Time(ros::WallTime::now().toSec());
        o->header.frame_id = "odom";
        o->pose.pose.orientation.w = 1.0;
        o->twist.twist.linear.x = 0.4;
        pub_odom_.publish(o);
        ++k_odom;
      }
    }
    const double cpu1 = cpuSeconds(), wall1 = ros::WallTime::now().toSec();
    ros::WallDuration(0.5).sleep();  // let the last outputs arrive
    std::lock_guard<std::mutex> lock(mutex_);
    measuring_ = false;
    std::ofstream f(out_ + ".tmp");
    f.precision(17);
    f << "meta," << cpu0 << "," << cpu1 << "," << wall0 << "," << wall1 << "\n";
    for (double s : img_) f << "img," << s << "\n";
    for (double s : las_) f << "las," << s << "\n";
    for (const auto& o : obs_) f << "obs," << o.first << "," << o.second << "\n";
    for (double r : cmd_) f << "cmd," << r << "\n";
    f.close();
    std::rename((out_ + ".tmp").c_str(), out_.c_str());  // the harness waits for the final name
    NODELET_INFO("LatencyProbe: wrote %s (%zu images, %zu observations, %zu cmd_vel)", out_.c_str(), img_.size(),
                 obs_.size(), cmd_.size());
  }

  double duration_ = 20, warmup_ = 3;
  bool laser_ = true, odom_ = true;
  std::string out_;
  std::vector<cv::Mat> frames_;
  sensor_msgs::CameraInfo info_;
  ros::Publisher pub_img_, pub_info_, pub_las_, pub_odom_;
  ros::Subscriber sub_obs_, sub_cmd_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  bool measuring_ = false;
  std::vector<double> img_, las_, cmd_;
  std::vector<std::pair<double, double>> obs_;
};

}  // namespace composite_nav

PLUGINLIB_EXPORT_CLASS(composite_nav::LatencyProbe, nodelet::Nodelet)
