// sterling._core: the planner's pieces (SE(2) angles, cost grids in odom, the terrain memory, the arc
// planner); the Navigator that combines them is in navigator_bindings.cpp.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <stdexcept>
#include <vector>

#include "bindings.hpp"
#include "sterling/core/arc_planner.hpp"
#include "sterling/core/se2.hpp"
#include "sterling/core/terrain_history.hpp"

using namespace sterling::core;
using namespace sterling::python;

void sterling::python::bindPlanner(py::module_& m) {
  m.def("wrap_angle", &wrapAngle, py::arg("angle"));
  // SE(2) on (x, y, theta) tuples: what tf composes for the planner on the robot (a goal in the
  // world re-read through localisation), for the benchmark's lockstep.
  m.def(
      "se2_compose",
      [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
        const Pose2D p = Pose2D{a[0], a[1], a[2]}.compose(Pose2D{b[0], b[1], b[2]});
        return py::make_tuple(p.x, p.y, p.theta);
      },
      py::arg("a"), py::arg("b"), "a * b: pose b given in the frame of pose a, as (x, y, theta).");
  m.def(
      "se2_inverse",
      [](const std::array<double, 3>& a) {
        const Pose2D p = Pose2D{a[0], a[1], a[2]}.inverse();
        return py::make_tuple(p.x, p.y, p.theta);
      },
      py::arg("a"), "The inverse transform of pose a, as (x, y, theta).");
  m.def(
      "yaw_from_quaternion",
      [](double w, double x, double y, double z) {
        double yaw = 0.0;
        std::string why;
        if (!yawFromQuaternion(w, x, y, z, yaw, why)) return py::make_tuple(py::none(), why);
        return py::make_tuple(yaw, std::string());
      },
      py::arg("w"), py::arg("x"), py::arg("y"), py::arg("z"),
      "(yaw rad, '') of an orientation quaternion, or (None, why) unless its norm is 1 +- 0.05: the\n"
      "planner's rule for odometry.");

  py::class_<CostGrid>(m, "CostGrid", "A cost grid in the odometry frame (OccupancyGrid layout).")
      .def_static(
          "from_costmap",
          [](const TerrainCostmap& map, const PoseTuple& base_in_odom, double stamp) {
            return CostGrid::fromCostmap(map, toPose(base_in_odom), stamp);
          },
          py::arg("costmap"), py::arg("base_in_odom"), py::arg("stamp"))
      .def("at", &CostGrid::at, py::arg("x"), py::arg("y"))
      .def_readonly("stamp", &CostGrid::stamp)
      .def_readonly("width", &CostGrid::width)
      .def_readonly("height", &CostGrid::height)
      .def_readonly("resolution", &CostGrid::resolution);

  py::class_<TerrainHistory>(m, "TerrainHistory", "The planner's memory of recent cost grids (newest seen wins).")
      .def(py::init([](double max_age, int max_grids) { return TerrainHistory(TerrainHistoryParams{max_age, max_grids}); }),
           py::arg("max_age") = TerrainHistoryParams{}.max_age, py::arg("max_grids") = TerrainHistoryParams{}.max_grids)
      .def("add", &TerrainHistory::add, py::arg("grid"))
      .def("at", &TerrainHistory::at, py::arg("x"), py::arg("y"))
      .def("__len__", &TerrainHistory::size)
      .def("clear", &TerrainHistory::clear)
      .def_property_readonly("newest_stamp", &TerrainHistory::newestStamp);

  py::class_<ArcPlannerParams>(m, "ArcPlannerParams", "Parameters of the arc planner (defaults from the core).")
      .def(py::init<>())
#define STERLING_FIELD(f) .def_readwrite(#f, &ArcPlannerParams::f)
      STERLING_FIELD(num_arcs) STERLING_FIELD(max_curvature) STERLING_FIELD(max_free_path_length)
      STERLING_FIELD(robot_length) STERLING_FIELD(robot_width) STERLING_FIELD(obstacle_margin)
      STERLING_FIELD(max_clearance) STERLING_FIELD(clearance_fraction) STERLING_FIELD(collision_step)
      STERLING_FIELD(alpha) STERLING_FIELD(distance_weight) STERLING_FIELD(free_path_weight)
      STERLING_FIELD(clearance_weight) STERLING_FIELD(terrain_weight) STERLING_FIELD(gamma)
      STERLING_FIELD(terrain_samples) STERLING_FIELD(terrain_spacing) STERLING_FIELD(terrain_to_goal) STERLING_FIELD(footprint_step) STERLING_FIELD(unseen_cost) STERLING_FIELD(max_speed)
      STERLING_FIELD(max_accel) STERLING_FIELD(max_decel) STERLING_FIELD(dt) STERLING_FIELD(latency)
      STERLING_FIELD(max_yaw_rate)
#undef STERLING_FIELD
      .def("validate", &ArcPlannerParams::validate);

  py::class_<ArcPlanner>(m, "ArcPlanner", "graph_navigation-style constant-curvature arc planner (Eq. 2 terrain term).")
      .def(py::init([](const ArcPlannerParams& p) {
             p.validate();
             return ArcPlanner(p);
           }),
           py::arg("params") = ArcPlannerParams{})
      .def_property_readonly("params", &ArcPlanner::params)
      .def(
          "plan",
          [](const ArcPlanner& planner, const Eigen::Vector2d& goal, const Eigen::MatrixXd& obstacles,
             const TerrainHistory* history, const PoseTuple& base_in_odom, double speed) {
            if (obstacles.size() && obstacles.cols() != 2)
              throw std::invalid_argument("plan: obstacles must be (n, 2) base_link points");
            std::vector<Eigen::Vector2d> obs;
            for (Eigen::Index i = 0; i < obstacles.rows() && obstacles.size(); ++i) obs.emplace_back(obstacles(i, 0), obstacles(i, 1));
            TerrainQuery terrain;
            const Pose2D T = toPose(base_in_odom);
            // Same lookup as the planner nodelet: current base_link -> odom -> the newest grid that saw it.
            if (history) terrain = [history, T](double x, double y) {
              const Pose2D q = T.compose(Pose2D{x, y, 0.0});
              return history->at(q.x, q.y);
            };
            PlanResult r;
            {
              py::gil_scoped_release release;
              r = planner.plan(goal, obs, terrain, speed);
            }
            return planToDict(r);
          },
          py::arg("goal"), py::arg("obstacles"), py::arg("history") = nullptr,
          py::arg("base_in_odom") = PoseTuple{0.0, 0.0, 0.0}, py::arg("speed") = 0.0,
          "Plans towards goal (base_link). history: a TerrainHistory or None (terrain ignored);\n"
          "base_in_odom: the current base_link pose in the history's (odometry) frame.\n"
          "Returns dict(best, speed, yaw_rate, arcs (n, 8): curvature, length, free_length, clearance,\n"
          "j_geom, j_terrain, j, feasible).");
}
