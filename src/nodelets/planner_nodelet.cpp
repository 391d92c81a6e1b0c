// sterling/PlannerNodelet: goal + odometry + terrain costmap (+ laser scan) -> cmd_vel, with the
// core's graph_navigation-style arc planner and 1D time-optimal controller.
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/String.h>
#include <tf2/utils.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <memory>
#include <utility>
#include <mutex>

#include "sterling/PlannerConfig.h"
#include "sterling/core/arc_planner.hpp"
#include "sterling/core/terrain_history.hpp"
#include "sterling/ros/params.hpp"

namespace sterling {

// The planner parameters dynamic_reconfigure changes (cfg/Planner.cfg), one list for both directions.
using ConfigField = double PlannerConfig::*;
using ParamField = double core::ArcPlannerParams::*;
constexpr std::pair<ConfigField, ParamField> kReconfigurable[] = {
    {&PlannerConfig::alpha, &core::ArcPlannerParams::alpha},
    {&PlannerConfig::gamma, &core::ArcPlannerParams::gamma},
    {&PlannerConfig::distance_weight, &core::ArcPlannerParams::distance_weight},
    {&PlannerConfig::free_path_weight, &core::ArcPlannerParams::free_path_weight},
    {&PlannerConfig::clearance_weight, &core::ArcPlannerParams::clearance_weight},
    {&PlannerConfig::terrain_weight, &core::ArcPlannerParams::terrain_weight},
    {&PlannerConfig::max_speed, &core::ArcPlannerParams::max_speed},
    {&PlannerConfig::max_accel, &core::ArcPlannerParams::max_accel},
    {&PlannerConfig::max_decel, &core::ArcPlannerParams::max_decel},
};

class PlannerNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    nh_ = getNodeHandle();
    pnh_ = getPrivateNodeHandle();
    core::ArcPlannerParams p;
    try {
      using ros_glue::paramInRange;
      p.num_arcs = paramInRange(pnh_, "planner/num_arcs", p.num_arcs, 1, 1001);
      p.max_curvature = paramInRange(pnh_, "planner/max_curvature", p.max_curvature, 0.0, 20.0);
      p.max_free_path_length = paramInRange(pnh_, "planner/max_free_path_length", p.max_free_path_length, 0.1, 50.0);
      p.robot_length = paramInRange(pnh_, "planner/robot_length", p.robot_length, 0.05, 10.0);
      p.robot_width = paramInRange(pnh_, "planner/robot_width", p.robot_width, 0.05, 10.0);
      p.obstacle_margin = paramInRange(pnh_, "planner/obstacle_margin", p.obstacle_margin, 0.0, 2.0);
      p.alpha = paramInRange(pnh_, "planner/alpha", p.alpha, 0.0, 1.0);
      p.gamma = paramInRange(pnh_, "planner/gamma", p.gamma, 0.01, 1.0);
      p.terrain_weight = paramInRange(pnh_, "planner/terrain_weight", p.terrain_weight, 0.0, 1000.0);
      p.terrain_samples = paramInRange(pnh_, "planner/terrain_samples", p.terrain_samples, 1, 1000);
      p.unseen_cost = paramInRange(pnh_, "planner/unseen_cost", p.unseen_cost, 0.0, 10.0);
      p.max_speed = paramInRange(pnh_, "planner/max_speed", p.max_speed, 0.01, 5.0);
      p.max_accel = paramInRange(pnh_, "planner/max_accel", p.max_accel, 0.01, 10.0);
      p.max_decel = paramInRange(pnh_, "planner/max_decel", p.max_decel, 0.01, 10.0);
      p.dt = paramInRange(pnh_, "planner/dt", p.dt, 0.005, 1.0);
      p.latency = paramInRange(pnh_, "planner/latency", p.latency, 0.0, 2.0);
      goal_tolerance_ = paramInRange(pnh_, "planner/goal_tolerance", 0.5, 0.01, 10.0);
      odom_timeout_ = paramInRange(pnh_, "planner/odom_timeout", 0.5, 0.01, 10.0);
      costmap_timeout_ = paramInRange(pnh_, "planner/costmap_timeout", 1.0, 0.01, 10.0);
      core::TerrainHistoryParams hp;
      hp.max_age = paramInRange(pnh_, "planner/terrain_memory", hp.max_age, 0.0, 60.0);
      history_ = core::TerrainHistory(hp);
      planner_ = std::make_unique<core::ArcPlanner>(p);
    } catch (const std::exception& e) {
      NODELET_FATAL("PlannerNodelet: %s; the nodelet stays idle (it commands nothing)", e.what());
      return;
    }
    pnh_.param("planner/use_terrain", use_terrain_, true);
    pnh_.param<std::string>("odom_frame", odom_frame_, "odom");
    pnh_.param<std::string>("base_frame", base_frame_, "base_link");
    tf_buffer_ = std::make_shared<tf2_ros::Buffer>();
    tf_listener_ = std::make_shared<tf2_ros::TransformListener>(*tf_buffer_);
    pub_cmd_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 2);
    pub_markers_ = nh_.advertise<visualization_msgs::MarkerArray>("planner/arcs", 2);
    pub_status_ = nh_.advertise<std_msgs::String>("planner/status", 2, true);
    sub_goal_ = nh_.subscribe("move_base_simple/goal", 2, &PlannerNodelet::goalCb, this);
    sub_odom_ = nh_.subscribe("odom", 10, &PlannerNodelet::odomCb, this);
    sub_scan_ = nh_.subscribe("scan", 2, &PlannerNodelet::scanCb, this);
    if (use_terrain_) sub_costmap_ = nh_.subscribe("costmap", 2, &PlannerNodelet::costmapCb, this);
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<PlannerConfig>>(reconfigure_mutex_, pnh_);
    PlannerConfig c;
    for (const auto& [cfg_field, param_field] : kReconfigurable) c.*cfg_field = p.*param_field;
    reconfigure_->updateConfig(c);
    reconfigure_->setCallback([this](PlannerConfig& c, uint32_t level) { reconfigureCb(c, level); });
    timer_ = nh_.createTimer(ros::Duration(p.dt), &PlannerNodelet::tick, this);
    setStatus("waiting_for_goal");
  }

  void reconfigureCb(PlannerConfig& c, uint32_t) {
    std::lock_guard<std::mutex> lock(mutex_);
    core::ArcPlannerParams p = planner_->params();
    for (const auto& [cfg_field, param_field] : kReconfigurable) p.*param_field = c.*cfg_field;
    try {
      planner_->setParams(p);
    } catch (const std::exception& e) {
      NODELET_ERROR("PlannerNodelet: reconfigure refused: %s", e.what());
    }
  }

  void goalCb(const geometry_msgs::PoseStampedConstPtr& msg) {
    const double x = msg->pose.position.x, y = msg->pose.position.y;
    if (!std::isfinite(x) || !std::isfinite(y)) {
      NODELET_ERROR_THROTTLE(5.0, "%s: goal with a non-finite position ignored", sub_goal_.getTopic().c_str());
      return;
    }
    Eigen::Vector2d in_odom;
    if (!goalInOdom(*msg, ros::Duration(0.2), in_odom)) return;
    std::lock_guard<std::mutex> lock(mutex_);
    goal_msg_ = *msg;
    goal_ = in_odom;
    have_goal_ = true;
    NODELET_INFO("PlannerNodelet: new goal (%.2f, %.2f) in %s", goal_.x(), goal_.y(), odom_frame_.c_str());
  }

  // A goal in a fixed frame (map/world) is re-read through tf every period, so a localiser's
  // corrections of the odometry drift move it; a goal given in odom stays where it was put.
  bool goalInOdom(const geometry_msgs::PoseStamped& goal, const ros::Duration& wait, Eigen::Vector2d& out) {
    geometry_msgs::PoseStamped latest = goal;
    latest.header.stamp = ros::Time(0);
    try {
      const geometry_msgs::PoseStamped p = tf_buffer_->transform(latest, odom_frame_, wait);
      out = Eigen::Vector2d(p.pose.position.x, p.pose.position.y);
      return true;
    } catch (const tf2::TransformException& e) {
      NODELET_ERROR_THROTTLE(5.0, "%s: cannot transform the goal from '%s' to '%s': %s", sub_goal_.getTopic().c_str(),
                             goal.header.frame_id.c_str(), odom_frame_.c_str(), e.what());
      return false;
    }
  }

  void odomCb(const nav_msgs::OdometryConstPtr& msg) {
    const auto& p = msg->pose.pose;
    const double yaw = tf2::getYaw(p.orientation);
    if (!std::isfinite(p.position.x) || !std::isfinite(p.position.y) || !std::isfinite(yaw) ||
        !std::isfinite(msg->twist.twist.linear.x)) {
      NODELET_ERROR_THROTTLE(5.0, "%s: odometry with non-finite values ignored", sub_odom_.getTopic().c_str());
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    pose_ = core::Pose2D{p.position.x, p.position.y, yaw};
    speed_ = msg->twist.twist.linear.x;
    odom_stamp_ = msg->header.stamp;
    have_odom_ = true;
  }

  void costmapCb(const nav_msgs::OccupancyGridConstPtr& msg) {
    const auto& i = msg->info;
    if (i.width == 0 || i.height == 0 || msg->data.size() != static_cast<std::size_t>(i.width) * i.height ||
        !(i.resolution > 0.0f)) {
      NODELET_ERROR_THROTTLE(5.0, "%s: costmap %u x %u with %zu cells and resolution %.3f ignored",
                             sub_costmap_.getTopic().c_str(), i.width, i.height, msg->data.size(), i.resolution);
      return;
    }
    // Where was the grid's frame in odom when it was made? (The BEV's base_link, or odom itself.)
    geometry_msgs::TransformStamped tf;
    try {
      tf = tf_buffer_->lookupTransform(odom_frame_, msg->header.frame_id, msg->header.stamp, ros::Duration(0.1));
    } catch (const tf2::TransformException& e) {
      NODELET_ERROR_THROTTLE(5.0, "%s: no transform %s <- %s at %.3f: %s", sub_costmap_.getTopic().c_str(),
                             odom_frame_.c_str(), msg->header.frame_id.c_str(), msg->header.stamp.toSec(), e.what());
      return;
    }
    const Eigen::Isometry3d T = tf2::transformToEigen(tf);
    const double gyaw = tf2::getYaw(i.origin.orientation);
    const Eigen::Vector3d o = T * Eigen::Vector3d(i.origin.position.x, i.origin.position.y, 0.0);
    core::CostGrid grid;
    grid.origin = core::Pose2D{o.x(), o.y(), std::atan2(T.rotation()(1, 0), T.rotation()(0, 0)) + gyaw};  // odom <- grid
    grid.resolution = i.resolution;
    grid.width = static_cast<int>(i.width);
    grid.height = static_cast<int>(i.height);
    grid.stamp = msg->header.stamp.toSec();
    grid.cost.resize(msg->data.size());
    for (std::size_t k = 0; k < msg->data.size(); ++k) grid.cost[k] = msg->data[k] < 0 ? -1.0f : msg->data[k] / 100.0f;
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      history_.add(std::move(grid));
    } catch (const std::exception& e) {
      NODELET_ERROR_THROTTLE(5.0, "%s: costmap ignored: %s", sub_costmap_.getTopic().c_str(), e.what());
      return;
    }
    costmap_stamp_ = msg->header.stamp;
  }

  void scanCb(const sensor_msgs::LaserScanConstPtr& msg) {
    if (!std::isfinite(msg->angle_min) || !std::isfinite(msg->angle_increment) || msg->ranges.size() > 100000) {
      NODELET_ERROR_THROTTLE(5.0, "%s: malformed scan ignored", sub_scan_.getTopic().c_str());
      return;
    }
    geometry_msgs::TransformStamped tf;
    try {
      tf = tf_buffer_->lookupTransform(base_frame_, msg->header.frame_id, ros::Time(0), ros::Duration(0.1));
    } catch (const tf2::TransformException& e) {
      NODELET_ERROR_THROTTLE(5.0, "%s: no transform %s <- %s: %s", sub_scan_.getTopic().c_str(), base_frame_.c_str(),
                             msg->header.frame_id.c_str(), e.what());
      return;
    }
    const Eigen::Isometry3d T = tf2::transformToEigen(tf);
    std::vector<Eigen::Vector2d> pts;
    pts.reserve(msg->ranges.size());
    for (std::size_t k = 0; k < msg->ranges.size(); ++k) {
      const float r = msg->ranges[k];
      if (!std::isfinite(r) || r < msg->range_min || r > msg->range_max) continue;
      const double a = msg->angle_min + k * msg->angle_increment;
      const Eigen::Vector3d p = T * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0);
      pts.emplace_back(p.x(), p.y());
    }
    std::lock_guard<std::mutex> lock(mutex_);
    obstacles_ = std::move(pts);
  }

  void tick(const ros::TimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::Time now = ros::Time::now();
    if (!have_goal_) return setStatus("waiting_for_goal");
    if (!have_odom_) return stop("waiting_for_odometry");
    if ((now - odom_stamp_).toSec() > odom_timeout_) return stop("stale_odometry");
    if (goal_msg_.header.frame_id != odom_frame_) goalInOdom(goal_msg_, ros::Duration(0), goal_);  // keeps the last on failure
    const Eigen::Vector2d g = toBase(goal_);
    if (g.norm() < goal_tolerance_) {
      have_goal_ = false;
      stop("goal_reached");
      return;
    }
    core::TerrainQuery terrain;
    if (use_terrain_) {
      if (history_.empty() || (now - costmap_stamp_).toSec() > costmap_timeout_) return stop("stale_costmap");
      terrain = [this](double x, double y) { return costAtBase(x, y); };
    }
    const core::PlanResult r = planner_->plan(g, obstacles_, terrain, speed_);
    publishMarkers(r);
    if (r.best < 0) return stop("no_free_arc");
    geometry_msgs::Twist cmd;
    cmd.linear.x = r.speed;
    cmd.angular.z = r.yaw_rate;
    pub_cmd_.publish(cmd);
    setStatus("driving");
  }

  // A point of the current base_link, in odom, then in the costmap's grid.
  Eigen::Vector2d toBase(const Eigen::Vector2d& p_odom) const {
    const core::Pose2D inv = pose_.inverse();
    const Eigen::Vector3d b = inv.matrix() * Eigen::Vector3d(p_odom.x(), p_odom.y(), 1.0);
    return {b.x(), b.y()};
  }

  double costAtBase(double x, double y) const {
    const Eigen::Vector3d o = pose_.matrix() * Eigen::Vector3d(x, y, 1.0);
    return history_.at(o.x(), o.y());
  }

  void stop(const std::string& why) {
    pub_cmd_.publish(geometry_msgs::Twist());
    setStatus(why);
  }

  void setStatus(const std::string& s) {
    if (s == status_) return;
    status_ = s;
    std_msgs::String m;
    m.data = s;
    pub_status_.publish(m);
    NODELET_INFO("PlannerNodelet: %s", s.c_str());
  }

  void publishMarkers(const core::PlanResult& r) {
    if (pub_markers_.getNumSubscribers() == 0) return;
    visualization_msgs::MarkerArrayPtr out(new visualization_msgs::MarkerArray);
    double lo = 1e18, hi = -1e18;
    for (const auto& a : r.arcs) lo = std::min(lo, a.j), hi = std::max(hi, a.j);
    for (std::size_t k = 0; k < r.arcs.size(); ++k) {
      const auto& a = r.arcs[k];
      visualization_msgs::Marker m;
      m.header.frame_id = base_frame_;
      m.header.stamp = ros::Time::now();
      m.ns = "arcs";
      m.id = static_cast<int>(k);
      m.type = visualization_msgs::Marker::LINE_STRIP;
      m.pose.orientation.w = 1.0;
      const bool best = static_cast<int>(k) == r.best;
      m.scale.x = best ? 0.06 : 0.02;
      const double t = hi > lo ? (a.j - lo) / (hi - lo) : 0.0;  // 0 = best cost (green) .. 1 (red)
      m.color.r = best ? 0.0 : t;
      m.color.g = best ? 1.0 : 1.0 - t;
      m.color.b = best ? 1.0 : 0.0;
      m.color.a = a.feasible ? 1.0 : 0.3;
      for (int i = 0; i <= 20; ++i) {
        const core::Pose2D q = a.poseAt(a.free_length * i / 20.0);
        geometry_msgs::Point pt;
        pt.x = q.x;
        pt.y = q.y;
        m.points.push_back(pt);
      }
      out->markers.push_back(m);
    }
    pub_markers_.publish(visualization_msgs::MarkerArrayConstPtr(out));
  }

  ros::NodeHandle nh_, pnh_;
  std::unique_ptr<core::ArcPlanner> planner_;
  std::shared_ptr<tf2_ros::Buffer> tf_buffer_;
  std::shared_ptr<tf2_ros::TransformListener> tf_listener_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<PlannerConfig>> reconfigure_;
  ros::Publisher pub_cmd_, pub_markers_, pub_status_;
  ros::Subscriber sub_goal_, sub_odom_, sub_scan_, sub_costmap_;
  ros::Timer timer_;
  std::mutex mutex_;
  bool use_terrain_ = true, have_goal_ = false, have_odom_ = false;
  std::string odom_frame_, base_frame_, status_;
  double goal_tolerance_ = 0.5, odom_timeout_ = 0.5, costmap_timeout_ = 1.0;
  Eigen::Vector2d goal_ = Eigen::Vector2d::Zero();
  core::Pose2D pose_;
  double speed_ = 0.0;
  ros::Time odom_stamp_;
  geometry_msgs::PoseStamped goal_msg_;
  core::TerrainHistory history_;
  ros::Time costmap_stamp_;
  std::vector<Eigen::Vector2d> obstacles_;
};

}  // namespace sterling

PLUGINLIB_EXPORT_CLASS(sterling::PlannerNodelet, nodelet::Nodelet)
