#include "sterling/core/arc_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace sterling {
namespace core {
namespace {

[[noreturn]] void fail(const char* field, const char* range) {
  throw std::invalid_argument(std::string("ArcPlannerParams.") + field + " must be " + range);
}

constexpr double kStraight = 1e-6;  // 1/m: below this an arc is a straight line

}  // namespace

void ArcPlannerParams::validate() const {
  if (num_arcs < 1 || num_arcs > 1001) fail("num_arcs", "in [1, 1001]");
  if (!(max_curvature >= 0.0 && max_curvature <= 20.0)) fail("max_curvature", "in [0, 20] 1/m");
  if (!(max_free_path_length > 0.0 && max_free_path_length <= 50.0)) fail("max_free_path_length", "in (0, 50] m");
  if (!(robot_length > 0.0) || !(robot_width > 0.0)) fail("robot_length/robot_width", "> 0 m");
  if (!(obstacle_margin >= 0.0)) fail("obstacle_margin", ">= 0 m");
  if (!(max_clearance > 0.0)) fail("max_clearance", "> 0 m");
  if (!(clearance_fraction > 0.0 && clearance_fraction <= 1.0)) fail("clearance_fraction", "in (0, 1]");
  if (!(collision_step > 0.001 && collision_step <= 0.5)) fail("collision_step", "in (0.001, 0.5] m");
  if (!(alpha >= 0.0 && alpha <= 1.0)) fail("alpha", "in [0, 1]");
  // Bounded, not only finite: a weight of 1e308 made every arc's cost inf, so none was chosen and a
  // robot with 31 free arcs braked. The bounds are also dynamic_reconfigure's (cfg/Planner.cfg).
  auto within = [](double v, double lo, double hi) { return v >= lo && v <= hi; };
  if (!within(distance_weight, -1000.0, 1000.0)) fail("distance_weight", "in [-1000, 1000] 1/m");
  if (!within(free_path_weight, -1000.0, 1000.0)) fail("free_path_weight", "in [-1000, 1000] 1/m");
  if (!within(clearance_weight, -1000.0, 1000.0)) fail("clearance_weight", "in [-1000, 1000] 1/m");
  if (!within(terrain_weight, 0.0, 100000.0)) fail("terrain_weight", "in [0, 100000] m");
  if (!(gamma >= 0.01 && gamma <= 1.0)) fail("gamma", "in [0.01, 1]");
  if (terrain_samples < 1 || terrain_samples > 1000) fail("terrain_samples", "in [1, 1000]");
  if (!(terrain_spacing > 0.0 && terrain_spacing <= 5.0)) fail("terrain_spacing", "in (0, 5] m");
  if (!(footprint_step >= 0.0 && footprint_step <= 10.0)) fail("footprint_step", "in [0, 10] m (0: centre only)");
  // Bounded like the weights: 1e307 made every arc that saw past the costmap cost inf (none chosen).
  if (!(unseen_cost >= 0.0 && unseen_cost <= 100.0)) fail("unseen_cost", "in [0, 100] (terrain costs are in [0, 1])");
  if (!(max_speed >= 0.01 && max_speed <= 10.0)) fail("max_speed", "in [0.01, 10] m/s");
  if (!(max_accel >= 0.01 && max_accel <= 50.0) || !(max_decel >= 0.01 && max_decel <= 50.0))
    fail("max_accel/max_decel", "in [0.01, 50] m/s^2");
  // The control period is the planner nodelet's timer: 1e-6 s was accepted and kept a core busy.
  if (!(dt >= 0.01 && dt <= 1.0)) fail("dt", "in [0.01, 1] s");
  if (!(latency >= 0.0 && latency <= 2.0)) fail("latency", "in [0, 2] s");
  if (!(max_yaw_rate > 0.0 && max_yaw_rate <= 20.0)) fail("max_yaw_rate", "in (0, 20] rad/s");
  if (!(robot_length <= 10.0 && robot_width <= 10.0)) fail("robot_length/robot_width", "<= 10 m");
  if (!(obstacle_margin <= 2.0)) fail("obstacle_margin", "<= 2 m");
  if (!(max_clearance <= 10.0)) fail("max_clearance", "<= 10 m");
  // The footprint grid has (1 + length / step) x (1 + width / step) points: bound it (a step of 1e-300 m
  // overflowed the int point count, 1e-5 m asked for 1e10 points).
  if (footprint_step > 0.0 && !(robot_length / footprint_step <= 100.0 && robot_width / footprint_step <= 100.0))
    fail("footprint_step", "0 or at least max(robot_length, robot_width) / 100 (at most 101 x 101 footprint points)");
}

Pose2D Arc::poseAt(double s) const {
  if (std::abs(curvature) < kStraight) return {s, 0.0, 0.0};
  const double th = s * curvature, r = 1.0 / curvature;
  return {r * std::sin(th), r * (1.0 - std::cos(th)), wrapAngle(th)};
}

namespace {
std::vector<Eigen::Vector2d> footprintGrid(const ArcPlannerParams& p) {
  std::vector<Eigen::Vector2d> pts;
  if (!(p.footprint_step > 0.0)) return {Eigen::Vector2d::Zero()};
  // Points on a regular grid that includes the box's corners and edges, at most footprint_step apart.
  // At least the two edges: a box far smaller than the step (1e-39 m) made one point at 0 / 0, a NaN
  // footprint point whose terrain query was at NaN (found by fuzz_arc_planner's finite-query check).
  const int nx = std::max(2, 1 + static_cast<int>(std::ceil(p.robot_length / p.footprint_step - 1e-9)));
  const int ny = std::max(2, 1 + static_cast<int>(std::ceil(p.robot_width / p.footprint_step - 1e-9)));
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      pts.emplace_back(p.robot_length * (static_cast<double>(i) / (nx - 1) - 0.5),
                       p.robot_width * (static_cast<double>(j) / (ny - 1) - 0.5));
  return pts;
}
}  // namespace

ArcPlanner::ArcPlanner(const ArcPlannerParams& params) : params_(params) {
  params_.validate();
  footprint_ = footprintGrid(params_);
}

void ArcPlanner::setParams(const ArcPlannerParams& params) {
  params.validate();
  params_ = params;
  footprint_ = footprintGrid(params_);
}

double ArcPlanner::stoppingDistance(double speed) const {
  return speed > 0.0 ? speed * speed / (2.0 * params_.max_decel) : 0.0;
}

double ArcPlanner::obstacleReach() const {
  const ArcPlannerParams& p = params_;
  return p.max_free_path_length + std::hypot(0.5 * p.robot_length + p.obstacle_margin, 0.5 * p.robot_width + p.obstacle_margin) +
         p.max_clearance;
}

ObstacleGrid ArcPlanner::obstacleGrid(const std::vector<Eigen::Vector2d>& obstacles) const {
  // Cells of about the area per point (a few points each), between 10 cm (a fifth of the Spot's
  // width: a 20000-point cloud) and 50 cm (a 2D laser's few hundred beams, where finer cells cost
  // more to visit than the points they skip), and never more than 256 x 256 of them.
  const double reach = obstacleReach();
  const double area_per_point = M_PI * reach * reach / static_cast<double>(std::max<std::size_t>(1, obstacles.size()));
  const double cell = std::clamp(std::sqrt(area_per_point), 0.1, 0.5);
  return ObstacleGrid(obstacles, reach, std::max(cell, 2.0 * reach / 256.0));
}

Arc ArcPlanner::evaluateGeometry(double k, const Eigen::Vector2d& goal, const std::vector<Eigen::Vector2d>& obstacles,
                                 double v) const {
  return evaluateGeometry(k, goal, obstacleGrid(obstacles), v);
}

Arc ArcPlanner::evaluateGeometry(double k, const Eigen::Vector2d& goal, const ObstacleGrid& near, double v) const {
  const ArcPlannerParams& p = params_;
  Arc a;
  a.curvature = k;
  // Planned length: straight arcs to the goal (or the longest free path); curved arcs at most a
  // quarter circle and up to the point of the circle closest to the goal.
  if (std::abs(k) < kStraight) {
    a.length = std::min(p.max_free_path_length, std::max(goal.x(), 0.0));
  } else {
    const double r = 1.0 / k;
    const Eigen::Vector2d centre(0.0, r);
    const Eigen::Vector2d from_c = goal - centre;
    // Angle travelled (in the direction of motion) from the start point to the closest point.
    // Left turn (k > 0): p(t) = centre + r (sin t, -cos t); right turn: centre + |r| (sin t, cos t).
    double phi = k > 0 ? std::atan2(from_c.x(), -from_c.y()) : std::atan2(from_c.x(), from_c.y());
    if (phi < 0.0) phi += 2.0 * M_PI;
    const double quarter = 0.5 * M_PI;
    a.length = std::min({quarter, phi}) / std::abs(k);
    a.length = std::min(a.length, p.max_free_path_length);
  }
  a.length = std::max(a.length, std::min(stoppingDistance(v), p.max_free_path_length));
  // Free path: walk along the arc until the inflated footprint contains an obstacle point.
  const double half_l = 0.5 * p.robot_length + p.obstacle_margin, half_w = 0.5 * p.robot_width + p.obstacle_margin;
  const double raw_half_l = 0.5 * p.robot_length, raw_half_w = 0.5 * p.robot_width;
  a.free_length = a.length;
  double clearance = p.max_clearance;
  // Only the points that can be inside the inflated footprint at each state (the grid holds those
  // within obstacleReach(), which covers every arc's states and clearance).
  const int steps = std::max(1, static_cast<int>(std::ceil(a.length / p.collision_step)));
  const double touching = 0.0;
  for (int i = 0; i <= steps && !near.empty(); ++i) {
    const double s = a.length * i / steps;
    const Pose2D q = a.poseAt(s);
    const double c = std::cos(q.theta), sn = std::sin(q.theta);
    const bool hit = near.visitNear(q, half_l, half_w, touching, [&](const Eigen::Vector2d& o) {
      const double dx = o.x() - q.x, dy = o.y() - q.y;
      const Eigen::Vector2d local(c * dx + sn * dy, -sn * dx + c * dy);
      return std::abs(local.x()) <= half_l && std::abs(local.y()) <= half_w;
    });
    if (hit) {
      a.free_length = std::max(0.0, s - p.collision_step);
      break;
    }
  }
  // Clearance over the first part of the free path.
  const double clear_len = p.clearance_fraction * a.free_length;
  const int csteps = std::max(1, static_cast<int>(std::ceil(clear_len / (5.0 * p.collision_step))));
  for (int i = 0; i <= csteps && !near.empty(); ++i) {
    const Pose2D q = a.poseAt(clear_len * i / csteps);
    const double c = std::cos(q.theta), sn = std::sin(q.theta);
    // Points farther than the clearance found so far cannot lower it: the grid skips their cells.
    near.visitNear(q, raw_half_l, raw_half_w, clearance, [&](const Eigen::Vector2d& o) {
      const double dx = o.x() - q.x, dy = o.y() - q.y;
      clearance = std::min(clearance, ObstacleGrid::boxDistance(c * dx + sn * dy, -sn * dx + c * dy, raw_half_l, raw_half_w));
      return false;
    });
  }
  a.clearance = clearance;
  const Pose2D end = a.poseAt(a.free_length);
  a.goal_distance = std::hypot(goal.x() - end.x, goal.y() - end.y);
  // Usable when the robot can move along it and still stop before the first obstacle.
  a.feasible = a.free_length > 1e-3 && a.free_length + 1e-9 >= std::min(stoppingDistance(v), a.length);
  return a;
}

double ArcPlanner::footprintCost(const Pose2D& q, const TerrainQuery& terrain) const {
  const double c = std::cos(q.theta), s = std::sin(q.theta);
  double sum = 0.0;
  for (const auto& f : footprint_) {
    double v = terrain(q.x + c * f.x() - s * f.y(), q.y + s * f.x() + c * f.y());
    if (!(v >= 0.0) || !std::isfinite(v)) v = params_.unseen_cost;
    sum += v;
  }
  return sum / static_cast<double>(footprint_.size());
}

double ArcPlanner::terrainCost(const Arc& arc, const TerrainQuery& terrain) const {
  return terrainCost(arc, terrain, Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()));
}

double ArcPlanner::terrainCost(const Arc& arc, const TerrainQuery& terrain, const Eigen::Vector2d& goal) const {
  const ArcPlannerParams& p = params_;
  if (!terrain) return 0.0;
  // States a fixed distance apart, so the discount's horizon (gamma per state) is the same number of
  // metres on every arc; N is fixed, so the 1 / (N + 1) of Eq. 2 is the same for all arcs and a
  // short arc is not favoured by its length.
  // Past the arc's end the states either stay there or (terrain_to_goal) follow the straight line to
  // the goal that J_geom's distance term assumes. Staying made an arc that the goal rule or the
  // stopping distance cut to 0.2 m cost only the ground under the robot: facing a strip of grass it
  // had to cross, the robot preferred turning on the spot and then took a detour through a lawn
  // (calib_c); measured on the calibration worlds, README "Planner calibration".
  const Pose2D end = arc.poseAt(arc.free_length);
  const bool blocked = arc.free_length + 1e-9 < arc.length;
  const bool onward = p.terrain_to_goal && !blocked && std::isfinite(goal.x()) && std::isfinite(goal.y());
  const Eigen::Vector2d to_goal(goal.x() - end.x, goal.y() - end.y);
  const double rest = onward ? std::hypot(to_goal.x(), to_goal.y()) : 0.0;  // hypot: no overflow for far goals
  const double heading = std::atan2(to_goal.y(), to_goal.x());  // read only while rest > 0
  const int n = p.terrain_samples;  // N + 1 states s_0 .. s_N
  double sum = 0.0, g = 1.0;
  for (int i = 0; i < n; ++i) {
    const double s = i * p.terrain_spacing;
    Pose2D q;
    if (s <= arc.free_length) {
      q = arc.poseAt(s);
    } else if (rest > 1e-9) {
      const double t = std::min(s - arc.free_length, rest) / rest;
      q = {end.x + t * to_goal.x(), end.y + t * to_goal.y(), heading};
    } else {
      q = end;
    }
    sum += g * footprintCost(q, terrain);
    g *= p.gamma;
  }
  return sum / n;
}

PlanResult ArcPlanner::plan(const Eigen::Vector2d& goal, const std::vector<Eigen::Vector2d>& obstacles,
                            const TerrainQuery& terrain, double v) const {
  const ArcPlannerParams& p = params_;
  PlanResult out;
  out.arcs.reserve(static_cast<std::size_t>(p.num_arcs));
  double best = std::numeric_limits<double>::infinity();
  const ObstacleGrid grid = obstacleGrid(obstacles);  // once for all arcs
  for (int i = 0; i < p.num_arcs; ++i) {
    const double k = p.num_arcs == 1 ? 0.0 : -p.max_curvature + 2.0 * p.max_curvature * i / (p.num_arcs - 1);
    Arc a = evaluateGeometry(k, goal, grid, v);
    // graph_navigation's LinearEvaluator: the distance term is the length of the path to the goal
    // through this arc (the free path, then straight from its end), so with its default weights
    // (1, -1) the free-path term offsets the arc's own length. Scoring the end's distance alone
    // (before 2026-12-17) rewarded every metre of a long arc twice: a robot started turned off its
    // lane kept to the long gentle arcs and cut the corner rather than take a short one back.
    a.j_geom = p.distance_weight * (a.free_length + a.goal_distance) + p.free_path_weight * a.free_length +
               p.clearance_weight * a.clearance;
    a.j_terrain = p.terrain_weight * terrainCost(a, terrain, goal);
    a.j = p.alpha * a.j_geom + (1.0 - p.alpha) * a.j_terrain;
    if (a.feasible && a.j < best) {
      best = a.j;
      out.best = i;
    }
    out.arcs.push_back(a);
  }
  if (out.best >= 0) {
    const Arc& a = out.arcs[static_cast<std::size_t>(out.best)];
    double vmax = p.max_speed;
    if (std::abs(a.curvature) > 1e-9) vmax = std::min(vmax, p.max_yaw_rate / std::abs(a.curvature));
    out.speed = timeOptimalSpeed(v, a.free_length, vmax);
    out.yaw_rate = out.speed * a.curvature;
  } else {
    // Brake: nothing is free. A non-finite measured speed brakes from the fastest, as timeOptimalSpeed()
    // assumes (NaN went through std::clamp as NaN, +inf became a max_speed "brake"; found by fuzzing).
    const double from = std::isfinite(v) ? v : p.max_speed;
    out.speed = std::clamp(from - p.max_decel * p.dt, 0.0, p.max_speed);
    out.yaw_rate = 0.0;
  }
  return out;
}

double ArcPlanner::timeOptimalSpeed(double v, double distance) const {
  return timeOptimalSpeed(v, distance, params_.max_speed);
}

double ArcPlanner::timeOptimalSpeed(double v, double distance, double max_speed) const {
  ArcPlannerParams p = params_;  // a copy of plain numbers: the limit of this arc replaces max_speed
  p.max_speed = max_speed;
  if (!std::isfinite(v)) v = p.max_speed;  // unknown speed: assume the fastest (most braking)
  v = std::max(0.0, v);
  // Distance left after the latency (the robot keeps its speed until a command takes effect).
  const double left = distance - v * p.latency;
  const double accel = std::min(p.max_speed, v + p.max_accel * p.dt);
  // Accelerate only if, one period later, the robot could still stop in time.
  const double after = left - 0.5 * (v + accel) * p.dt;
  if (v < p.max_speed && after > stoppingDistance(accel)) return accel;
  const double cruise = std::min(v, p.max_speed);
  if (left - cruise * p.dt > stoppingDistance(cruise)) return cruise;
  // Decelerate; a measured speed above the limit never becomes a command above it.
  return std::clamp(v - p.max_decel * p.dt, 0.0, p.max_speed);
}

}  // namespace core
}  // namespace sterling
