// core::Navigator: arbitrary parameters, then an arbitrary sequence of goals, odometry (pose and
// quaternion forms), costmaps (OccupancyGrid cells, grids in odom and in base_link), obstacle
// scans, resets, parameter changes and control steps, with arbitrary stamps, clocks and values.
// Contract: inputs are judged and reported, never thrown (setPlannerParams throws
// std::invalid_argument for bad parameters); every command has linear in [0, max_speed] and
// |angular| <= max_yaw_rate, and is zero unless the status is kDriving.
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "fuzz_common.hpp"
#include "sterling/core/navigator.hpp"

using namespace sterling;

namespace {

void plannerParams(fuzz::Input& in, core::ArcPlannerParams& p) {
  // Mostly the defaults (cheap to plan with); each field may be changed.
  const std::uint8_t n = in.u8() % 8;
  for (std::uint8_t i = 0; i < n; ++i) {
    switch (in.u8() % 12) {
      case 0: p.num_arcs = in.integer(0, 41); break;
      case 1: p.max_curvature = in.real(0.0, 4.0); break;
      case 2: p.max_free_path_length = in.real(0.0, 8.0); break;
      case 3: p.robot_length = in.real(0.0, 2.0); break;
      case 4: p.obstacle_margin = in.real(0.0, 0.5); break;
      case 5: p.alpha = in.real(0.0, 1.0); break;
      case 6: p.max_speed = in.real(0.0, 3.0); break;
      case 7: p.max_accel = in.real(0.0, 3.0); break;
      case 8: p.max_decel = in.real(0.0, 3.0); break;
      case 9: p.max_yaw_rate = in.real(0.0, 3.0); break;
      case 10: p.latency = in.real(0.0, 0.5); break;
      case 11: p.unseen_cost = in.real(0.0, 2.0); break;
    }
  }
}

core::Pose2D pose(fuzz::Input& in) {
  core::Pose2D p;
  p.x = in.real(-20.0, 20.0);
  p.y = in.real(-20.0, 20.0);
  p.theta = in.real(-4.0, 4.0);
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  core::NavigatorParams np;
  // A lighter planner than the robot's by default (9 arcs, 6 terrain states, 8 footprint points): the
  // navigator's logic is what is fuzzed here, fuzz_arc_planner fuzzes the planner; both can be changed.
  np.planner.num_arcs = 9;
  np.planner.terrain_samples = 6;
  np.planner.footprint_step = 0.5;
  plannerParams(in, np.planner);
  np.use_terrain = in.flag();
  const std::uint8_t n = in.u8() % 6;
  for (std::uint8_t i = 0; i < n; ++i) {
    switch (in.u8() % 12) {
      case 0: np.goal_tolerance = in.real(0.0, 2.0); break;
      case 1: np.odom_timeout = in.real(0.0, 2.0); break;
      case 2: np.costmap_timeout = in.real(0.0, 2.0); break;
      case 3: np.terrain_memory = in.real(0.0, 5.0); break;
      case 4: np.obstacle_memory = in.real(0.0, 3.0); break;
      case 5: np.future_tolerance = in.real(0.0, 1.0); break;
      case 6: np.time_jump_tolerance = in.real(0.0, 3.0); break;
      case 7: np.pose_history = in.real(0.0, 3.0); break;
      case 8: np.pose_extrapolation = in.real(0.0, 1.0); break;
      case 9: np.max_costmap_cells = in.integer(0, 2000); break;
      case 10: np.max_scan_points = in.integer(0, 100); break;
      case 11: np.planner.terrain_samples = in.integer(0, 30); break;
    }
  }
  std::optional<core::Navigator> nav;
  try {
    nav.emplace(np);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  core::ArcPlannerParams limits = np.planner;
  double now = in.real(0.0, 1000.0);
  std::vector<std::int8_t> cells;
  std::vector<Eigen::Vector2d> points;
  std::vector<float> ranges;
  double last_linear = 0.0;  // the last command's speed (the navigator's own starts at 0)
  int steps = 0;
  while (!in.empty() && steps < 16) {  // each step plans (up to 41 arcs): keep runs fast
    const std::uint8_t op = in.u8();
    // The clock: mostly forward by a control period, sometimes anything (jumps back, NaN, inf).
    now = (op & 0x80) ? in.real(now - 5.0, now + 5.0) : now + 0.05;
    const double stamp = (op & 0x40) ? in.real(now - 2.0, now + 2.0) : now - 0.02;
    switch (op % 9) {
      case 0: {
        const core::Pose2D g = pose(in);
        (void)nav->setGoal(Eigen::Vector2d(g.x, g.y));
        break;
      }
      case 1:
        nav->clearGoal();
        break;
      case 2: {
        const core::Pose2D p = pose(in);
        const double speed = in.real(-1.0, 3.0);
        (void)nav->odometry(stamp, p, speed, now);
        break;
      }
      case 3: {
        const core::Pose2D p = pose(in);
        const double qw = in.real(-1.0, 1.0), qx = in.real(-0.1, 0.1), qy = in.real(-0.1, 0.1),
                     qz = in.real(-1.0, 1.0), speed = in.real(-1.0, 3.0);
        (void)nav->odometry(stamp, p.x, p.y, qw, qx, qy, qz, speed, now);
        break;
      }
      case 4: {  // an OccupancyGrid
        const core::Pose2D origin = pose(in);
        const bool in_odom = in.flag();
        const double res = in.real(0.0, 1.0);
        const int w = in.integer(0, 24), h = in.integer(0, 24);
        const std::size_t k = w > 0 && h > 0 && w <= 64 && h <= 64 ? static_cast<std::size_t>(w) * h : 0;
        cells.assign(k + (in.u8() >= 0xf0 ? 1 : 0), 0);
        for (auto& c : cells) c = static_cast<std::int8_t>(in.u8() >= 0xf8 ? in.u8() : in.u8() % 102 - 1);
        (void)nav->costmapFromOccupancy(origin, in_odom, res, w, h, cells.data(), cells.size(), stamp, now);
        break;
      }
      case 5: {  // a cost grid with float costs
        core::CostGrid g;
        g.origin = pose(in);
        g.resolution = in.real(0.0, 1.0);
        g.width = in.integer(0, 16);
        g.height = in.integer(0, 16);
        g.stamp = stamp;
        const std::size_t k = g.width > 0 && g.height > 0 && g.width <= 64 && g.height <= 64
                                  ? static_cast<std::size_t>(g.width) * g.height
                                  : in.u8() % 4;
        g.cost.resize(k);
        for (float& c : g.cost) c = in.real32(-0.5f, 1.2f);
        (void)(in.flag() ? nav->costmapInOdom(std::move(g), now) : nav->costmapInBase(std::move(g), now));
        break;
      }
      case 6: {  // a scan: points, or a LaserScan's ranges with REP 117's special values
        if (op & 0x20) {
          const core::ScanGeometry g{in.real32(-3.2f, 0.0f), in.real32(-0.1f, 0.2f), in.real32(0.0f, 0.5f),
                                     in.real32(0.0f, 10.0f)};
          ranges.resize(in.u8() % 48);
          for (float& r : ranges) {
            const std::uint8_t kind = in.u8();
            r = kind < 0x10   ? std::numeric_limits<float>::quiet_NaN()
                : kind < 0x20 ? std::numeric_limits<float>::infinity()
                : kind < 0x30 ? -std::numeric_limits<float>::infinity()
                              : in.real32(-1.0f, 12.0f);
          }
          (void)nav->scan(stamp, core::scanToPoints(g, ranges.data(), ranges.size()), now);
          break;
        }
        points.resize(in.u8() % 24);
        for (auto& p : points) {
          const double x = in.real(-5.0, 8.0), y = in.real(-5.0, 5.0);
          p = Eigen::Vector2d(x, y);
        }
        (void)nav->obstaclesInBase(stamp, points, now);
        break;
      }
      case 7: {
        if (op & 0x20) {
          nav->reset();
        } else {
          core::ArcPlannerParams p = limits;
          plannerParams(in, p);
          try {
            nav->setPlannerParams(p);
            limits = p;
          } catch (const std::invalid_argument&) {
          }
        }
        break;
      }
      case 8: {
        ++steps;
        const core::NavCommand cmd = nav->step(now);
        FUZZ_CHECK(cmd.linear >= 0.0 && cmd.linear <= limits.max_speed, "linear %.17g outside [0, %.17g] (%s)",
                   cmd.linear, limits.max_speed, core::toString(cmd.status));
        FUZZ_CHECK(std::abs(cmd.angular) <= limits.max_yaw_rate, "angular %.17g, max %.17g (%s)", cmd.angular,
                   limits.max_yaw_rate, core::toString(cmd.status));
        if (cmd.status == core::NavStatus::kTurningInPlace) {  // brakes or turns, never both
          FUZZ_CHECK(cmd.linear == 0.0 || cmd.angular == 0.0, "turning in place with command %.17g, %.17g",
                     cmd.linear, cmd.angular);
          // Braking never commands more than the last command (it braked from the odometry's speed).
          FUZZ_CHECK(cmd.linear <= last_linear, "turning in place with %.17g m/s after %.17g", cmd.linear, last_linear);
        } else if (cmd.status != core::NavStatus::kDriving) {
          FUZZ_CHECK(cmd.linear == 0.0 && cmd.angular == 0.0, "status %s with command %.17g, %.17g",
                     core::toString(cmd.status), cmd.linear, cmd.angular);
        }
        last_linear = cmd.linear;
        break;
      }
    }
  }
  (void)nav->costAtBase(0.0, 0.0);
  return 0;
}
