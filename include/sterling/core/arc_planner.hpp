// A graph_navigation-style sampling planner over constant-curvature arcs with STERLING's terrain
// term (the paper's Supplementary "Sampling-based Planning"), and the 1D time-optimal controller
// that follows the chosen arc. ROS-free; all quantities in base_link at planning time.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "sterling/core/obstacle_grid.hpp"
#include "sterling/core/se2.hpp"

namespace sterling {
namespace core {

struct ArcPlannerParams {
  int num_arcs = 31;                 ///< arcs, curvature uniform in [-max_curvature, max_curvature]
  double max_curvature = 2.5;        ///< 1/m
  double max_free_path_length = 6.0; ///< m, longest arc considered
  double robot_length = 1.1;         ///< m, footprint box along x (centred on base_link)
  double robot_width = 0.5;          ///< m, footprint box along y
  double obstacle_margin = 0.15;     ///< m, added around the footprint
  double max_clearance = 1.0;        ///< m, clearance is capped here
  double clearance_fraction = 0.8;   ///< clearance is measured over this first part of the arc
  double collision_step = 0.02;      ///< m, arc sampling for collision checks
  // J = alpha * J_geom + (1 - alpha) * J_terrain
  double alpha = 0.5;                ///< 1 = geometry only (terrain ignored)
  double distance_weight = 1.0;      ///< J_geom weight of the path length to the goal through the arc (free path + straight from its end)
  double free_path_weight = -1.0;    ///< J_geom weight of the free path length (negative: longer is better)
  double clearance_weight = -0.5;    ///< J_geom weight of the clearance
  double terrain_weight = 400.0;     ///< scales J_terrain (costs in [0, 1]); calibrated on the calibration worlds (README "Planner calibration")
  double gamma = 0.8;                ///< discount per state along the arc (Eq. 2: gamma^i)
  int terrain_samples = 20;          ///< N + 1 states s_0 .. s_N along an arc where the terrain cost is read
  double terrain_spacing = 0.5;      ///< m of arc between states (one 0.5 m patch, the paper's footprint)
  /// States past the end of an arc that no obstacle cuts short: true, they go on along the straight
  /// line from the arc's end to the goal (the path J_geom's distance term measures) and stay at the
  /// goal; false (before 2026-12-17), they stay at the arc's end. An arc cut short by an obstacle
  /// keeps them at its end either way (the robot stops there).
  bool terrain_to_goal = true;
  double footprint_step = 0.25;      ///< m between the footprint's sample points (0: centre point only)
  double unseen_cost = 1.0;          ///< terrain cost of footprint points the costmap does not cover
  // 1D time-optimal control
  double max_speed = 1.0;            ///< m/s
  double max_accel = 0.5;            ///< m/s^2
  double max_decel = 0.5;            ///< m/s^2
  double dt = 0.05;                  ///< s, control period
  double latency = 0.1;              ///< s, actuation latency compensated by the controller
  double max_yaw_rate = 1.5;         ///< rad/s; speed is reduced so v * curvature stays below it
  void validate() const;             ///< throws std::invalid_argument naming the field and range
};

struct Arc {
  double curvature = 0.0;     ///< 1/m, positive = left
  double length = 0.0;        ///< m, planned length (goal-limited)
  double free_length = 0.0;   ///< m, before the footprint would touch an obstacle (<= length)
  double clearance = 0.0;     ///< m, min distance of obstacles to the footprint, capped
  double goal_distance = 0.0; ///< m, from the end of the free path to the goal
  double j_geom = 0.0;
  double j_terrain = 0.0;
  double j = 0.0;
  bool feasible = false;      ///< free path at least the stopping distance
  Pose2D poseAt(double s) const;  ///< pose after s m along the arc (from base_link)
};

/// Terrain cost in [0, 1] at a base_link point, or a negative value when unseen.
using TerrainQuery = std::function<double(double x, double y)>;

struct PlanResult {
  std::vector<Arc> arcs;   ///< all candidates, in curvature order
  int best = -1;           ///< index of the chosen arc, -1 when none is feasible
  double speed = 0.0;      ///< m/s, commanded by the 1D time-optimal controller
  double yaw_rate = 0.0;   ///< rad/s = speed * curvature
};

class ArcPlanner {
 public:
  explicit ArcPlanner(const ArcPlannerParams& params = {});

  /// Plans towards `goal` (base_link) among `obstacles` (base_link points, e.g. a laser scan),
  /// with `terrain` costs (may be empty: terrain ignored) at the current forward speed.
  PlanResult plan(const Eigen::Vector2d& goal, const std::vector<Eigen::Vector2d>& obstacles,
                  const TerrainQuery& terrain, double current_speed) const;

  /// Geometry of one arc (lengths, clearance, goal distance), without the objective.
  Arc evaluateGeometry(double curvature, const Eigen::Vector2d& goal, const std::vector<Eigen::Vector2d>& obstacles,
                       double current_speed) const;
  /// As above, among the points of `obstacles` built by obstacleGrid() (plan() builds it once).
  Arc evaluateGeometry(double curvature, const Eigen::Vector2d& goal, const ObstacleGrid& obstacles,
                       double current_speed) const;
  /// The obstacle points that can matter to some arc (within obstacleReach() m), bucketed.
  ObstacleGrid obstacleGrid(const std::vector<Eigen::Vector2d>& obstacles) const;
  /// m: the longest arc, plus the inflated footprint's half diagonal, plus max_clearance.
  double obstacleReach() const;
  /// J_terrain = sum_i gamma^i C(s_i) / (N + 1) (the paper's Eq. 2) over N + 1 states spaced
  /// `terrain_spacing` m along the arc's free path; C(s_i) is the mean cost over the robot's
  /// footprint at state s_i (a grid of points `footprint_step` apart covering the box). States
  /// past the free end stay at the end.
  double terrainCost(const Arc& arc, const TerrainQuery& terrain) const;
  /// As above, but with `terrain_to_goal` the states past the end of an arc no obstacle cuts short
  /// continue on the straight line from its end to `goal` (base_link) and stay at the goal.
  double terrainCost(const Arc& arc, const TerrainQuery& terrain, const Eigen::Vector2d& goal) const;
  /// Mean cost over the footprint at pose q (base_link); unseen points cost `unseen_cost`.
  double footprintCost(const Pose2D& q, const TerrainQuery& terrain) const;
  /// Footprint sample points in the robot's frame (centred box, robot_length x robot_width).
  const std::vector<Eigen::Vector2d>& footprintPoints() const { return footprint_; }

  /// 1D time-optimal speed for the next control period: accelerate, cruise or decelerate so that
  /// the robot can stop within `distance` m (after the latency). Always in [0, max_speed], whatever
  /// the measured speed (a robot reporting 1e9 m/s is commanded at most max_speed).
  double timeOptimalSpeed(double current_speed, double distance) const;
  double stoppingDistance(double speed) const;

  const ArcPlannerParams& params() const { return params_; }
  void setParams(const ArcPlannerParams& params);

 private:
  /// timeOptimalSpeed with `max_speed` in place of the parameter (the yaw-rate limit of an arc).
  double timeOptimalSpeed(double current_speed, double distance, double max_speed) const;

  ArcPlannerParams params_;
  std::vector<Eigen::Vector2d> footprint_;
};

}  // namespace core
}  // namespace sterling
