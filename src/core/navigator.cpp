#include "sterling/core/navigator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "format.hpp"

namespace sterling {
namespace core {
namespace {

[[noreturn]] void fail(const char* field, const char* range) {
  throw std::invalid_argument(std::string("NavigatorParams.") + field + " must be " + range);
}

using detail::format;

constexpr double kNever = -std::numeric_limits<double>::infinity();
constexpr double kMaxPlausibleSpeed = 50.0;  // m/s; a legged or wheeled robot reporting more is broken
// m from the odom origin; beyond UTM northings (1e7 m). A goal at 1e16 m left the arcs' costs equal to
// double precision and the planner took the hardest right turn (found by review).
constexpr double kMaxGoalDistance = 1e8;
// The pose history's bound in entries, whatever the stamps: odometry that repeats one stamp (a
// paused /clock while a driver stamps with its own time) grew it by 32 B a message (found by review).
// At 1 kHz for pose_history's largest value this is still ample.
constexpr std::size_t kMaxPoses = 100000;

}  // namespace

void NavigatorParams::validate() const {
  planner.validate();
  auto positive = [](double v, double hi) { return std::isfinite(v) && v > 0.0 && v <= hi; };
  if (!positive(goal_tolerance, 10.0)) fail("goal_tolerance", "in (0, 10] m");
  if (!positive(turn_in_place_angle, M_PI)) fail("turn_in_place_angle", "in (0, pi] rad");
  if (!(turn_in_place_speed >= 0.0 && turn_in_place_speed <= 10.0)) fail("turn_in_place_speed", "in [0, 10] m/s");
  if (!positive(odom_timeout, 10.0)) fail("odom_timeout", "in (0, 10] s");
  if (!positive(costmap_timeout, 10.0)) fail("costmap_timeout", "in (0, 10] s");
  if (!(terrain_memory >= 0.0 && terrain_memory <= 60.0)) fail("terrain_memory", "in [0, 60] s");
  if (!positive(obstacle_memory, 60.0)) fail("obstacle_memory", "in (0, 60] s");
  if (!(future_tolerance >= 0.0 && future_tolerance <= 10.0)) fail("future_tolerance", "in [0, 10] s");
  if (!positive(time_jump_tolerance, 60.0)) fail("time_jump_tolerance", "in (0, 60] s");
  if (!positive(pose_history, 60.0)) fail("pose_history", "in (0, 60] s");
  if (!(pose_extrapolation >= 0.0 && pose_extrapolation <= 5.0)) fail("pose_extrapolation", "in [0, 5] s");
  // 1e7 cells: the terrain memory keeps up to 50 grids of 4-byte cells (2 GB at this bound; 1e8 allowed 20 GB).
  if (max_costmap_cells < 1 || max_costmap_cells > 10000000) fail("max_costmap_cells", "in [1, 1e7]");
  if (max_scan_points < 1 || max_scan_points > 10000000) fail("max_scan_points", "in [1, 1e7]");
}

const char* toString(NavStatus s) {
  switch (s) {
    case NavStatus::kWaitingForGoal: return "waiting_for_goal";
    case NavStatus::kWaitingForOdometry: return "waiting_for_odometry";
    case NavStatus::kStaleOdometry: return "stale_odometry";
    case NavStatus::kWaitingForCostmap: return "waiting_for_costmap";
    case NavStatus::kStaleCostmap: return "stale_costmap";
    case NavStatus::kGoalReached: return "goal_reached";
    case NavStatus::kNoFreeArc: return "no_free_arc";
    case NavStatus::kTurningInPlace: return "turning_in_place";
    case NavStatus::kDriving: return "driving";
  }
  return "unknown";
}

const char* toString(InputResult r) {
  switch (r) {
    case InputResult::kAccepted: return "accepted";
    case InputResult::kTimeJump: return "time_jump";
    case InputResult::kInvalid: return "invalid";
    case InputResult::kFuture: return "future";
    case InputResult::kStale: return "stale";
    case InputResult::kOutOfOrder: return "out_of_order";
    case InputResult::kTooLarge: return "too_large";
    case InputResult::kNoPose: return "no_pose";
  }
  return "unknown";
}

static TerrainHistoryParams historyParams(const NavigatorParams& p) {
  TerrainHistoryParams h;
  h.max_age = p.terrain_memory;
  return h;
}

Navigator::Navigator(const NavigatorParams& params)
    : params_((params.validate(), params)), planner_(params.planner), history_(historyParams(params)), refused_(8, 0) {
  obstacles_stamp_ = kNever;
}

void Navigator::setPlannerParams(const ArcPlannerParams& p) {
  planner_.setParams(p);  // validates; throws and keeps the old ones
  params_.planner = p;
}

void Navigator::reset() {
  have_odom_ = false;
  poses_.clear();
  history_.clear();
  obstacles_.clear();
  obstacles_stamp_ = kNever;
  odom_stamp_ = 0.0;
  odom_fresh_ = costmap_fresh_ = kNever;
  speed_ = 0.0;
  commanded_speed_ = 0.0;
}

bool Navigator::checkClock(double now) {
  if (!std::isfinite(now)) return false;  // judged by the caller; it must not disable the next check
  const bool jumped = now < last_now_ - params_.time_jump_tolerance;
  if (jumped) reset();
  last_now_ = now;
  return jumped;
}

bool Navigator::canTurnInPlace(const std::vector<Eigen::Vector2d>& obstacles_in_base) const {
  // The footprint box (centred on base_link) plus the obstacle margin sweeps a disc as it turns:
  // an obstacle inside it is hit by a corner. Then the arcs, whose footprints are checked, take
  // over until the disc is clear (or report no_free_arc).
  const ArcPlannerParams& p = params_.planner;
  const double r = std::hypot(0.5 * p.robot_length + p.obstacle_margin, 0.5 * p.robot_width + p.obstacle_margin);
  for (const auto& o : obstacles_in_base)
    if (o.squaredNorm() < r * r) return false;
  return true;
}

InputReport Navigator::refuse(InputResult r, std::string message) {
  ++refused_[static_cast<std::size_t>(r)];
  return {r, std::move(message)};
}

InputReport Navigator::judgeStamp(const char* what, double stamp, double newest, double timeout, double now) {
  if (!std::isfinite(stamp) || !std::isfinite(now))
    return refuse(InputResult::kInvalid, std::string(what) + ": non-finite stamp");
  if (stamp > now + params_.future_tolerance)
    return refuse(InputResult::kFuture, std::string(what) + format(": stamp %.3f is %.3f s ahead of the clock %.3f "
                                                                   "(tolerance %.2f s)",
                                                                   stamp, stamp - now, now, params_.future_tolerance));
  if (now - stamp > timeout)
    return refuse(InputResult::kStale, std::string(what) + format(": stamp %.3f is %.3f s older than the clock %.3f "
                                                                  "(timeout %.2f s)",
                                                                  stamp, now - stamp, now, timeout));
  if (stamp < newest)
    return refuse(InputResult::kOutOfOrder,
                  std::string(what) + format(": stamp %.3f is older than the newest one, %.3f", stamp, newest));
  return {};
}

InputReport Navigator::setGoal(const Eigen::Vector2d& goal) {
  if (!goal.allFinite()) return refuse(InputResult::kInvalid, "goal: non-finite position");
  if (goal.cwiseAbs().maxCoeff() > kMaxGoalDistance)
    return refuse(InputResult::kInvalid, format("goal: position (%.3g, %.3g) m is not plausible (|x|, |y| <= %.0e m "
                                                "in odom)", goal.x(), goal.y(), kMaxGoalDistance));
  goal_ = goal;
  have_goal_ = true;
  return {};
}

InputReport Navigator::odometry(double stamp, const Pose2D& pose, double speed, double now) {
  const bool jumped = checkClock(now);
  if (!pose.isFinite() || !std::isfinite(speed))
    return refuse(InputResult::kInvalid, "odometry: non-finite pose or speed");
  if (std::abs(speed) > kMaxPlausibleSpeed)
    return refuse(InputResult::kInvalid, format("odometry: speed %.3g m/s is not plausible (|v| <= %.0f m/s)", speed,
                                                kMaxPlausibleSpeed));
  // As goals are bounded: at 1e15 m the footprint's offsets vanish in double precision and the
  // planner lost a wall 1 m ahead (found by review).
  if (std::max(std::abs(pose.x), std::abs(pose.y)) > kMaxGoalDistance)
    return refuse(InputResult::kInvalid, format("odometry: position (%.3g, %.3g) m is not plausible (|x|, |y| <= %.0e m "
                                                "in odom)", pose.x, pose.y, kMaxGoalDistance));
  InputReport r = judgeStamp("odometry", stamp, have_odom_ ? odom_stamp_ : kNever, params_.odom_timeout, now);
  if (!r.accepted()) return r;
  pose_ = Pose2D{pose.x, pose.y, wrapAngle(pose.theta)};
  speed_ = speed;
  odom_stamp_ = stamp;
  odom_fresh_ = std::min(stamp, now);
  have_odom_ = true;
  if (!poses_.empty() && poses_.back().first == stamp)
    poses_.back().second = pose_;  // the same instant again: the newer reading replaces it
  else
    poses_.emplace_back(stamp, pose_);
  while (poses_.size() > 2 && poses_.front().first < stamp - params_.pose_history) poses_.pop_front();
  while (poses_.size() > kMaxPoses) poses_.pop_front();
  if (jumped) r.result = InputResult::kTimeJump;
  return r;
}

InputReport Navigator::odometry(double stamp, double x, double y, double qw, double qx, double qy, double qz,
                                double speed, double now) {
  double yaw = 0.0;
  std::string why;
  if (!yawFromQuaternion(qw, qx, qy, qz, yaw, why)) return refuse(InputResult::kInvalid, "odometry: " + why);
  return odometry(stamp, Pose2D{x, y, yaw}, speed, now);
}

bool Navigator::poseAt(double stamp, Pose2D& out) const {
  if (poses_.empty() || !std::isfinite(stamp)) return false;
  const auto& newest = poses_.back();
  if (stamp >= newest.first) {
    if (stamp - newest.first > params_.pose_extrapolation) return false;
    out = newest.second;  // held, not extrapolated: the gap is at most pose_extrapolation
    return true;
  }
  if (stamp < poses_.front().first) return false;
  auto hi = std::lower_bound(poses_.begin(), poses_.end(), stamp,
                             [](const std::pair<double, Pose2D>& p, double t) { return p.first < t; });
  if (hi->first == stamp || hi == poses_.begin()) {
    out = hi->second;
    return true;
  }
  const auto lo = std::prev(hi);
  // Odometry that stopped and resumed elsewhere says nothing of where the robot was in between: a
  // scan 0.5 s before the resumption was placed on the straight line across a 29 s gap, and a wall
  // 1 m ahead was missed (found by review). No odometry for odom_timeout is the planner's stop too.
  if (hi->first - lo->first > params_.odom_timeout) return false;
  const double u = (stamp - lo->first) / (hi->first - lo->first);
  const Pose2D& a = lo->second;
  const Pose2D& b = hi->second;
  out = Pose2D{a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), wrapAngle(a.theta + u * wrapAngle(b.theta - a.theta))};
  return true;
}

InputReport Navigator::costmapInOdom(CostGrid grid, double now) {
  const bool jumped = checkClock(now);
  try {
    grid.validate();
  } catch (const std::exception& e) {
    return refuse(InputResult::kInvalid, std::string("costmap: ") + e.what());
  }
  if (grid.cost.size() > static_cast<std::size_t>(params_.max_costmap_cells))
    return refuse(InputResult::kTooLarge, format("costmap: %.0f cells, more than max_costmap_cells %.0f",
                                                 static_cast<double>(grid.cost.size()), params_.max_costmap_cells));
  for (float c : grid.cost)
    if (!std::isfinite(c) || c > 1.0f)
      return refuse(InputResult::kInvalid, format("costmap: a cell holds %.3g (costs must be in [0, 1], negative = unseen)", c));
  if (std::max(std::abs(grid.origin.x), std::abs(grid.origin.y)) > kMaxGoalDistance)
    return refuse(InputResult::kInvalid, format("costmap: origin (%.3g, %.3g) m is not plausible (|x|, |y| <= %.0e m in "
                                                "odom)", grid.origin.x, grid.origin.y, kMaxGoalDistance));
  InputReport r = judgeStamp("costmap", grid.stamp, history_.empty() ? kNever : history_.newestStamp(),
                             params_.costmap_timeout, now);
  if (!r.accepted()) return r;
  costmap_fresh_ = std::min(grid.stamp, now);
  history_.add(std::move(grid));
  if (jumped) r.result = InputResult::kTimeJump;
  return r;
}

InputReport Navigator::costmapInBase(CostGrid grid, double now) {
  if (checkClock(now)) {
    // Buffers were just cleared: there is no pose to place this grid with yet.
    return refuse(InputResult::kNoPose, "costmap: the clock jumped back; waiting for odometry");
  }
  // The stamp is judged before the pose lookup, so a future or stale grid is reported as such.
  const InputReport r = judgeStamp("costmap", grid.stamp, history_.empty() ? kNever : history_.newestStamp(),
                                   params_.costmap_timeout, now);
  if (!r.accepted()) return r;
  Pose2D base;
  if (!poseAt(grid.stamp, base))
    return refuse(InputResult::kNoPose,
                  format("costmap: no odometry pose at its stamp %.3f (odometry covers %.3f .. %.3f)", grid.stamp,
                         poses_.empty() ? 0.0 : poses_.front().first, poses_.empty() ? 0.0 : poses_.back().first));
  grid.origin = base.compose(grid.origin);
  return costmapInOdom(std::move(grid), now);
}

InputReport Navigator::costmapFromOccupancy(const Pose2D& origin, bool origin_in_odom, double resolution, int width,
                                            int height, const int8_t* data, std::size_t size, double stamp,
                                            double now) {
  if (width <= 0 || height <= 0 || !(resolution > 0.0) || !std::isfinite(resolution) || !origin.isFinite())
    return refuse(InputResult::kInvalid, format("costmap: %.0f x %.0f cells of %.3g m with a finite origin required",
                                                width, height, resolution));
  const std::uint64_t cells = static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height);
  if (cells != size)
    return refuse(InputResult::kInvalid, format("costmap: %.0f cells for a %.0f x %.0f grid", static_cast<double>(size),
                                                width, height));
  if (cells > static_cast<std::uint64_t>(params_.max_costmap_cells))
    return refuse(InputResult::kTooLarge, format("costmap: %.0f x %.0f cells, more than max_costmap_cells %.0f", width,
                                                 height, params_.max_costmap_cells));
  CostGrid g;
  g.origin = origin;
  g.resolution = resolution;
  g.width = width;
  g.height = height;
  g.stamp = stamp;
  g.cost.resize(size);
  for (std::size_t k = 0; k < size; ++k) {
    if (data[k] > 100 || data[k] < -1)
      return refuse(InputResult::kInvalid, format("costmap: cell value %.0f outside -1 (unseen) .. 100", data[k]));
    g.cost[k] = occupancyToCost(data[k]);
  }
  return origin_in_odom ? costmapInOdom(std::move(g), now) : costmapInBase(std::move(g), now);
}

InputReport Navigator::obstaclesInBase(double stamp, const std::vector<Eigen::Vector2d>& points, double now) {
  checkClock(now);
  if (points.size() > static_cast<std::size_t>(params_.max_scan_points))
    return refuse(InputResult::kTooLarge, format("obstacles: %.0f points, more than max_scan_points %.0f",
                                                 static_cast<double>(points.size()), params_.max_scan_points));
  const InputReport r = judgeStamp("obstacles", stamp, obstacles_stamp_, params_.obstacle_memory, now);
  if (!r.accepted()) return r;
  Pose2D base;
  if (!poseAt(stamp, base))
    return refuse(InputResult::kNoPose, format("obstacles: no odometry pose at the scan's stamp %.3f", stamp));
  const Eigen::Matrix3d T = base.matrix();
  std::vector<Eigen::Vector2d> odom;
  odom.reserve(points.size());
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d q = T * Eigen::Vector3d(p.x(), p.y(), 1.0);
    odom.emplace_back(q.x(), q.y());
  }
  obstacles_ = std::move(odom);
  obstacles_stamp_ = stamp;
  return r;
}

InputReport Navigator::scan(double stamp, const ScanPoints& scan, double now) {
  // A scan of nothing but NaN or out-of-limit ranges has measured nothing: taken as a scan, it
  // erased every obstacle it replaced, and a boxed-in robot drove off (found by review).
  if (!scan.informative())
    return refuse(InputResult::kInvalid, format("obstacles: no usable range in the scan (%.0f NaN or outside [range_min, "
                                                "range_max]); the obstacles seen before are kept",
                                                static_cast<double>(scan.invalid)));
  return obstaclesInBase(stamp, scan.points, now);
}

double Navigator::costAtBase(double x, double y) const {
  const Eigen::Vector3d o = pose_.matrix() * Eigen::Vector3d(x, y, 1.0);
  return history_.at(o.x(), o.y());
}

double Navigator::startSpeed() const {
  if (params_.speed_from_odometry) return speed_;
  const double bound = std::max(0.0, speed_) + params_.planner.max_accel * params_.odom_timeout;
  return std::min(commanded_speed_, bound);
}

NavCommand Navigator::step(double now) {
  NavCommand cmd = decide(now);
  commanded_speed_ = cmd.linear;  // every path, so a stop (stale input, goal reached) is remembered as 0
  return cmd;
}

bool Navigator::fresh(double since, double timeout, double now) const {
  // `since` is the input's stamp, or its arrival when it was stamped ahead of the clock: a stamp
  // future_tolerance ahead kept odometry "fresh" for odom_timeout + future_tolerance. An input
  // newer than the clock by more than future_tolerance means the clock stepped back (by less than
  // time_jump_tolerance, so nothing was cleared): the robot's pose and costs are from a future it
  // is not in, and it stops until inputs of the present come (found by review: it drove on the
  // old pose while fresh scans of a wall were refused as out of order).
  return now - since <= timeout && since - now <= params_.future_tolerance;
}

NavCommand Navigator::decide(double now) {
  NavCommand cmd;
  if (!std::isfinite(now)) {  // nothing can be judged fresh against it: stop (Python callers)
    cmd.status = have_goal_ ? NavStatus::kStaleOdometry : NavStatus::kWaitingForGoal;
    return cmd;
  }
  checkClock(now);
  if (!obstacles_.empty() && now - obstacles_stamp_ > params_.obstacle_memory) obstacles_.clear();
  if (!have_goal_) return cmd;  // kWaitingForGoal
  if (!have_odom_) {
    cmd.status = NavStatus::kWaitingForOdometry;
    return cmd;
  }
  if (!fresh(odom_fresh_, params_.odom_timeout, now)) {
    cmd.status = NavStatus::kStaleOdometry;
    return cmd;
  }
  const Pose2D inv = pose_.inverse();
  const Eigen::Vector3d g = inv.matrix() * Eigen::Vector3d(goal_.x(), goal_.y(), 1.0);
  cmd.goal_in_base = Eigen::Vector2d(g.x(), g.y());
  if (cmd.goal_in_base.norm() < params_.goal_tolerance) {
    have_goal_ = false;
    cmd.status = NavStatus::kGoalReached;
    return cmd;
  }
  TerrainQuery terrain;
  if (params_.use_terrain) {
    if (history_.empty()) {
      cmd.status = NavStatus::kWaitingForCostmap;
      return cmd;
    }
    if (!fresh(costmap_fresh_, params_.costmap_timeout, now)) {
      cmd.status = NavStatus::kStaleCostmap;
      return cmd;
    }
    terrain = [this](double x, double y) { return costAtBase(x, y); };
  }
  const ArcPlannerParams& p = params_.planner;
  std::vector<Eigen::Vector2d> obstacles;
  obstacles.reserve(obstacles_.size());
  const Eigen::Matrix3d Ti = inv.matrix();
  for (const auto& o : obstacles_) {
    const Eigen::Vector3d b = Ti * Eigen::Vector3d(o.x(), o.y(), 1.0);
    obstacles.emplace_back(b.x(), b.y());
  }
  const double heading_error = std::atan2(cmd.goal_in_base.y(), cmd.goal_in_base.x());
  if (std::abs(heading_error) > params_.turn_in_place_angle && canTurnInPlace(obstacles)) {
    // As graph_navigation does: brake to turn_in_place_speed, then rotate towards the goal at the
    // yaw-rate limit until it is back inside the field of view and the arcs take over.
    cmd.status = NavStatus::kTurningInPlace;
    // Rotate only once both the odometry and the command say the robot is slow (the conservative
    // one), but brake from the last command: braking from the odometry's speed commanded 0.875 m/s
    // to a robot last told 0 (found by review), a command no arc's collision check had passed.
    const double v = std::max(speed_, startSpeed());
    if (v > params_.turn_in_place_speed) {
      cmd.linear = std::max(0.0, std::min(commanded_speed_, p.max_speed) - p.max_decel * p.dt);
    } else {
      cmd.angular = std::copysign(p.max_yaw_rate, heading_error);
    }
    return cmd;
  }
  cmd.plan = planner_.plan(cmd.goal_in_base, obstacles, terrain, startSpeed());
  cmd.planned = true;
  if (cmd.plan.best < 0) {
    cmd.status = NavStatus::kNoFreeArc;
    return cmd;
  }
  // The limits hold whatever the planner computed from whatever the inputs were.
  if (std::isfinite(cmd.plan.speed) && std::isfinite(cmd.plan.yaw_rate)) {
    cmd.linear = std::clamp(cmd.plan.speed, 0.0, p.max_speed);
    cmd.angular = std::clamp(cmd.plan.yaw_rate, -p.max_yaw_rate, p.max_yaw_rate);
  }
  cmd.status = NavStatus::kDriving;
  return cmd;
}

}  // namespace core
}  // namespace sterling
