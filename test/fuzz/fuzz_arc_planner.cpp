// ArcPlanner with arbitrary parameters, goals, obstacle points, costmaps (any values: NaN, inf,
// negative = unseen, > 1) and measured speeds. Contract: bad parameters throw
// std::invalid_argument; a plan has num_arcs arcs, speed in [0, max_speed], |yaw rate| within
// max_yaw_rate, a feasible best arc; timeOptimalSpeed is in [0, max_speed] for any input.
#include <algorithm>
#include <optional>
#include <stdexcept>
#include <vector>

#include "fuzz_common.hpp"
#include "sterling/core/arc_planner.hpp"

using namespace sterling;

namespace {

core::ArcPlannerParams params(fuzz::Input& in) {
  core::ArcPlannerParams p;
  p.num_arcs = in.integer(0, 41);
  p.max_curvature = in.real(0.0, 4.0);
  p.max_free_path_length = in.real(0.0, 8.0);
  p.robot_length = in.real(0.0, 2.0);
  p.robot_width = in.real(0.0, 1.5);
  p.obstacle_margin = in.real(0.0, 0.5);
  p.max_clearance = in.real(0.0, 2.0);
  p.clearance_fraction = in.real(0.0, 1.0);
  p.collision_step = in.real(0.0, 0.2);
  p.alpha = in.real(0.0, 1.0);
  p.distance_weight = in.real(-2.0, 2.0);
  p.free_path_weight = in.real(-2.0, 2.0);
  p.clearance_weight = in.real(-2.0, 2.0);
  p.terrain_weight = in.real(0.0, 400.0);
  p.gamma = in.real(0.0, 1.0);
  p.terrain_samples = in.integer(0, 30);
  p.terrain_spacing = in.real(0.0, 1.0);
  p.footprint_step = in.real(0.0, 1.0);
  p.unseen_cost = in.real(0.0, 2.0);
  p.max_speed = in.real(0.0, 3.0);
  p.max_accel = in.real(0.0, 3.0);
  p.max_decel = in.real(0.0, 3.0);
  p.dt = in.real(0.0, 0.2);
  p.latency = in.real(0.0, 0.5);
  p.max_yaw_rate = in.real(0.0, 3.0);
  p.terrain_to_goal = in.integer(0, 1) == 1;
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  const core::ArcPlannerParams p = params(in);
  std::optional<core::ArcPlanner> planner;
  try {
    planner.emplace(p);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  FUZZ_CHECK(!planner->footprintPoints().empty(), "empty footprint");
  // validate() allows work that is slow for a fuzzer (1001 arcs x 50 m / 1 mm steps): bound one plan.
  const double steps = p.num_arcs * (p.max_free_path_length / p.collision_step + 1.0);
  const double terrain_work = static_cast<double>(p.num_arcs) * p.terrain_samples * planner->footprintPoints().size();
  if (steps > 2e4 || terrain_work > 2e5) return 0;

  const double gx = in.real(-10.0, 10.0), gy = in.real(-10.0, 10.0);
  const Eigen::Vector2d goal(gx, gy);
  std::vector<Eigen::Vector2d> obstacles(in.u8() % 48);
  for (auto& o : obstacles) {
    const double x = in.real(-4.0, 8.0), y = in.real(-6.0, 6.0);
    o = Eigen::Vector2d(x, y);
  }
  // A costmap around the robot: cells of `cell` m, any values; or no terrain at all.
  const int n = in.u8() % 24;
  const double cell = in.real(0.05, 1.0), x0 = in.real(-6.0, 0.0), y0 = in.real(-6.0, 0.0);
  std::vector<double> cells(static_cast<std::size_t>(n) * n);
  for (double& c : cells) c = in.real(-0.5, 1.5);
  // Non-finite and negative cells are costed as unseen; only a finite cost above 1 breaks the contract.
  const bool costs_in_contract =
      std::none_of(cells.begin(), cells.end(), [](double c) { return std::isfinite(c) && c > 1.0; });
  core::TerrainQuery terrain;
  if (n > 0)
    terrain = [&](double x, double y) {
      // Every state is a real place: a NaN here would index the navigator's grids (terrain_to_goal's
      // line to the goal is built from the goal, which may be anything).
      FUZZ_CHECK(std::isfinite(x) && std::isfinite(y), "terrain queried at (%.17g, %.17g)", x, y);
      const double fx = std::floor((x - x0) / cell), fy = std::floor((y - y0) / cell);
      if (!(fx >= 0.0 && fy >= 0.0 && fx < n && fy < n)) return -1.0;
      return cells[static_cast<std::size_t>(fy) * n + static_cast<std::size_t>(fx)];
    };
  const double v = in.real(-1.0, 3.0);

  const core::PlanResult r = planner->plan(goal, obstacles, terrain, v);
  FUZZ_CHECK(static_cast<int>(r.arcs.size()) == p.num_arcs, "%zu arcs for num_arcs %d", r.arcs.size(), p.num_arcs);
  FUZZ_CHECK(r.best >= -1 && r.best < p.num_arcs, "best %d", r.best);
  FUZZ_CHECK(r.speed >= 0.0 && r.speed <= p.max_speed, "speed %.17g outside [0, %.17g] (best arc %d, measured %.17g)",
             r.speed, p.max_speed, r.best, v);
  // (speed = max_yaw_rate / |k| times k rounds; with a denormal max_yaw_rate the rounding is relatively large.)
  FUZZ_CHECK(std::abs(r.yaw_rate) <= p.max_yaw_rate * (1.0 + 1e-12) + 1e-300, "yaw rate %.17g, max %.17g", r.yaw_rate,
             p.max_yaw_rate);
  if (r.best >= 0) FUZZ_CHECK(r.arcs[static_cast<std::size_t>(r.best)].feasible, "best arc %d is not feasible", r.best);
  for (const core::Arc& a : r.arcs) {
    FUZZ_CHECK(a.free_length >= 0.0 && a.free_length <= a.length + 1e-12, "free length %.17g of %.17g",
               a.free_length, a.length);
    FUZZ_CHECK(a.length <= p.max_free_path_length + 1e-12, "arc of %.17g m, max %.17g", a.length,
               p.max_free_path_length);
    FUZZ_CHECK(a.clearance >= 0.0 && a.clearance <= p.max_clearance, "clearance %.17g", a.clearance);
    // Never negative; finite whenever the costs keep TerrainQuery's contract ([0, 1], or unseen): a
    // cell of 1e308 may overflow the sum, and that arc is then never chosen.
    FUZZ_CHECK(!(a.j_terrain < 0.0), "j_terrain %.17g", a.j_terrain);
    if (costs_in_contract) FUZZ_CHECK(std::isfinite(a.j_terrain), "j_terrain %.17g with costs in [0, 1]", a.j_terrain);
  }
  // The controller alone, for any measured speed and distance.
  const double mv = in.real(-5.0, 5.0), md = in.real(-5.0, 20.0);
  const double s = planner->timeOptimalSpeed(mv, md);
  FUZZ_CHECK(s >= 0.0 && s <= p.max_speed, "timeOptimalSpeed(%.17g, %.17g) = %.17g, max %.17g", mv, md, s,
             p.max_speed);
  FUZZ_CHECK(planner->stoppingDistance(mv) >= 0.0 || std::isnan(mv), "negative stopping distance");
  return 0;
}
