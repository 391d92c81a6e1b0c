// sterling/PlannerNodelet: goal + odometry + terrain costmap (+ laser scan) -> cmd_vel. Thin ROS glue
// over core::Navigator (the decisions, the memories, the limits), which the benchmark drives too.
// No callback waits for tf: a missing transform drops that input with an error instead of blocking
// the manager's worker threads.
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
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <type_traits>
#include <utility>

#include "sterling/PlannerConfig.h"
#include "sterling/core/navigator.hpp"
#include "sterling/ros/conversions.hpp"
#include "sterling/ros/diagnostics.hpp"
#include "sterling/ros/guard.hpp"
#include "sterling/ros/logger_service.hpp"
#include "sterling/ros/params.hpp"

namespace sterling {

// The planner parameters dynamic_reconfigure changes (cfg/Planner.cfg), one list for both directions.
using ConfigField = double PlannerConfig::*;
using ParamField = double core::ArcPlannerParams::*;
struct Reconfigurable {
  const char* name;  // the robot YAML's planner/NAME, and the cfg's
  ConfigField config;
  ParamField param;
};
constexpr Reconfigurable kReconfigurable[] = {
    {"alpha", &PlannerConfig::alpha, &core::ArcPlannerParams::alpha},
    {"gamma", &PlannerConfig::gamma, &core::ArcPlannerParams::gamma},
    {"distance_weight", &PlannerConfig::distance_weight, &core::ArcPlannerParams::distance_weight},
    {"free_path_weight", &PlannerConfig::free_path_weight, &core::ArcPlannerParams::free_path_weight},
    {"clearance_weight", &PlannerConfig::clearance_weight, &core::ArcPlannerParams::clearance_weight},
    {"terrain_weight", &PlannerConfig::terrain_weight, &core::ArcPlannerParams::terrain_weight},
    {"max_speed", &PlannerConfig::max_speed, &core::ArcPlannerParams::max_speed},
    {"max_accel", &PlannerConfig::max_accel, &core::ArcPlannerParams::max_accel},
    {"max_decel", &PlannerConfig::max_decel, &core::ArcPlannerParams::max_decel},
};

class PlannerNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros_glue::installSafeGetLoggers();  // Debian's ~get_loggers frees the loggers: see logger_service.hpp
    nh_ = getNodeHandle();
    pnh_ = getPrivateNodeHandle();
    core::NavigatorParams p;
    try {
      p = ros_glue::loadNavigatorParams(pnh_, "planner");
      nav_ = std::make_unique<core::Navigator>(p);
      tf_tolerance_ = ros_glue::paramInRange(pnh_, "tf_tolerance", 0.5, 0.0, 60.0);
      goal_transform_max_age_ = ros_glue::paramInRange(pnh_, "goal_transform_max_age", 5.0, 0.0, 3600.0);
      odom_frame_ = ros_glue::frameParam(pnh_, "odom_frame", "odom");
      base_frame_ = ros_glue::frameParam(pnh_, "base_frame", "base_link");
      diag_ = std::make_unique<ros_glue::NodeletDiagnostics>(
          nh_, pnh_, "sterling planner (" + getName() + ")", [this](diagnostic_updater::DiagnosticStatusWrapper& s) {
            std::lock_guard<std::mutex> lock(mutex_);
            s.add("status", status_);
            s.add("terrain costs used", nav_->params().use_terrain ? "yes" : "no");
            // Stops that mean the robot cannot drive although it has a goal: something upstream is sick.
            static const std::set<std::string> kSick{"stale_odometry", "stale_costmap", "no_free_arc", "waiting_for_odometry",
                                                     "waiting_for_costmap", "waiting_for_goal_transform"};
            if (kSick.count(status_))
              s.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN, "planner " + status_);
            if (!goal_transform_.empty()) {
              s.add("goal transform", goal_transform_);
              s.add("goal transform age [s]", goal_transform_age_);
              if (goalTransformStale())
                s.mergeSummaryf(diagnostic_msgs::DiagnosticStatus::WARN, "goal transform %s %.0f s old (localiser stopped?)",
                                goal_transform_.c_str(), goal_transform_age_);
            }
          });
    } catch (const std::exception& e) {
      NODELET_FATAL("PlannerNodelet: %s; the nodelet stays idle (it commands nothing)", e.what());
      return;
    }
    tf_buffer_ = std::make_shared<tf2_ros::Buffer>();
    tf_listener_ = std::make_shared<tf2_ros::TransformListener>(*tf_buffer_);
    pub_cmd_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 2);
    pub_markers_ = nh_.advertise<visualization_msgs::MarkerArray>("planner/arcs", 2);
    pub_status_ = nh_.advertise<std_msgs::String>("planner/status", 2, true);
    pub_params_ = nh_.advertise<std_msgs::String>("planner/parameters", 1, true);
    publishParameters(p);
    sub_goal_ = nh_.subscribe("move_base_simple/goal", 2, &PlannerNodelet::goalCb, this);
    sub_odom_ = nh_.subscribe("odom", 10, &PlannerNodelet::odomCb, this);
    sub_scan_ = nh_.subscribe("scan", 2, &PlannerNodelet::scanCb, this);
    if (p.use_terrain) sub_costmap_ = nh_.subscribe("costmap", 2, &PlannerNodelet::costmapCb, this);
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<PlannerConfig>>(reconfigure_mutex_, pnh_);
    PlannerConfig c;
    for (const auto& f : kReconfigurable) c.*f.config = p.planner.*f.param;
    reconfigure_->updateConfig(c);
    reconfigure_->setCallback([this](PlannerConfig& c, uint32_t level) { reconfigureCb(c, level); });
    timer_ = nh_.createTimer(ros::Duration(p.planner.dt), &PlannerNodelet::tick, this);
    {
      std::lock_guard<std::mutex> lock(mutex_);  // the diagnostics timer reads status_
      setStatus("waiting_for_goal");
    }
  }

  // A refused value is written back into `c`, so the server advertises what the planner uses.
  void reconfigureCb(PlannerConfig& c, uint32_t) {
    core::ArcPlannerParams in_use;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      core::ArcPlannerParams p = nav_->params().planner;
      for (const auto& f : kReconfigurable) p.*f.param = c.*f.config;
      try {
        nav_->setPlannerParams(p);
      } catch (const std::exception& e) {
        NODELET_ERROR("PlannerNodelet: reconfigure refused, the previous values stay: %s", e.what());
        for (const auto& f : kReconfigurable) c.*f.config = nav_->params().planner.*f.param;
      }
      publishParameters(nav_->params());
      in_use = nav_->params().planner;
    }
    // ~planner/NAME holds the value in use too: it kept the YAML's, so `rosparam get` contradicted
    // the planner after a reconfigure (the server's own copies are ~NAME). Outside mutex_: each
    // setParam is a call to the master, and the control timer waits on mutex_.
    for (const auto& f : kReconfigurable) pnh_.setParam(std::string("planner/") + f.name, in_use.*f.param);
  }

  void report(const std::string& topic, const core::InputReport& r) {
    if (!r.accepted()) diag_->rejected(topic, core::toString(r.result));
    if (r.result == core::InputResult::kTimeJump) {
      // Throttled too: a /clock that keeps jumping back would otherwise flood /rosout.
      if (throttle_.ready("time jumped back"))
        NODELET_WARN("PlannerNodelet: %s: time jumped back; odometry, costmaps and obstacles cleared", topic.c_str());
    } else if (!r.accepted() && throttle_.ready(topic + core::toString(r.result)))
      NODELET_ERROR("%s: %s (%s)", topic.c_str(), r.message.c_str(), core::toString(r.result));
  }

  static double now() { return ros::Time::now().toSec(); }

  void goalCb(const geometry_msgs::PoseStampedConstPtr& msg) {
    diag_->received(sub_goal_.getTopic());
    ros_glue::guarded(throttle_, "PlannerNodelet", sub_goal_.getTopic(), [&] {
      const double x = msg->pose.position.x, y = msg->pose.position.y;
      if (!std::isfinite(x) || !std::isfinite(y)) {
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: goal with a non-finite position ignored", sub_goal_.getTopic().c_str());
        diag_->rejected(sub_goal_.getTopic(), "non-finite goal position");
        return;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      // A new goal replaces the old one even before it can be transformed: the robot stops rather
      // than keep driving to a goal the operator has just changed.
      goal_msg_ = *msg;
      goal_pending_ = true;
      // Owed a stop only when it was driving to the goal this one replaces: an idle planner stays
      // silent on cmd_vel (teleop may be using it) while a goal waits for its transform.
      if (nav_->hasGoal()) stop_ticks_ = std::max(1, static_cast<int>(std::lround(1.0 / nav_->params().planner.dt)));
      nav_->clearGoal();
      acceptPendingGoal();
    });
  }

  // A goal in a fixed frame that tf cannot transform yet (the listener has just started, or the
  // localiser has not published map -> odom) is kept and retried every period, not dropped: a
  // latched goal is delivered once, and losing it leaves the robot waiting for ever.
  void acceptPendingGoal() {
    Eigen::Vector2d in_odom;
    if (!goalInOdom(goal_msg_, in_odom)) return;
    goal_pending_ = false;
    const core::InputReport r = nav_->setGoal(in_odom);
    report(sub_goal_.getTopic(), r);
    if (r.accepted())
      NODELET_INFO("PlannerNodelet: new goal (%.2f, %.2f) in %s", in_odom.x(), in_odom.y(), odom_frame_.c_str());
  }

  // A goal in a fixed frame (map/world) is re-read through tf every period, so a localiser's
  // corrections of the odometry drift move it; a goal given in odom stays where it was put.
  bool goalInOdom(const geometry_msgs::PoseStamped& goal, Eigen::Vector2d& out) {
    if (goal.header.frame_id == odom_frame_ || goal.header.frame_id.empty()) {
      goal_transform_.clear();
      out = Eigen::Vector2d(goal.pose.position.x, goal.pose.position.y);
      return true;
    }
    try {
      const auto tf = tf_buffer_->lookupTransform(odom_frame_, goal.header.frame_id, ros::Time(0));
      noteGoalTransformAge(goal.header.frame_id, tf.header.stamp);
      geometry_msgs::Point p;
      tf2::doTransform(goal.pose.position, p, tf);
      out = Eigen::Vector2d(p.x, p.y);
      return out.allFinite();
    } catch (const tf2::TransformException& e) {
      goal_transform_.clear();  // no transform: nothing to age (the status says waiting_for_goal_transform)
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: cannot transform the goal from '%s' to '%s' (kept, retried every period): %s", sub_goal_.getTopic().c_str(),
                             goal.header.frame_id.c_str(), odom_frame_.c_str(), e.what());
      return false;
    }
  }

  // The newest map -> odom is used whatever its age: a localiser that has stopped leaves it
  // constant, and the robot then drives to the goal on odometry alone, drifting as odometry does.
  // That is not a reason to stop (a localiser that pauses must not halt the mission), but it must
  // not be silent either: a warning, and /diagnostics WARN while it lasts. Static transforms (stamp
  // 0) never age.
  void noteGoalTransformAge(const std::string& goal_frame, const ros::Time& stamp) {
    goal_transform_ = odom_frame_ + " <- " + goal_frame;
    goal_transform_age_ = stamp.isZero() ? 0.0 : (ros::Time::now() - stamp).toSec();
    if (goalTransformStale())
      STERLING_THROTTLED(throttle_, NODELET_WARN,
                         "%s: the goal's transform %s is %.1f s old (stamp %.3f, now %.3f; goal_transform_max_age %.1f s): "
                         "has the localiser stopped? Driving to the goal on odometry alone",
                         sub_goal_.getTopic().c_str(), goal_transform_.c_str(), goal_transform_age_, stamp.toSec(),
                         ros::Time::now().toSec(), goal_transform_max_age_);
  }

  bool goalTransformStale() const { return goal_transform_max_age_ > 0.0 && goal_transform_age_ > goal_transform_max_age_; }

  void odomCb(const nav_msgs::OdometryConstPtr& msg) {
    diag_->received(sub_odom_.getTopic());
    ros_glue::guarded(throttle_, "PlannerNodelet", sub_odom_.getTopic(), [&] {
      const auto& p = msg->pose.pose;
      // The pose must be of the base in the odometry frame that goals, costmaps and scans are
      // placed in (empty frame names are taken as those; tf1's leading '/' is ignored).
      const std::string frame = ros_glue::withoutLeadingSlash(msg->header.frame_id),
                        child = ros_glue::withoutLeadingSlash(msg->child_frame_id);
      const bool other_frame = !frame.empty() && frame != odom_frame_;
      if (other_frame || (!child.empty() && child != base_frame_)) {
        // Throttled per field, not per name: the names come from the sender.
        if (throttle_.ready(sub_odom_.getTopic() + (other_frame ? " frame_id" : " child_frame_id")))
          NODELET_ERROR("%s: odometry of '%s' in '%s' refused: the planner needs '%s' in '%s' (robot/base_frame, robot/odom_frame)",
                        sub_odom_.getTopic().c_str(), child.c_str(), frame.c_str(), base_frame_.c_str(), odom_frame_.c_str());
        diag_->rejected(sub_odom_.getTopic(), "odometry in other frames");
        return;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      report(sub_odom_.getTopic(),
             nav_->odometry(msg->header.stamp.toSec(), p.position.x, p.position.y, p.orientation.w, p.orientation.x,
                            p.orientation.y, p.orientation.z, msg->twist.twist.linear.x, now()));
    });
  }

  void costmapCb(const nav_msgs::OccupancyGridConstPtr& msg) {
    diag_->received(sub_costmap_.getTopic());
    ros_glue::guarded(throttle_, "PlannerNodelet", sub_costmap_.getTopic(), [&] {
      ros_glue::OccupancyGridView grid;
      std::string why;
      if (!ros_glue::viewOccupancyGrid(*msg, grid, why)) {
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: %s", sub_costmap_.getTopic().c_str(), why.c_str());
        diag_->rejected(sub_costmap_.getTopic(), "grid refused");
        return;
      }
      const std::string& frame = msg->header.frame_id;
      bool in_odom = frame == odom_frame_;
      if (!in_odom && frame != base_frame_) {
        // Another frame: placed by tf at the grid's stamp, without waiting.
        geometry_msgs::TransformStamped tf;
        try {
          tf = tf_buffer_->lookupTransform(odom_frame_, frame, msg->header.stamp);
        } catch (const tf2::TransformException& e) {
          STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: no transform %s <- %s at %.3f: %s", sub_costmap_.getTopic().c_str(),
                                 odom_frame_.c_str(), frame.c_str(), msg->header.stamp.toSec(), e.what());
          diag_->rejected(sub_costmap_.getTopic(), "no transform to the odometry frame");
          return;
        }
        grid.origin = ros_glue::toPose2D(tf.transform).compose(grid.origin);
        in_odom = true;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      report(sub_costmap_.getTopic(),
             nav_->costmapFromOccupancy(grid.origin, in_odom, grid.resolution, grid.width, grid.height, grid.data,
                                        grid.size, msg->header.stamp.toSec(), now()));
    });
  }

  void scanCb(const sensor_msgs::LaserScanConstPtr& msg) {
    diag_->received(sub_scan_.getTopic());
    ros_glue::guarded(throttle_, "PlannerNodelet", sub_scan_.getTopic(), [&] {
      const std::string topic = sub_scan_.getTopic();
      std::string why;
      if (!ros_glue::checkScan(*msg, nav_->params().max_scan_points, why)) {
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: %s", topic.c_str(), why.c_str());
        diag_->rejected(topic, "scan refused");
        return;
      }
      // The scanner's mounting at the scan's stamp, no wait: a static one resolves at any stamp; for
      // a moving one (a scanner on a legged robot's body) tf may not have that instant yet, and then
      // the newest transform serves if it is within ~tf_tolerance of the scan (else refused, both stamps).
      geometry_msgs::TransformStamped tf;
      try {
        tf = tf_buffer_->lookupTransform(base_frame_, msg->header.frame_id, msg->header.stamp);
      } catch (const tf2::ExtrapolationException&) {
        try {
          tf = tf_buffer_->lookupTransform(base_frame_, msg->header.frame_id, ros::Time(0));
        } catch (const tf2::TransformException& e) {
          STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: no transform %s <- %s: %s", topic.c_str(), base_frame_.c_str(),
                                 msg->header.frame_id.c_str(), e.what());
          diag_->rejected(topic, "no transform to the base frame");
          return;
        }
        if (std::abs((tf.header.stamp - msg->header.stamp).toSec()) > tf_tolerance_) {
          STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: transform %s <- %s is stale: stamp %.3f, scan stamp %.3f (tolerance %.2f s)",
                                 topic.c_str(), base_frame_.c_str(), msg->header.frame_id.c_str(), tf.header.stamp.toSec(),
                                 msg->header.stamp.toSec(), tf_tolerance_);
          diag_->rejected(topic, "stale scanner transform");
          return;
        }
      } catch (const tf2::TransformException& e) {
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: no transform %s <- %s at the scan's stamp %.3f: %s", topic.c_str(),
                               base_frame_.c_str(), msg->header.frame_id.c_str(), msg->header.stamp.toSec(), e.what());
        diag_->rejected(topic, "no transform to the base frame");
        return;
      }
      const core::ScanPoints pts = ros_glue::scanToPoints(*msg, tf2::transformToEigen(tf));
      if (!pts.informative()) {
        // A warning, not an error: drivers that mark "no return" with NaN (depthimage_to_laserscan)
        // send such scans whenever nothing is in range. The obstacles seen before are kept until
        // obstacle_memory forgets them, as for a silent scanner.
        STERLING_THROTTLED(throttle_, NODELET_WARN,
                           "%s: a scan that measured nothing (%zu of %zu ranges NaN or outside [range_min, range_max]; "
                           "REP 117 marks no return with +inf): ignored, the obstacles seen before are kept",
                           topic.c_str(), pts.invalid, msg->ranges.size());
        diag_->rejected(topic, "scan measured nothing");
        return;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      report(topic, nav_->scan(msg->header.stamp.toSec(), pts, now()));
    });
  }

  void tick(const ros::TimerEvent&) {
    ros_glue::guarded(throttle_, "PlannerNodelet", "cmd_vel", [&] {
      std::lock_guard<std::mutex> lock(mutex_);
      if (goal_pending_) acceptPendingGoal();
      if (nav_->hasGoal() && goal_msg_.header.frame_id != odom_frame_ && !goal_msg_.header.frame_id.empty()) {
        Eigen::Vector2d g;
        if (goalInOdom(goal_msg_, g)) nav_->setGoal(g);  // keeps the last on failure
      }
      const bool had_goal = nav_->hasGoal();
      const auto t0 = std::chrono::steady_clock::now();
      const core::NavCommand cmd = nav_->step(now());
      const double step_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (cmd.planned) publishMarkers(cmd.plan);
      // A goal that replaced the one the robot was driving to, and is not in use (waiting for its
      // transform, or refused: beyond 1e8 m): the robot is told to stop for a second (stop_ticks_),
      // not left with its last command (a refused goal left it, found by review).
      const bool stop_owed = !nav_->hasGoal() && stop_ticks_ > 0;
      if (stop_owed) --stop_ticks_;
      if (nav_->hasGoal()) stop_ticks_ = 0;
      if (had_goal || stop_owed || cmd.status == core::NavStatus::kGoalReached) {
        geometry_msgs::TwistPtr out(new geometry_msgs::Twist);
        out->linear.x = cmd.linear;
        out->angular.z = cmd.angular;
        pub_cmd_.publish(geometry_msgs::TwistConstPtr(out));
        diag_->published("cmd_vel", step_s);
      }
      if (!nav_->hasGoal() && !goal_pending_) goal_transform_.clear();  // no goal: no transform to age
      setStatus(goal_pending_ ? "waiting_for_goal_transform" : core::toString(cmd.status));
    });
  }

  // The parameters in use, one "name: value" line each (latched): what the robot runs, checkable.
  void publishParameters(const core::NavigatorParams& p) {
    std::ostringstream os;
    os.precision(17);
    core::visitNavigatorFields(p, [&os](const char* name, const auto& value) {
      if constexpr (std::is_same_v<std::decay_t<decltype(value)>, bool>)
        os << name << ": " << (value ? "true" : "false") << "\n";
      else
        os << name << ": " << value << "\n";
    });
    std_msgs::String m;
    m.data = os.str();
    pub_params_.publish(m);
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
  std::unique_ptr<core::Navigator> nav_;
  std::shared_ptr<tf2_ros::Buffer> tf_buffer_;
  std::shared_ptr<tf2_ros::TransformListener> tf_listener_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<PlannerConfig>> reconfigure_;
  ros::Publisher pub_cmd_, pub_markers_, pub_status_, pub_params_;
  ros::Subscriber sub_goal_, sub_odom_, sub_scan_, sub_costmap_;
  ros::Timer timer_;
  std::mutex mutex_;
  std::string odom_frame_, base_frame_, status_;  // status_ under mutex_
  geometry_msgs::PoseStamped goal_msg_;
  bool goal_pending_ = false;  ///< goal_msg_ received, not yet transformable into odom
  int stop_ticks_ = 0;         ///< zero commands still owed after a goal not in use replaced a driven one
  double tf_tolerance_ = 0.5;  ///< s, newest scanner transform accepted this far from the scan
  double goal_transform_max_age_ = 5.0;  ///< s, older goal transform (map -> odom) warned of; 0 = never
  std::string goal_transform_;           ///< "odom <- map" of the goal in use, under mutex_; empty: goal in odom
  double goal_transform_age_ = 0.0;      ///< s, age of its newest transform when last read, under mutex_
  ros_glue::KeyedThrottle throttle_{5.0};
  // Last: destroyed first, so its timer callback never reads a member already gone.
  std::unique_ptr<ros_glue::NodeletDiagnostics> diag_;
};

}  // namespace sterling

PLUGINLIB_EXPORT_CLASS(sterling::PlannerNodelet, nodelet::Nodelet)
