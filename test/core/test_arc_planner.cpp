#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "sterling/core/arc_planner.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "fixtures.hpp"

using namespace sterling::core;

namespace {

ArcPlannerParams params() {
  ArcPlannerParams p;
  p.robot_length = 0.6;
  p.robot_width = 0.4;
  p.obstacle_margin = 0.1;
  return p;
}

// States `spacing` m apart, the centre point only and no discount: where the states are is what is read.
ArcPlannerParams recordingParams(int samples, double spacing) {
  ArcPlannerParams p = params();
  p.terrain_samples = samples;
  p.terrain_spacing = spacing;
  p.footprint_step = 0.0;
  p.gamma = 1.0;
  return p;
}

}  // namespace

TEST(Arc, PosesLieOnTheCircle) {
  Arc a;
  a.curvature = 0.5;  // radius 2 m, centre (0, 2)
  for (double s : {0.0, 1.0, 2.5, M_PI}) {
    const Pose2D q = a.poseAt(s);
    EXPECT_NEAR(std::hypot(q.x, q.y - 2.0), 2.0, 1e-12);
    EXPECT_NEAR(q.theta, wrapAngle(0.5 * s), 1e-12);
  }
  a.curvature = -1.0;
  const Pose2D q = a.poseAt(M_PI / 2);  // quarter circle to the right
  EXPECT_NEAR(q.x, 1.0, 1e-12);
  EXPECT_NEAR(q.y, -1.0, 1e-12);
  a.curvature = 0.0;
  EXPECT_NEAR(a.poseAt(1.7).x, 1.7, 1e-12);
}

TEST(ArcPlanner, ArcLengthsFollowTheGoalAndTheQuarterCircle) {
  const ArcPlanner planner(params());
  const Eigen::Vector2d goal(3.0, 0.0);
  const Arc straight = planner.evaluateGeometry(0.0, goal, {}, 0.0);
  EXPECT_NEAR(straight.length, 3.0, 1e-9);
  EXPECT_NEAR(straight.goal_distance, 0.0, 1e-9);
  const Arc far = planner.evaluateGeometry(0.0, Eigen::Vector2d(20.0, 0.0), {}, 0.0);
  EXPECT_NEAR(far.length, 6.0, 1e-9);  // max_free_path_length
  const Arc left = planner.evaluateGeometry(1.0, Eigen::Vector2d(0.0, 10.0), {}, 0.0);
  EXPECT_NEAR(left.length, M_PI / 2, 1e-9);  // a quarter circle of radius 1
  // Goal on the circle itself (radius 2 around (0, 2), at 60 deg): the arc ends there.
  const Eigen::Vector2d on(2.0 * std::sin(M_PI / 3), 2.0 - 2.0 * std::cos(M_PI / 3));
  const Arc to_goal = planner.evaluateGeometry(0.5, on, {}, 0.0);
  EXPECT_NEAR(to_goal.length, 2.0 * M_PI / 3, 1e-9);
  EXPECT_NEAR(to_goal.goal_distance, 0.0, 1e-9);
  const Arc right = planner.evaluateGeometry(-0.5, Eigen::Vector2d(on.x(), -on.y()), {}, 0.0);
  EXPECT_NEAR(right.length, 2.0 * M_PI / 3, 1e-9);
  // Never shorter than the stopping distance at the current speed (v^2 / 2a = 1 m at 1 m/s, 0.5 m/s^2).
  const Arc stop = planner.evaluateGeometry(0.0, Eigen::Vector2d(0.3, 0.0), {}, 1.0);
  EXPECT_NEAR(stop.length, 1.0, 1e-9);
}

TEST(ArcPlanner, FreePathAndClearanceAgainstObstacles) {
  const ArcPlanner planner(params());
  // A wall point 2 m ahead: the inflated box (half length 0.3 + 0.1) touches it after 1.6 m.
  const Arc a = planner.evaluateGeometry(0.0, Eigen::Vector2d(5.0, 0.0), {Eigen::Vector2d(2.0, 0.0)}, 0.0);
  EXPECT_NEAR(a.free_length, 1.6, 0.03);
  EXPECT_LT(a.free_length, 1.6 + 1e-9);
  // A point 0.6 m to the side of a straight path: clearance 0.6 - 0.2 (half width) = 0.4 m.
  const Arc side = planner.evaluateGeometry(0.0, Eigen::Vector2d(4.0, 0.0), {Eigen::Vector2d(1.5, 0.6)}, 0.0);
  EXPECT_NEAR(side.free_length, side.length, 1e-9);
  EXPECT_NEAR(side.clearance, 0.4, 1e-6);
  // Far points: clearance capped at max_clearance.
  const Arc open = planner.evaluateGeometry(0.0, Eigen::Vector2d(4.0, 0.0), {Eigen::Vector2d(1.0, 5.0)}, 0.0);
  EXPECT_NEAR(open.clearance, 1.0, 1e-12);
  // Blocked right away: infeasible.
  const Arc blocked = planner.evaluateGeometry(0.0, Eigen::Vector2d(4.0, 0.0), {Eigen::Vector2d(0.35, 0.0)}, 0.0);
  EXPECT_FALSE(blocked.feasible);
}

TEST(ArcPlanner, ChosenArcFollowsTheCheapLaneAndIgnoresTerrainAtAlphaOne) {
  ArcPlannerParams p = params();
  // Eq. 2's J_terrain is at most sum(gamma^i) / (N + 1) ~ 0.25 for costs in [0, 1], while J_geom is
  // in metres: a small alpha and a terrain weight let the terrain decide (the paper's trade-off).
  p.alpha = 0.1;
  p.terrain_weight = 20.0;
  p.free_path_weight = 0.0;
  // An expensive patch (a bush, 2 x 1.6 m) straight ahead between the robot and the goal; cheap all
  // around. Past an arc's end the states go on to the goal (terrain_to_goal), so the goal itself is
  // on cheap ground: a route around the patch exists.
  const TerrainQuery terrain = [](double x, double y) { return (x > 1.0 && x < 3.0 && std::abs(y) < 0.8) ? 1.0 : 0.0; };
  const Eigen::Vector2d goal(5.0, 0.0);
  const PlanResult r = ArcPlanner(p).plan(goal, {}, terrain, 0.5);
  ASSERT_GE(r.best, 0);
  const Arc& straight = r.arcs[p.num_arcs / 2];
  EXPECT_NEAR(straight.curvature, 0.0, 1e-12);
  EXPECT_GT(std::abs(r.arcs[r.best].curvature), 0.2) << "should curve around the expensive patch";
  EXPECT_LT(r.arcs[r.best].j_terrain, 0.75 * straight.j_terrain);  // 0.56 x: the line to the goal grazes the patch
  EXPECT_NEAR(r.yaw_rate, r.speed * r.arcs[r.best].curvature, 1e-12);
  p.alpha = 1.0;  // geometry only: straight to the goal
  const PlanResult g = ArcPlanner(p).plan(goal, {}, terrain, 0.5);
  EXPECT_NEAR(g.arcs[g.best].curvature, 0.0, 1e-9);
  EXPECT_NEAR(g.yaw_rate, 0.0, 1e-9);
}

TEST(ArcPlanner, DistanceTermIsThePathLengthThroughTheArcAsGraphNavigation) {
  // graph_navigation's LinearEvaluator: dw * (arc length + distance from its end to the goal) +
  // fw * arc length + cw * clearance. With its defaults (1, -1, -0.5) an arc's own length cancels:
  // in the open every arc is scored by how close its end gets to the goal.
  const ArcPlannerParams p = params();
  const PlanResult r = ArcPlanner(p).plan(Eigen::Vector2d(12.0, 3.0), {}, TerrainQuery{}, 0.0);
  for (const Arc& a : r.arcs) {
    EXPECT_NEAR(a.j_geom, p.distance_weight * (a.free_length + a.goal_distance) + p.free_path_weight * a.free_length +
                              p.clearance_weight * a.clearance, 1e-9);
    EXPECT_NEAR(a.j_geom, a.goal_distance - 0.5 * a.clearance, 1e-9);
  }
}

TEST(ArcPlanner, RobotTurnedOffItsLaneTurnsBackRatherThanCutAcross) {
  // A 2 m lane along x (cheap) in a lawn (0.25), the goal 15 m down the lane; the robot near the
  // lane's upper edge, turned 20 deg towards the lawn (calib_b's noisy starts). Scoring the end's
  // distance alone (as before 2026-12-17) paid every metre of the long gentle arcs twice and the
  // robot drove 4 m of lawn; the path-length term lets the short arc back to the lane win.
  ArcPlannerParams p;  // Spot's footprint and the calibrated weights
  const double y0 = 0.6, th = 20.0 * M_PI / 180.0, c = std::cos(th), s = std::sin(th);
  // World -> base_link at (0, y0, th): the lane |y_world| < 1 seen from the robot.
  const TerrainQuery lane = [=](double x, double y) { return std::abs(y0 + s * x + c * y) < 1.0 ? 0.0 : 0.25; };
  const Eigen::Vector2d goal_world(15.0, 0.0);
  const Eigen::Vector2d d(goal_world.x(), goal_world.y() - y0);
  const Eigen::Vector2d goal(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
  const PlanResult r = ArcPlanner(p).plan(goal, {}, lane, 1.0);
  ASSERT_GE(r.best, 0);
  const Arc& best = r.arcs[r.best];
  EXPECT_LT(best.curvature, -0.3) << "should turn back to the lane";
  // Its states (centre line) stay on the lane for its first 2 m.
  for (double t = 0.0; t <= std::min(2.0, best.free_length); t += 0.1) {
    const Pose2D q = best.poseAt(t);
    EXPECT_LT(std::abs(y0 + s * q.x + c * q.y), 1.0) << "at " << t << " m";
  }
}

TEST(ArcPlanner, StatesPastAnUnobstructedArcFollowTheLineToTheGoal) {
  ArcPlannerParams p = recordingParams(6, 0.5);
  std::vector<Eigen::Vector2d> pts;
  const TerrainQuery record = [&pts](double x, double y) {
    pts.emplace_back(x, y);
    return 0.0;
  };
  Arc a;  // straight, 1 m, the goal 1 m to its left
  a.length = a.free_length = 1.0;
  const ArcPlanner planner(p);
  planner.terrainCost(a, record, Eigen::Vector2d(1.0, 1.0));
  ASSERT_EQ(pts.size(), 6u);  // 0, 0.5, 1 m on the arc; then 0.5, 1 m towards the goal; then at the goal
  EXPECT_NEAR(pts[2].x(), 1.0, 1e-12);
  EXPECT_NEAR(pts[3].x(), 1.0, 1e-12);
  EXPECT_NEAR(pts[3].y(), 0.5, 1e-12);
  EXPECT_NEAR(pts[4].x(), 1.0, 1e-12);
  EXPECT_NEAR(pts[4].y(), 1.0, 1e-12);
  EXPECT_NEAR(pts[5].x(), 1.0, 1e-12);
  EXPECT_NEAR(pts[5].y(), 1.0, 1e-12);
  // An arc an obstacle cuts short keeps its states at its free end (the robot stops there).
  pts.clear();
  a.length = 3.0;
  planner.terrainCost(a, record, Eigen::Vector2d(1.0, 1.0));
  for (std::size_t i = 2; i < pts.size(); ++i) EXPECT_NEAR(pts[i].y(), 0.0, 1e-12);
  // terrain_to_goal false: at the end, as before.
  pts.clear();
  a.length = 1.0;
  p.terrain_to_goal = false;
  ArcPlanner(p).terrainCost(a, record, Eigen::Vector2d(1.0, 1.0));
  for (std::size_t i = 2; i < pts.size(); ++i) {
    EXPECT_NEAR(pts[i].x(), 1.0, 1e-12);
    EXPECT_NEAR(pts[i].y(), 0.0, 1e-12);
  }
}

TEST(ArcPlanner, AStripToCrossIsCrossedNotTurnedAwayFrom) {
  // A 0.8 m strip of grass (0.4) across the way, the goal 8 m beyond on cheap ground, the robot at
  // 1 m/s 1 m before it (calib_c's gap). When the states of short arcs (cut by the goal rule and the
  // stopping distance) stayed at their end, a tight turn cost only the ground under the robot, and
  // the robot turned away on the spot and detoured over a lawn; with the states going on to the
  // goal every way to it pays for the strip and the straight arc wins.
  ArcPlannerParams p;  // Spot's footprint and the calibrated weights
  const TerrainQuery strip = [](double x, double) { return (x > 1.0 && x < 1.8) ? 0.4 : 0.0; };
  const Eigen::Vector2d goal(9.0, 0.0);
  const PlanResult r = ArcPlanner(p).plan(goal, {}, strip, 1.0);
  ASSERT_GE(r.best, 0);
  EXPECT_LT(std::abs(r.arcs[r.best].curvature), 0.2);
  p.terrain_to_goal = false;
  const PlanResult old = ArcPlanner(p).plan(goal, {}, strip, 1.0);
  ASSERT_GE(old.best, 0);
  EXPECT_GT(std::abs(old.arcs[old.best].curvature), 1.0) << "the mechanism this parameter removes";
}

TEST(ArcPlanner, TerrainCostIsTheDiscountedMeanAndUnseenUsesItsParameter) {
  ArcPlannerParams p = params();
  p.terrain_samples = 3;
  p.terrain_spacing = 1.0;
  p.footprint_step = 0.0;  // centre point only
  p.gamma = 0.5;
  p.unseen_cost = 0.9;
  const ArcPlanner planner(p);
  Arc a;
  a.free_length = 2.0;  // states at 0, 1, 2 m
  const double c = planner.terrainCost(a, [](double x, double) { return x < 1.5 ? 0.2 : -1.0; });
  EXPECT_NEAR(c, (0.2 + 0.5 * 0.2 + 0.25 * 0.9) / 3.0, 1e-12);
}

TEST(ArcPlanner, StatesAreSpacedByDistanceAndStayAtTheFreeEnd) {
  const ArcPlannerParams p = recordingParams(4, 0.5);
  const ArcPlanner planner(p);
  std::vector<double> xs;
  const TerrainQuery record = [&xs](double x, double) {
    xs.push_back(x);
    return 0.0;
  };
  Arc a;
  a.free_length = 1.2;  // states at 0, 0.5, 1.0 and (past the end) 1.2 m
  planner.terrainCost(a, record);
  ASSERT_EQ(xs.size(), 4u);
  EXPECT_NEAR(xs[0], 0.0, 1e-12);
  EXPECT_NEAR(xs[1], 0.5, 1e-12);
  EXPECT_NEAR(xs[2], 1.0, 1e-12);
  EXPECT_NEAR(xs[3], 1.2, 1e-12);
  // A tight arc (k = 2.5, a 0.63 m quarter circle) gets the same spacing, not 20 states crammed into
  // a few centimetres: its second state is 0.5 m along the circle.
  xs.clear();
  a.curvature = 2.5;
  a.free_length = 0.5 * M_PI / 2.5;
  planner.terrainCost(a, record);
  const Pose2D q1 = a.poseAt(0.5);
  EXPECT_NEAR(xs[1], q1.x, 1e-12);
}

TEST(ArcPlanner, FootprintPointsCoverTheBoxIncludingItsCorners) {
  ArcPlannerParams p = params();  // 0.6 x 0.4 m
  p.footprint_step = 0.25;
  const ArcPlanner planner(p);
  const auto& f = planner.footprintPoints();
  ASSERT_EQ(f.size(), 4u * 3u);  // ceil(0.6 / 0.25) + 1 = 4 along x, ceil(0.4 / 0.25) + 1 = 3 along y
  double max_x = 0, max_y = 0;
  for (const auto& q : f) max_x = std::max(max_x, std::abs(q.x())), max_y = std::max(max_y, std::abs(q.y()));
  EXPECT_NEAR(max_x, 0.3, 1e-12);
  EXPECT_NEAR(max_y, 0.2, 1e-12);
  // Half the body on an expensive side pays half of it.
  const double c = planner.footprintCost(Pose2D{0, 0, 0}, [](double, double y) { return y > 1e-9 ? 1.0 : 0.0; });
  EXPECT_NEAR(c, 4.0 / 12.0, 1e-12);  // the y = +0.2 row of 3 rows
  // A box far smaller than the step still has its two edges, every point finite (a 1e-39 m box
  // gave one point at 0 / 0 = NaN; found by fuzz_arc_planner).
  p.robot_length = 3.2e-39;
  p.footprint_step = 0.11;
  const ArcPlanner tiny(p);
  ASSERT_EQ(tiny.footprintPoints().size(), 2u * 5u);  // 2 along x; ceil(0.4 / 0.11) + 1 = 5 along y
  for (const auto& q : tiny.footprintPoints()) EXPECT_TRUE(std::isfinite(q.x()) && std::isfinite(q.y()));
}

// A 0.6 m cheap lane along x; everything beside it is expensive. A gentle curve keeps the centre line
// on the lane for 2 m but takes the 0.5 m-wide body off it: only the footprint sees that.
TEST(ArcPlanner, FootprintSeesTheBodyLeaveTheLaneWhereTheCentreLineDoesNot) {
  ArcPlannerParams p;
  p.robot_length = 1.1;
  p.robot_width = 0.5;
  p.terrain_samples = 9;  // 0 .. 2 m
  p.terrain_spacing = 0.25;
  const TerrainQuery lane = [](double, double y) { return std::abs(y) <= 0.3 ? 0.0 : 1.0; };
  Arc straight, curve;
  straight.free_length = curve.free_length = 2.0;
  curve.curvature = 0.1;
  for (double s = 0.0; s <= 2.0; s += 0.25) ASSERT_LT(std::abs(curve.poseAt(s).y), 0.3);  // centre on the lane
  p.footprint_step = 0.0;
  const ArcPlanner centre(p);
  EXPECT_NEAR(centre.terrainCost(straight, lane), 0.0, 1e-12);
  EXPECT_NEAR(centre.terrainCost(curve, lane), 0.0, 1e-12);  // blind to the body
  p.footprint_step = 0.25;
  const ArcPlanner body(p);
  EXPECT_NEAR(body.terrainCost(straight, lane), 0.0, 1e-12);
  EXPECT_GT(body.terrainCost(curve, lane), 0.01);
}

// The lane tests' planner: a Spot-sized box, terrain dominant (alpha 0.2), 9 states 0.25 m apart.
static ArcPlannerParams laneParams() {
  ArcPlannerParams p;
  p.robot_length = 1.1;
  p.robot_width = 0.5;
  p.alpha = 0.2;
  p.terrain_weight = 20.0;
  p.terrain_samples = 9;
  p.terrain_spacing = 0.25;
  return p;
}

// How far the body leaves the lane |y| <= half_lane at the arc's states (0 when it stays inside).
static double bodyOut(const ArcPlanner& planner, const Arc& a, double half_lane, int first_state = 0) {
  const ArcPlannerParams& p = planner.params();
  double worst = 0.0;
  for (int i = first_state; i < p.terrain_samples; ++i) {
    const Pose2D q = a.poseAt(std::min(i * p.terrain_spacing, a.free_length));
    for (const auto& f : planner.footprintPoints()) {
      const double y = q.y + std::sin(q.theta) * f.x() + std::cos(q.theta) * f.y();
      worst = std::max(worst, std::abs(y) - half_lane);
    }
  }
  return worst;
}

// Planning with the goal ahead and to the left of a straight cheap lane: the geometric term pulls the
// robot left; with the footprint the chosen arc keeps the body on the lane over the terrain horizon,
// with the centre line only it lets the body out (which is what the footprint is for).
TEST(ArcPlanner, ChosenArcKeepsTheFootprintInsideTheLane) {
  ArcPlannerParams p = laneParams();
  const double half_lane = 0.4;
  const TerrainQuery lane = [half_lane](double, double y) { return std::abs(y) <= half_lane ? 0.0 : 1.0; };
  const Eigen::Vector2d goal(6.0, 2.0);
  p.footprint_step = 0.25;
  const ArcPlanner body(p);
  const PlanResult rb = body.plan(goal, {}, lane, 0.5);
  ASSERT_GE(rb.best, 0);
  EXPECT_LE(bodyOut(body, rb.arcs[rb.best], half_lane), 1e-9);
  p.footprint_step = 0.0;
  const ArcPlanner centre(p);
  const PlanResult rc = centre.plan(goal, {}, lane, 0.5);
  ASSERT_GE(rc.best, 0);
  EXPECT_GT(bodyOut(body, rc.arcs[rc.best], half_lane), 0.02);
  EXPECT_GT(rc.arcs[rc.best].curvature, rb.arcs[rb.best].curvature);
}

// A 0.8 m cheap lane as the costmap nodelet publishes it in the dense mode (~costmap/stride_px 16:
// 0.125 m cells starting 0.1875 m inside the BEV): the footprint cost reads the finer grid and holds
// the body to the lane, where the goal alone (alpha 1) would take it off.
TEST(ArcPlanner, TheFootprintCostReadsTheDenseCostmapsFinerCells) {
  ArcPlannerParams p = laneParams();
  p.footprint_step = 0.125;
  const double half_lane = 0.4;
  const CostmapTiler dense(BevSpec{128.0, 0.0, 5.0, 2.5}, TilerParams{64, 0.5, 16});
  const TerrainCostmap cells = dense.assemble(TileBatch{}, {});
  const TerrainCostmap m = sterling::test::everyCell(dense, [&](int k) {
    double x, y;
    cells.cellCentre(k / dense.cols(), k % dense.cols(), x, y);
    return std::abs(y) < half_lane ? 0.0f : 1.0f;
  });
  ASSERT_DOUBLE_EQ(m.cell_m, 0.125);
  const TerrainQuery terrain = [&](double x, double y) {
    const float c = m.at(x, y);
    return c < 0.0f ? 1.0 : static_cast<double>(c);
  };
  const Eigen::Vector2d goal(6.0, 2.0);
  const ArcPlanner with_terrain(p);
  const PlanResult r = with_terrain.plan(goal, {}, terrain, 0.5);
  ASSERT_GE(r.best, 0);
  // From state 1 on (at state 0 the body's rear is under the robot, where no camera cell lies).
  EXPECT_LE(bodyOut(with_terrain, r.arcs[r.best], half_lane, 1), 0.0625 + 1e-9) << "within half a dense cell";
  p.alpha = 1.0;
  const ArcPlanner goal_only(p);
  const PlanResult g = goal_only.plan(goal, {}, terrain, 0.5);
  ASSERT_GE(g.best, 0);
  EXPECT_GT(bodyOut(goal_only, g.arcs[g.best], half_lane, 1), 0.2);
}

TEST(ArcPlanner, CommandsStayWithinTheLimitsWhateverTheMeasuredSpeed) {
  ArcPlannerParams p = params();
  p.max_speed = 1.0;
  const ArcPlanner planner(p);
  for (double v : {0.0, 0.99, 1.0, 1.5, 49.5, 1e3, 1e9, std::numeric_limits<double>::infinity(),
                   std::numeric_limits<double>::quiet_NaN(), -5.0}) {
    for (double d : {0.0, 0.5, 5.0, 1e6}) {
      const double s = planner.timeOptimalSpeed(v, d);
      EXPECT_GE(s, 0.0) << v << " " << d;
      EXPECT_LE(s, p.max_speed) << v << " " << d;
    }
    const PlanResult r = planner.plan(Eigen::Vector2d(5.0, 1.0), {}, nullptr, v);
    EXPECT_GE(r.speed, 0.0) << v;
    EXPECT_LE(r.speed, p.max_speed) << v;
  }
}

TEST(ArcPlanner, NoFreeArcMeansBraking) {
  ArcPlannerParams p = params();
  p.num_arcs = 5;
  std::vector<Eigen::Vector2d> ring;
  for (int i = 0; i < 360; ++i) ring.emplace_back(0.32 * std::cos(i * M_PI / 180), 0.32 * std::sin(i * M_PI / 180));
  const PlanResult r = ArcPlanner(p).plan(Eigen::Vector2d(3, 0), ring, nullptr, 0.4);
  EXPECT_EQ(r.best, -1);
  EXPECT_NEAR(r.speed, 0.4 - p.max_decel * p.dt, 1e-12);
}

TEST(ArcPlanner, TimeOptimalProfileAcceleratesCruisesAndStopsAtTheEnd) {
  ArcPlannerParams p = params();
  p.max_speed = 1.0;
  p.max_accel = 0.5;
  p.max_decel = 0.5;
  p.dt = 0.05;
  p.latency = 0.0;
  const ArcPlanner planner(p);
  // Follow a 4 m arc from rest: the profile must reach max speed, never overshoot the end, and stop.
  double v = 0.0, s = 0.0, vmax = 0.0;
  int steps = 0;
  while (steps < 2000) {
    const double nv = planner.timeOptimalSpeed(v, 4.0 - s);
    EXPECT_LE(nv - v, p.max_accel * p.dt + 1e-12);
    EXPECT_GE(nv - v, -p.max_decel * p.dt - 1e-12);
    s += 0.5 * (v + nv) * p.dt;
    v = nv;
    vmax = std::max(vmax, v);
    ++steps;
    if (v == 0.0 && s > 0.1) break;
  }
  EXPECT_NEAR(vmax, 1.0, 1e-9);
  EXPECT_LE(s, 4.0 + 1e-6);
  EXPECT_GT(s, 3.8);
  EXPECT_EQ(v, 0.0);
  // Too close to stop from speed: decelerate.
  EXPECT_NEAR(planner.timeOptimalSpeed(1.0, 0.5), 1.0 - p.max_decel * p.dt, 1e-12);
}

TEST(ArcPlanner, RejectsBadParameters) {
  ArcPlannerParams p;
  p.alpha = 1.5;
  EXPECT_THROW(ArcPlanner{p}, std::invalid_argument);
  p = ArcPlannerParams{};
  p.gamma = 0.0;
  EXPECT_THROW(ArcPlanner{p}, std::invalid_argument);
  p = ArcPlannerParams{};
  p.num_arcs = 0;
  EXPECT_THROW(ArcPlanner{p}, std::invalid_argument);
  p = ArcPlannerParams{};
  p.max_decel = -1.0;
  EXPECT_THROW(ArcPlanner{p}, std::invalid_argument);
}

TEST(ArcPlanner, AHugeUnseenCostIsRefusedAndTheLargestAcceptedStillChoosesAnArc) {
  // Found by review: unseen_cost 1e307 passed ("finite") and made every arc that saw past the
  // costmap cost inf: with 31 free arcs none was chosen and the robot braked.
  ArcPlannerParams p = params();
  p.unseen_cost = 1e307;
  EXPECT_THROW(ArcPlanner{p}, std::invalid_argument);
  p.unseen_cost = 100.0;
  p.terrain_weight = 100000.0;  // both at their bounds, and every footprint point unseen
  const TerrainQuery unseen = [](double, double) { return std::numeric_limits<double>::quiet_NaN(); };
  for (double alpha : {0.0, 0.5, 1.0}) {
    p.alpha = alpha;
    const PlanResult r = ArcPlanner(p).plan(Eigen::Vector2d(3, 0), {}, unseen, 0.5);
    ASSERT_GE(r.best, 0) << "alpha " << alpha;
    EXPECT_TRUE(std::isfinite(r.arcs[static_cast<std::size_t>(r.best)].j)) << "alpha " << alpha;
    EXPECT_GT(r.speed, 0.0);
  }
}

TEST(ArcPlanner, AnUnknownSpeedWithNoFreeArcStillBrakesWithinTheLimits) {
  // Found by fuzzing: a NaN measured speed went through the braking clamp as NaN (+inf as max_speed).
  ArcPlannerParams p = params();
  p.num_arcs = 5;
  std::vector<Eigen::Vector2d> ring;
  for (int i = 0; i < 360; ++i) ring.emplace_back(0.32 * std::cos(i * M_PI / 180), 0.32 * std::sin(i * M_PI / 180));
  for (double v : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    const PlanResult r = ArcPlanner(p).plan(Eigen::Vector2d(3, 0), ring, nullptr, v);
    EXPECT_EQ(r.best, -1);
    EXPECT_NEAR(r.speed, p.max_speed - p.max_decel * p.dt, 1e-12) << v;
    EXPECT_EQ(r.yaw_rate, 0.0);
  }
}

TEST(ArcPlanner, FootprintGridIsBounded) {
  // Found by fuzzing: footprint_step = 1e-300 overflowed the int point count (1e-5 asked for 1e10 points).
  ArcPlannerParams p;
  p.footprint_step = 1e-300;
  EXPECT_THROW(ArcPlanner{p}, std::invalid_argument);
  p.footprint_step = p.robot_length / 101.0;
  EXPECT_THROW(ArcPlanner{p}, std::invalid_argument);
  p.footprint_step = p.robot_length / 100.0;  // 1.1 m x 0.5 m: 101 x 47 points
  EXPECT_EQ(ArcPlanner(p).footprintPoints().size(), 101u * 47u);
  p.footprint_step = 0.0;  // centre point only
  EXPECT_EQ(ArcPlanner(p).footprintPoints().size(), 1u);
}

namespace {

// The free path and clearance of one arc with every point tested at every state: the planner's
// definition, without the ObstacleGrid that makes it fast (the two must agree to the last bit).
void bruteForceGeometry(const ArcPlannerParams& p, const Arc& empty, const std::vector<Eigen::Vector2d>& obstacles,
                        double& free_length, double& clearance) {
  const double half_l = 0.5 * p.robot_length + p.obstacle_margin, half_w = 0.5 * p.robot_width + p.obstacle_margin;
  const double raw_l = 0.5 * p.robot_length, raw_w = 0.5 * p.robot_width;
  free_length = empty.length;
  const int steps = std::max(1, static_cast<int>(std::ceil(empty.length / p.collision_step)));
  for (int i = 0; i <= steps; ++i) {
    const double s = empty.length * i / steps;
    const Pose2D q = empty.poseAt(s);
    const double c = std::cos(q.theta), sn = std::sin(q.theta);
    bool hit = false;
    for (const auto& o : obstacles) {
      const double dx = o.x() - q.x, dy = o.y() - q.y;
      hit = hit || (std::abs(c * dx + sn * dy) <= half_l && std::abs(-sn * dx + c * dy) <= half_w);
    }
    if (hit) {
      free_length = std::max(0.0, s - p.collision_step);
      break;
    }
  }
  clearance = p.max_clearance;
  const double clear_len = p.clearance_fraction * free_length;
  const int csteps = std::max(1, static_cast<int>(std::ceil(clear_len / (5.0 * p.collision_step))));
  for (int i = 0; i <= csteps; ++i) {
    const Pose2D q = empty.poseAt(clear_len * i / csteps);
    const double c = std::cos(q.theta), sn = std::sin(q.theta);
    for (const auto& o : obstacles) {
      const double dx = o.x() - q.x, dy = o.y() - q.y;
      const double lx = c * dx + sn * dy, ly = -sn * dx + c * dy;
      clearance = std::min(clearance, std::hypot(std::max(std::abs(lx) - raw_l, 0.0), std::max(std::abs(ly) - raw_w, 0.0)));
    }
  }
}

}  // namespace

// plan() buckets the scan (ObstacleGrid) so a 20000-point cloud fits the control period; every arc's
// free path and clearance (and so its cost) must be what testing every point at every state gives,
// with the product's parameters and with the largest reach validate() allows (coarse cells, no
// margin), on scenes that include points on the grid's cell boundaries and on its radius.
TEST(ArcPlanner, BucketedObstaclesGiveTheArcsOfTheFullScan) {
  ArcPlannerParams far;
  far.max_free_path_length = 50.0;
  far.obstacle_margin = 0.0;
  far.max_clearance = 10.0;
  for (const ArcPlannerParams& p : {ArcPlannerParams{}, far}) {
    const ArcPlanner planner(p);
    const double scale = p.max_free_path_length / 6.0;  // scenes stretched to the arcs' reach
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0), n(-0.03, 0.03);
    std::vector<std::vector<Eigen::Vector2d>> scenes(5);
    for (int i = 0; i < 4000; ++i) scenes[0].emplace_back(8.0 * scale * u(rng), (i % 2 ? 1.0 : -1.0) + n(rng));  // corridor
    for (int i = 0; i < 3000; ++i) {  // scattered, some on the robot's path
      const double r = 0.5 + 7.0 * scale * std::sqrt(u(rng)), a = 2.0 * M_PI * u(rng);
      scenes[1].emplace_back(r * std::cos(a), r * std::sin(a));
    }
    for (int i = 0; i < 2000; ++i) {  // a ring 3 m away with a gap ahead
      const double a = -2.5 + 5.0 * u(rng);
      if (std::abs(a) > 0.25) scenes[2].emplace_back((3.0 + n(rng)) * std::cos(a), (3.0 + n(rng)) * std::sin(a));
    }
    // On the cell boundaries of the grid plan() builds for this many points, and on its radius.
    const ObstacleGrid grid = planner.obstacleGrid(std::vector<Eigen::Vector2d>(1000, Eigen::Vector2d::Zero()));
    for (int i = 0; i < 1000; ++i) {
      const int kx = static_cast<int>(u(rng) * 2.0 * grid.radius() / grid.cell());
      const double y = i % 3 ? -1.5 + 3.0 * u(rng) : -grid.radius() + std::round(u(rng) * 2.0 * grid.radius() / grid.cell()) * grid.cell();
      scenes[3].emplace_back(-grid.radius() + kx * grid.cell(), y);
    }
    for (int i = 0; i < 8; ++i) scenes[3].emplace_back(grid.radius() * std::cos(i * M_PI / 4), grid.radius() * std::sin(i * M_PI / 4));
    scenes[4] = {{0.9, 0.05}, {2.0, -0.4}, {400.0, 0.0}, {1.0, std::numeric_limits<double>::quiet_NaN()}};  // sparse
    for (const double speed : {0.0, 0.9}) {
      for (std::size_t sc = 0; sc < scenes.size(); ++sc) {
        const Eigen::Vector2d goal(6.0 * scale, 1.0);
        const PlanResult r = planner.plan(goal, scenes[sc], {}, speed);
        ASSERT_EQ(r.arcs.size(), static_cast<std::size_t>(p.num_arcs));
        std::vector<Eigen::Vector2d> finite;
        for (const auto& o : scenes[sc])
          if (o.allFinite()) finite.push_back(o);
        int blocked = 0;
        for (const Arc& a : r.arcs) {
          const Arc empty = planner.evaluateGeometry(a.curvature, goal, std::vector<Eigen::Vector2d>{}, speed);
          double free_length = 0.0, clearance = 0.0;
          bruteForceGeometry(p, empty, finite, free_length, clearance);
          EXPECT_EQ(a.free_length, free_length) << "scene " << sc << " curvature " << a.curvature << " reach " << scale;
          EXPECT_EQ(a.clearance, clearance) << "scene " << sc << " curvature " << a.curvature << " reach " << scale;
          blocked += a.free_length < a.length;
        }
        if (sc < 4) EXPECT_GT(blocked, 0) << "scene " << sc << " must cut some arcs short to test anything";
      }
    }
  }
}
