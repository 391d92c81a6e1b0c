// The robot's navigation decisions, ROS-free: goal handling, the stale-input stops, the obstacle
// and costmap memories in the odometry frame, the arc planner and the command limits. The planner
// nodelet feeds it ROS messages converted to plain values; the benchmark drives the same class
// through sterling._core, so what the benchmark measures is what the robot runs.
//
// Time: every stamp and `now` is in seconds on one clock (ROS time, or the simulator's clock).
// Inputs are judged against `now`, never only against each other: a stamp further in the future
// than `future_tolerance` is refused (one bad stamp cannot keep stale data "fresh"), and when the
// clock jumps back by more than `time_jump_tolerance` (a looping bag with /clock) every buffer is
// cleared, as tf2 does, and the pipeline restarts from the new data.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include "sterling/core/arc_planner.hpp"
#include "sterling/core/laser_scan.hpp"
#include "sterling/core/terrain_history.hpp"

namespace sterling {
namespace core {

struct NavigatorParams {
  ArcPlannerParams planner;
  bool use_terrain = true;           ///< false: geometry only (the geometric-only baseline); costmaps are not needed
  double goal_tolerance = 0.5;       ///< m, the goal is reached within this distance of base_link
  /// rad; a goal further off the heading than this is turned to in place (graph_navigation's 75 deg
  /// local field of view: without it a robot that passes beside its goal circles on wide arcs).
  /// pi disables.
  double turn_in_place_angle = 1.3089969389957472;
  double turn_in_place_speed = 0.1;  ///< m/s, faster than this the robot first brakes, then turns
  /// The speed the time-optimal control starts from. false (graph_navigation's ForwardPredict): the
  /// last command this navigator gave, but at most the odometry's speed + max_accel * odom_timeout
  /// (a robot held or driven by someone else meanwhile is not believed to be at full speed).
  /// true: the odometry's speed, which feeds the odometry's scale error back into the command:
  /// with odometry reading s x the true speed the robot settles at max_accel * dt / (1 - s)
  /// (0.56 m/s at s = 0.955 with Spot's 0.5 m/s^2 and 0.05 s, measured on the trail).
  bool speed_from_odometry = false;
  double odom_timeout = 0.5;         ///< s, odometry older than this (against the clock) -> zero velocity
  double costmap_timeout = 1.0;      ///< s, newest costmap older than this -> zero velocity
  double terrain_memory = 3.0;       ///< s, costmaps kept in odom for the ground the camera no longer sees (0: newest only)
  double obstacle_memory = 1.0;      ///< s, scan points kept in odom; older ones are forgotten
  double future_tolerance = 0.5;     ///< s, inputs stamped further ahead of the clock are refused
  double time_jump_tolerance = 1.0;  ///< s, the clock going back by more than this clears every buffer
  double pose_history = 2.0;         ///< s of odometry poses kept to place costmaps and scans at their stamps
  double pose_extrapolation = 0.2;   ///< s, a costmap or scan newer than the newest odometry by more is refused
  int max_costmap_cells = 250000;    ///< cells; a larger costmap is refused (memory bound)
  int max_scan_points = 20000;       ///< points; a larger scan is refused
  void validate() const;             ///< throws std::invalid_argument naming the field and its range
};

/// Calls v(name, value&) for every parameter, planner fields first: the one list the nodelet's
/// parameter loader, the Python bindings and the tests use, so a YAML key means the same thing on
/// the robot, in sim.launch and in the benchmark. Value types: int, double, bool.
template <class P, class V>
void visitNavigatorFields(P& p, V&& v) {
  auto& a = p.planner;
  v("num_arcs", a.num_arcs);
  v("max_curvature", a.max_curvature);
  v("max_free_path_length", a.max_free_path_length);
  v("robot_length", a.robot_length);
  v("robot_width", a.robot_width);
  v("obstacle_margin", a.obstacle_margin);
  v("max_clearance", a.max_clearance);
  v("clearance_fraction", a.clearance_fraction);
  v("collision_step", a.collision_step);
  v("alpha", a.alpha);
  v("distance_weight", a.distance_weight);
  v("free_path_weight", a.free_path_weight);
  v("clearance_weight", a.clearance_weight);
  v("terrain_weight", a.terrain_weight);
  v("gamma", a.gamma);
  v("terrain_samples", a.terrain_samples);
  v("terrain_spacing", a.terrain_spacing);
  v("terrain_to_goal", a.terrain_to_goal);
  v("footprint_step", a.footprint_step);
  v("unseen_cost", a.unseen_cost);
  v("max_speed", a.max_speed);
  v("max_accel", a.max_accel);
  v("max_decel", a.max_decel);
  v("dt", a.dt);
  v("latency", a.latency);
  v("max_yaw_rate", a.max_yaw_rate);
  v("use_terrain", p.use_terrain);
  v("goal_tolerance", p.goal_tolerance);
  v("turn_in_place_angle", p.turn_in_place_angle);
  v("turn_in_place_speed", p.turn_in_place_speed);
  v("speed_from_odometry", p.speed_from_odometry);
  v("odom_timeout", p.odom_timeout);
  v("costmap_timeout", p.costmap_timeout);
  v("terrain_memory", p.terrain_memory);
  v("obstacle_memory", p.obstacle_memory);
  v("future_tolerance", p.future_tolerance);
  v("time_jump_tolerance", p.time_jump_tolerance);
  v("pose_history", p.pose_history);
  v("pose_extrapolation", p.pose_extrapolation);
  v("max_costmap_cells", p.max_costmap_cells);
  v("max_scan_points", p.max_scan_points);
}

enum class NavStatus {
  kWaitingForGoal,
  kWaitingForOdometry,
  kStaleOdometry,
  kWaitingForCostmap,
  kStaleCostmap,
  kGoalReached,
  kNoFreeArc,
  kTurningInPlace,
  kDriving,
};
const char* toString(NavStatus status);  ///< "waiting_for_goal", "stale_odometry", ... (the nodelet's status topic)

/// What happened to one input. Anything but kAccepted leaves the navigator's state unchanged
/// (except kTimeJump, which cleared the buffers before the input was taken).
enum class InputResult {
  kAccepted,
  kTimeJump,     ///< the clock went back: buffers cleared, then the input was accepted
  kInvalid,      ///< non-finite values, a non-unit quaternion, wrong sizes (see `message`)
  kFuture,       ///< stamped more than future_tolerance after `now`
  kStale,        ///< already older than its timeout when it arrived (includes stamp 0)
  kOutOfOrder,   ///< older than the newest input of its kind (kept the newest)
  kTooLarge,     ///< more cells / points than allowed
  kNoPose,       ///< no odometry pose at its stamp to place it in odom
};
const char* toString(InputResult result);

struct InputReport {
  InputResult result = InputResult::kAccepted;
  std::string message;  ///< why, with the stamps, when not accepted
  bool accepted() const { return result == InputResult::kAccepted || result == InputResult::kTimeJump; }
};

struct NavCommand {
  double linear = 0.0;   ///< m/s, in [0, max_speed]
  double angular = 0.0;  ///< rad/s, in [-max_yaw_rate, max_yaw_rate]
  NavStatus status = NavStatus::kWaitingForGoal;
  bool planned = false;  ///< `plan` holds this period's arcs
  PlanResult plan;
  Eigen::Vector2d goal_in_base = Eigen::Vector2d::Zero();
};

/// A costmap cell value as published in nav_msgs/OccupancyGrid: 0..100 = cost in [0, 1], -1 unseen.
/// Values outside [-1, 100] are invalid (the grid is refused).
constexpr float occupancyToCost(int8_t v) { return v < 0 ? -1.0f : static_cast<float>(v) / 100.0f; }

class Navigator {
 public:
  explicit Navigator(const NavigatorParams& params = {});

  /// The goal in odom (a fixed-frame goal is re-read and set again every period). Non-finite: kInvalid.
  InputReport setGoal(const Eigen::Vector2d& goal_in_odom);
  void clearGoal() { have_goal_ = false; }
  bool hasGoal() const { return have_goal_; }

  /// base_link in odom at `stamp`, with the forward speed (m/s) measured then.
  InputReport odometry(double stamp, const Pose2D& base_in_odom, double speed, double now);
  /// Same with the orientation as a quaternion (w, x, y, z): refused unless its norm is 1 +- 0.05.
  InputReport odometry(double stamp, double x, double y, double qw, double qx, double qy, double qz, double speed,
                       double now);

  /// A cost grid whose origin is already in odom.
  InputReport costmapInOdom(CostGrid grid, double now);
  /// A cost grid whose origin is in base_link at grid.stamp (the BEV's frame): placed in odom with
  /// the odometry pose at that stamp (interpolated from the pose history).
  InputReport costmapInBase(CostGrid grid, double now);
  /// An OccupancyGrid's cells (row-major, width along the grid's x), origin in base_link or odom.
  InputReport costmapFromOccupancy(const Pose2D& origin, bool origin_in_odom, double resolution, int width, int height,
                                   const int8_t* data, std::size_t size, double stamp, double now);

  /// Obstacle points (e.g. a laser scan) in base_link at `stamp`; kept in odom for obstacle_memory s.
  InputReport obstaclesInBase(double stamp, const std::vector<Eigen::Vector2d>& points, double now);
  /// A laser scan converted by scanToPoints: its points replace the obstacles as obstaclesInBase
  /// does, unless it measured nothing (every range NaN or out of limits: kInvalid, the obstacles
  /// seen before are kept until obstacle_memory forgets them).
  InputReport scan(double stamp, const ScanPoints& scan, double now);

  /// One control period: decides, plans and returns the command (zero unless driving).
  NavCommand step(double now);
  /// The speed the next period's control starts from (see NavigatorParams::speed_from_odometry).
  double startSpeed() const;

  /// Clears odometry, poses, costmaps and obstacles (the goal stays).
  void reset();

  const NavigatorParams& params() const { return params_; }
  /// Changes the planner's parameters (dynamic_reconfigure); throws std::invalid_argument and keeps
  /// the old ones when invalid.
  void setPlannerParams(const ArcPlannerParams& params);

  bool hasOdometry() const { return have_odom_; }
  Pose2D pose() const { return pose_; }
  std::size_t costmaps() const { return history_.size(); }
  std::size_t obstacles() const { return obstacles_.size(); }
  std::size_t poseHistory() const { return poses_.size(); }  ///< odometry poses kept (to place costmaps and scans)
  /// Terrain cost at a base_link point of the current pose (from the memory); negative when unseen.
  double costAtBase(double x, double y) const;
  /// Counts of refused inputs since construction, by InputResult (index = enum value).
  const std::vector<std::uint64_t>& refused() const { return refused_; }

 private:
  bool checkClock(double now);  // true when the clock jumped back (and the buffers were cleared)
  NavCommand decide(double now);
  bool fresh(double since, double timeout, double now) const;
  bool canTurnInPlace(const std::vector<Eigen::Vector2d>& obstacles_in_base) const;
  InputReport judgeStamp(const char* what, double stamp, double newest, double timeout, double now);
  bool poseAt(double stamp, Pose2D& out) const;
  InputReport refuse(InputResult r, std::string message);

  NavigatorParams params_;
  ArcPlanner planner_;
  TerrainHistory history_;
  bool have_goal_ = false, have_odom_ = false;
  Eigen::Vector2d goal_ = Eigen::Vector2d::Zero();
  Pose2D pose_;
  double speed_ = 0.0, odom_stamp_ = 0.0, last_now_ = -1e300;
  // min(stamp, clock at arrival) of the newest odometry and costmap: what their freshness is judged from
  double odom_fresh_ = -std::numeric_limits<double>::infinity(), costmap_fresh_ = -std::numeric_limits<double>::infinity();
  double commanded_speed_ = 0.0;  // the linear speed of the last command step() returned
  std::deque<std::pair<double, Pose2D>> poses_;  // stamp order
  std::vector<Eigen::Vector2d> obstacles_;       // odom
  double obstacles_stamp_ = 0.0;
  std::vector<std::uint64_t> refused_;
};

}  // namespace core
}  // namespace sterling
