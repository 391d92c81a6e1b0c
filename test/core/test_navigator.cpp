// core::Navigator: the planner nodelet's decisions (and the benchmark's), without ROS.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "sterling/core/navigator.hpp"

using namespace sterling::core;

namespace {

NavigatorParams geometric() {
  NavigatorParams p;
  p.use_terrain = false;
  return p;
}

// A uniform 0-cost OccupancyGrid of 10 x 10 cells of 0.5 m in front of base_link.
InputReport cheapGrid(Navigator& nav, double stamp, double now, int8_t value = 0) {
  std::vector<int8_t> cells(100, value);
  return nav.costmapFromOccupancy(Pose2D{0.0, -2.5, 0.0}, false, 0.5, 10, 10, cells.data(), cells.size(), stamp, now);
}

std::vector<Eigen::Vector2d> wall(double x) {
  std::vector<Eigen::Vector2d> w;
  for (int i = -20; i <= 20; ++i) w.emplace_back(x, 0.05 * i);
  return w;
}

}  // namespace

TEST(Navigator, WaitsForGoalOdometryAndCostmapThenDrives) {
  Navigator nav;  // terrain mode
  EXPECT_EQ(nav.step(10.0).status, NavStatus::kWaitingForGoal);
  ASSERT_TRUE(nav.setGoal(Eigen::Vector2d(5.0, 0.0)).accepted());
  EXPECT_EQ(nav.step(10.0).status, NavStatus::kWaitingForOdometry);
  ASSERT_TRUE(nav.odometry(10.0, Pose2D{}, 0.0, 10.0).accepted());
  NavCommand c = nav.step(10.0);
  EXPECT_EQ(c.status, NavStatus::kWaitingForCostmap);
  EXPECT_EQ(c.linear, 0.0);
  ASSERT_TRUE(cheapGrid(nav, 10.0, 10.0).accepted());
  c = nav.step(10.0);
  EXPECT_EQ(c.status, NavStatus::kDriving);
  EXPECT_GT(c.linear, 0.0);
}

TEST(Navigator, GoalReachedWithinToleranceThenWaits) {
  NavigatorParams p = geometric();
  p.goal_tolerance = 0.5;
  Navigator nav(p);
  nav.setGoal(Eigen::Vector2d(3.0, 4.0));
  nav.odometry(1.0, Pose2D{3.0, 3.6, 0.3}, 0.2, 1.0);
  EXPECT_EQ(nav.step(1.0).status, NavStatus::kGoalReached);
  EXPECT_FALSE(nav.hasGoal());
  EXPECT_EQ(nav.step(1.05).status, NavStatus::kWaitingForGoal);
}

TEST(Navigator, StalenessIsJudgedAgainstTheClockAndFutureStampsAreRefused) {
  Navigator nav(geometric());
  nav.setGoal(Eigen::Vector2d(5.0, 0.0));
  // One odometry stamped an hour ahead must not keep the robot driving when odometry stops.
  const InputReport future = nav.odometry(3600.0 + 10.0, Pose2D{}, 0.5, 10.0);
  EXPECT_EQ(future.result, InputResult::kFuture);
  EXPECT_NE(future.message.find("ahead of the clock"), std::string::npos) << future.message;
  ASSERT_TRUE(nav.odometry(10.0, Pose2D{}, 0.5, 10.0).accepted());
  EXPECT_EQ(nav.step(10.1).status, NavStatus::kDriving);
  const NavCommand stale = nav.step(10.0 + 0.6);  // odom_timeout 0.5 s
  EXPECT_EQ(stale.status, NavStatus::kStaleOdometry);
  EXPECT_EQ(stale.linear, 0.0);
  EXPECT_EQ(stale.angular, 0.0);
  // Zero and old stamps are stale on arrival.
  EXPECT_EQ(nav.odometry(0.0, Pose2D{}, 0.5, 10.7).result, InputResult::kStale);
  EXPECT_EQ(nav.odometry(9.0, Pose2D{}, 0.5, 10.7).result, InputResult::kStale);
}

TEST(Navigator, FutureCostmapCannotDisableTheCostmapTimeout) {
  Navigator nav;
  nav.setGoal(Eigen::Vector2d(5.0, 0.0));
  nav.odometry(20.0, Pose2D{}, 0.0, 20.0);
  EXPECT_EQ(cheapGrid(nav, 20.0 + 3600.0, 20.0).result, InputResult::kFuture);
  ASSERT_TRUE(cheapGrid(nav, 20.0, 20.0).accepted());
  nav.odometry(21.1, Pose2D{}, 0.0, 21.1);
  EXPECT_EQ(nav.step(21.1).status, NavStatus::kStaleCostmap);  // costmap_timeout 1 s
  EXPECT_EQ(nav.step(21.1).linear, 0.0);
}

TEST(Navigator, CommandsAreClampedAndImplausibleSpeedsRefused) {
  NavigatorParams p = geometric();
  p.planner.max_speed = 0.8;
  p.planner.max_yaw_rate = 0.7;
  Navigator nav(p);
  nav.setGoal(Eigen::Vector2d(2.0, 3.0));
  for (double v : {0.0, 0.8, 5.0, 49.0}) {
    ASSERT_TRUE(nav.odometry(1.0, Pose2D{}, v, 1.0).accepted()) << v;
    const NavCommand c = nav.step(1.0);
    EXPECT_LE(c.linear, 0.8) << v;
    EXPECT_GE(c.linear, 0.0) << v;
    EXPECT_LE(std::abs(c.angular), 0.7) << v;
  }
  EXPECT_EQ(nav.odometry(1.01, Pose2D{}, 1e9, 1.01).result, InputResult::kInvalid);
  EXPECT_EQ(nav.odometry(1.01, Pose2D{}, std::numeric_limits<double>::quiet_NaN(), 1.01).result, InputResult::kInvalid);
}

TEST(Navigator, ImplausiblyFarGoalsAreRefusedAndTheEarlierGoalKept) {
  // A goal at 1e16 m left every arc's cost equal to double precision: the planner took arc 0.
  Navigator nav(geometric());
  ASSERT_TRUE(nav.setGoal(Eigen::Vector2d(2.0, 3.0)).accepted());
  for (const Eigen::Vector2d& far : {Eigen::Vector2d(1e16, 0.0), Eigen::Vector2d(0.0, -2e8)}) {
    const InputReport r = nav.setGoal(far);
    EXPECT_EQ(r.result, InputResult::kInvalid);
    EXPECT_NE(r.message.find("is not plausible"), std::string::npos) << r.message;
  }
  EXPECT_TRUE(nav.setGoal(Eigen::Vector2d(4.4e6, 9.9e6)).accepted());  // a UTM-sized odom frame is fine
  EXPECT_TRUE(nav.hasGoal());
}

TEST(Navigator, ZeroAndNonUnitQuaternionsAreRefused) {
  Navigator nav(geometric());
  EXPECT_EQ(nav.odometry(1.0, 0, 0, 0, 0, 0, 0, 0.0, 1.0).result, InputResult::kInvalid);
  EXPECT_EQ(nav.odometry(1.0, 0, 0, 2, 0, 0, 0, 0.0, 1.0).result, InputResult::kInvalid);
  EXPECT_FALSE(nav.hasOdometry());
  const double h = 0.5 * M_PI / 2;  // yaw 90 deg
  ASSERT_TRUE(nav.odometry(1.0, 1, 2, std::cos(h), 0, 0, std::sin(h), 0.0, 1.0).accepted());
  EXPECT_NEAR(nav.pose().theta, M_PI / 2, 1e-12);
}

TEST(Navigator, ObstaclesAreKeptInOdomAndExpire) {
  NavigatorParams p = geometric();
  p.obstacle_memory = 1.0;
  p.odom_timeout = 5.0;
  Navigator nav(p);
  nav.setGoal(Eigen::Vector2d(6.0, 0.0));
  nav.odometry(1.0, Pose2D{}, 0.0, 1.0);
  ASSERT_TRUE(nav.obstaclesInBase(1.0, wall(1.2), 1.0).accepted());
  NavCommand c = nav.step(1.0);
  ASSERT_TRUE(c.planned);
  const Arc& straight = c.plan.arcs[c.plan.arcs.size() / 2];
  EXPECT_LT(straight.free_length, 0.7);  // the wall, 1.2 m ahead, minus the inflated half length
  // The robot moves 0.5 m forward: the wall stays where it was in odom (0.7 m ahead now).
  nav.odometry(1.5, Pose2D{0.5, 0.0, 0.0}, 0.0, 1.5);
  c = nav.step(1.5);
  EXPECT_LT(c.plan.arcs[c.plan.arcs.size() / 2].free_length, 0.2);
  // A silent scanner: after obstacle_memory the wall is forgotten.
  nav.odometry(2.1, Pose2D{0.5, 0.0, 0.0}, 0.0, 2.1);
  c = nav.step(2.1);
  EXPECT_EQ(nav.obstacles(), 0u);
  EXPECT_GT(c.plan.arcs[c.plan.arcs.size() / 2].free_length, 5.0);
}

TEST(Navigator, NoFreeArcStops) {
  Navigator nav(geometric());
  nav.setGoal(Eigen::Vector2d(6.0, 0.0));
  nav.odometry(1.0, Pose2D{}, 0.3, 1.0);
  std::vector<Eigen::Vector2d> ring;
  for (int i = 0; i < 360; ++i) ring.emplace_back(0.6 * std::cos(i * M_PI / 180), 0.6 * std::sin(i * M_PI / 180));
  nav.obstaclesInBase(1.0, ring, 1.0);
  const NavCommand c = nav.step(1.0);
  EXPECT_EQ(c.status, NavStatus::kNoFreeArc);
  EXPECT_EQ(c.linear, 0.0);
}

TEST(Navigator, TimeJumpingBackClearsTheBuffersAndThePipelineResumes) {
  Navigator nav;
  nav.setGoal(Eigen::Vector2d(5.0, 0.0));
  nav.odometry(100.0, Pose2D{}, 0.0, 100.0);
  cheapGrid(nav, 100.0, 100.0);
  EXPECT_EQ(nav.step(100.0).status, NavStatus::kDriving);
  // A looping bag: the clock restarts at 5 s.
  const InputReport r = nav.odometry(5.0, Pose2D{}, 0.0, 5.0);
  EXPECT_EQ(r.result, InputResult::kTimeJump);
  EXPECT_EQ(nav.costmaps(), 0u);
  EXPECT_EQ(nav.step(5.0).status, NavStatus::kWaitingForCostmap);
  ASSERT_TRUE(cheapGrid(nav, 5.0, 5.0).accepted());
  EXPECT_EQ(nav.step(5.0).status, NavStatus::kDriving);
  EXPECT_TRUE(nav.hasGoal());
}

TEST(Navigator, CostmapsAreCheckedAndPlacedWithTheOdometryAtTheirStamp) {
  Navigator nav;
  nav.odometry(1.0, Pose2D{0.0, 0.0, 0.0}, 1.0, 1.0);
  nav.odometry(1.1, Pose2D{0.1, 0.0, 0.0}, 1.0, 1.1);
  std::vector<int8_t> cells(4, 0);
  EXPECT_EQ(nav.costmapFromOccupancy(Pose2D{}, false, 0.5, 2, 3, cells.data(), cells.size(), 1.1, 1.1).result,
            InputResult::kInvalid);  // 4 cells for 2 x 3
  cells.assign(4, 120);
  EXPECT_EQ(nav.costmapFromOccupancy(Pose2D{}, false, 0.5, 2, 2, cells.data(), cells.size(), 1.1, 1.1).result,
            InputResult::kInvalid);  // > 100
  std::vector<int8_t> huge(3000u * 3000u, 0);
  EXPECT_EQ(nav.costmapFromOccupancy(Pose2D{}, false, 0.1, 3000, 3000, huge.data(), huge.size(), 1.1, 1.1).result,
            InputResult::kTooLarge);
  cells.assign(4, 50);
  EXPECT_EQ(nav.costmapFromOccupancy(Pose2D{}, false, 0.5, 2, 2, cells.data(), cells.size(), 5.0, 1.1).result,
            InputResult::kFuture);
  // A grid older than the odometry history cannot be placed.
  EXPECT_EQ(nav.costmapFromOccupancy(Pose2D{}, false, 0.5, 2, 2, cells.data(), cells.size(), 0.9, 1.1).result,
            InputResult::kNoPose);
  EXPECT_EQ(nav.costmaps(), 0u);
  // A 1 x 1 grid of cost 0.4 at base_link (0, 0) .. (0.5, 0.5) when the robot was at x = 0.05 (t = 1.05).
  std::vector<int8_t> one(1, 40);
  ASSERT_TRUE(nav.costmapFromOccupancy(Pose2D{}, false, 0.5, 1, 1, one.data(), 1, 1.05, 1.1).accepted());
  // Now (x = 0.1) that cell covers base_link x in [-0.05, 0.45).
  EXPECT_NEAR(nav.costAtBase(-0.04, 0.1), 0.4, 1e-6);
  EXPECT_LT(nav.costAtBase(-0.06, 0.1), 0.0);
  EXPECT_NEAR(nav.costAtBase(0.44, 0.1), 0.4, 1e-6);
  EXPECT_LT(nav.costAtBase(0.46, 0.1), 0.0);
  // An older grid than the newest is refused (kept the newest).
  EXPECT_EQ(nav.costmapFromOccupancy(Pose2D{}, false, 0.5, 1, 1, one.data(), 1, 1.0, 1.1).result,
            InputResult::kOutOfOrder);
}

TEST(Navigator, ParamsVisitEveryFieldOnceAndValidate) {
  NavigatorParams p;
  int count = 0;
  visitNavigatorFields(p, [&](const char*, auto&) { ++count; });
  EXPECT_EQ(count, 41);
  p.planner.alpha = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = NavigatorParams{};
  p.obstacle_memory = 0.0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  Navigator nav;
  ArcPlannerParams bad = nav.params().planner;
  bad.alpha = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(nav.setPlannerParams(bad), std::invalid_argument);
  EXPECT_EQ(nav.params().planner.alpha, ArcPlannerParams{}.alpha);
}

TEST(Navigator, GoalOutsideTheFieldOfViewIsTurnedToInPlace) {
  NavigatorParams p = geometric();
  Navigator nav(p);
  const double dt = p.planner.dt;
  // Driving to a goal ahead until the command is well above turn_in_place_speed (the robot
  // follows its commands: odometry reads the last one).
  nav.setGoal(Eigen::Vector2d(50.0, 0.0));
  double t = 1.0, last = 0.0;
  NavCommand c;
  for (int k = 0; k < 40; ++k, t += dt) {
    ASSERT_TRUE(nav.odometry(t, Pose2D{}, last, t).accepted());
    c = nav.step(t);
    last = c.linear;
  }
  ASSERT_GT(last, 0.5);
  nav.setGoal(Eigen::Vector2d(-3.0, 1.0));  // behind and to the left
  // Faster than turn_in_place_speed: brake first (from the last command, by max_decel * dt a
  // period), no rotation yet, then rotate towards the goal (left, positive yaw rate) in place.
  int braking = 0;
  for (; braking < 100; ++braking, t += dt) {
    ASSERT_TRUE(nav.odometry(t, Pose2D{}, last, t).accepted());
    c = nav.step(t);
    EXPECT_EQ(c.status, NavStatus::kTurningInPlace);
    EXPECT_FALSE(c.planned);
    if (c.angular != 0.0) break;
    EXPECT_NEAR(c.linear, std::max(0.0, last - p.planner.max_decel * dt), 1e-12);
    last = c.linear;
  }
  EXPECT_GT(braking, 0);
  EXPECT_LE(braking, std::ceil((0.5 + p.planner.max_accel * dt - p.turn_in_place_speed) / (p.planner.max_decel * dt)) + 40);
  EXPECT_EQ(c.linear, 0.0);
  EXPECT_DOUBLE_EQ(c.angular, p.planner.max_yaw_rate);
  // The same goal to the right: negative yaw rate.
  nav.setGoal(Eigen::Vector2d(-3.0, -1.0));
  EXPECT_DOUBLE_EQ(nav.step(t).angular, -p.planner.max_yaw_rate);
  // Facing it (within turn_in_place_angle, 75 deg): the arcs drive again.
  t += dt;
  ASSERT_TRUE(nav.odometry(t, Pose2D{0.0, 0.0, -2.9}, 0.05, t).accepted());
  c = nav.step(t);
  EXPECT_EQ(c.status, NavStatus::kDriving);
  EXPECT_TRUE(c.planned);
  // Just inside / outside the field of view.
  t += dt;
  nav.setGoal(Eigen::Vector2d(0.0, 0.0));
  ASSERT_TRUE(nav.odometry(t, Pose2D{}, 0.0, t).accepted());
  const double a = p.turn_in_place_angle;
  nav.setGoal(Eigen::Vector2d(5.0 * std::cos(a - 0.05), 5.0 * std::sin(a - 0.05)));
  EXPECT_EQ(nav.step(t).status, NavStatus::kDriving);
  nav.setGoal(Eigen::Vector2d(5.0 * std::cos(a + 0.05), 5.0 * std::sin(a + 0.05)));
  EXPECT_EQ(nav.step(t).status, NavStatus::kTurningInPlace);
  // pi disables it.
  p.turn_in_place_angle = M_PI;
  Navigator never(p);
  never.setGoal(Eigen::Vector2d(-3.0, 0.5));
  ASSERT_TRUE(never.odometry(1.0, Pose2D{}, 0.0, 1.0).accepted());
  EXPECT_NE(never.step(1.0).status, NavStatus::kTurningInPlace);
  p.turn_in_place_angle = 0.0;
  EXPECT_THROW(Navigator bad(p), std::invalid_argument);
}

namespace {

// A straight drive toward a far goal: the robot follows each command exactly (a perfect velocity
// controller) and its odometry reports `scale` x the true speed. Returns the true speed after
// `periods` control periods.
double speedAfter(bool from_odometry, double scale, int periods) {
  NavigatorParams p = geometric();
  p.speed_from_odometry = from_odometry;
  Navigator nav(p);
  nav.setGoal(Eigen::Vector2d(1000.0, 0.0));
  const double dt = p.planner.dt;
  double x = 0.0, v = 0.0, t = 1.0;
  for (int k = 0; k < periods; ++k, t += dt) {
    EXPECT_TRUE(nav.odometry(t, Pose2D{scale * x, 0.0, 0.0}, scale * v, t).accepted());
    const NavCommand c = nav.step(t);
    EXPECT_EQ(c.status, NavStatus::kDriving);
    v = c.linear;
    x += v * dt;
  }
  return v;
}

}  // namespace

TEST(Navigator, OdometryScaleErrorDoesNotCapTheSpeed) {
  const NavigatorParams p;
  const double cruise = p.planner.max_speed;
  // As graph_navigation, the control starts from the last command: 4.5 % low odometry (a leg
  // odometry's scale error, simulator seed 1 of the trail) still reaches the speed limit ...
  EXPECT_NEAR(speedAfter(false, 0.955, 400), cruise, 1e-9);
  EXPECT_NEAR(speedAfter(false, 1.05, 400), cruise, 1e-9);
  // ... where starting from the odometry's speed settles at max_accel * dt / (1 - s).
  const double settled = p.planner.max_accel * p.planner.dt / (1.0 - 0.955);
  ASSERT_LT(settled, 0.6 * cruise);
  EXPECT_NEAR(speedAfter(true, 0.955, 400), settled, 0.01);
  EXPECT_NEAR(speedAfter(true, 1.0, 400), cruise, 1e-9);  // exact odometry: both the same
}

TEST(Navigator, ARobotHeldMeanwhileIsNotBelievedAtFullSpeed) {
  // Driven to full speed, then held at 0 by someone else (an operator, a mux) while the navigator
  // keeps commanding: its start speed is bounded by odometry + max_accel * odom_timeout, so the
  // command stays near a restart from standstill instead of max_speed.
  const NavigatorParams p = geometric();
  Navigator nav(p);
  nav.setGoal(Eigen::Vector2d(1000.0, 0.0));
  double t = 1.0;
  for (int k = 0; k < 200; ++k, t += p.planner.dt) {
    nav.odometry(t, Pose2D{}, k < 100 ? p.planner.max_speed : 0.0, t);
    nav.step(t);
  }
  EXPECT_LE(nav.startSpeed(), p.planner.max_accel * p.odom_timeout + 1e-9);
  EXPECT_LE(nav.step(t).linear, p.planner.max_accel * (p.odom_timeout + p.planner.dt) + 1e-9);
  // A stop is remembered: after the goal is reached the next drive starts from 0.
  nav.setGoal(Eigen::Vector2d(0.1, 0.0));
  EXPECT_EQ(nav.step(t).status, NavStatus::kGoalReached);
  EXPECT_EQ(nav.startSpeed(), 0.0);
}

TEST(Navigator, TurningInPlaceNeverCommandsMoreThanTheLastCommand) {
  // The odometry says 0.9 m/s (pushed, coasting, or another controller's doing), the last command
  // was 0 and the goal is behind: the command stays 0 (it was 0.875 m/s, braking from the
  // odometry's speed, a forward command no collision check had passed), and the rotation waits
  // until the odometry says the robot is slow.
  NavigatorParams p = geometric();
  Navigator nav(p);
  nav.setGoal(Eigen::Vector2d(-3.0, 0.0));
  ASSERT_TRUE(nav.odometry(1.0, Pose2D{}, 0.9, 1.0).accepted());
  ASSERT_TRUE(nav.obstaclesInBase(1.0, wall(1.0), 1.0).accepted());  // outside the disc a turn sweeps
  NavCommand c = nav.step(1.0);
  EXPECT_EQ(c.status, NavStatus::kTurningInPlace);
  EXPECT_EQ(c.linear, 0.0);
  EXPECT_EQ(c.angular, 0.0);
  ASSERT_TRUE(nav.odometry(1.05, Pose2D{}, 0.02, 1.05).accepted());
  c = nav.step(1.05);
  EXPECT_EQ(c.linear, 0.0);
  EXPECT_DOUBLE_EQ(std::abs(c.angular), p.planner.max_yaw_rate);
}

TEST(Navigator, AnObstacleInTheDiscATurnSweepsLeavesTheTurnToTheArcs) {
  // Spot's box (1.1 x 0.5 m) plus the 0.15 m margin sweeps a disc of radius hypot(0.7, 0.4) =
  // 0.806 m as it turns in place: a post at 0.75 m beside it would be hit by a corner.
  NavigatorParams p = geometric();
  Navigator nav(p);
  nav.setGoal(Eigen::Vector2d(-3.0, 0.5));
  ASSERT_TRUE(nav.odometry(1.0, Pose2D{}, 0.0, 1.0).accepted());
  const double r = std::hypot(0.5 * p.planner.robot_length + p.planner.obstacle_margin,
                              0.5 * p.planner.robot_width + p.planner.obstacle_margin);
  ASSERT_TRUE(nav.obstaclesInBase(1.0, {Eigen::Vector2d(0.0, -(r - 0.05))}, 1.0).accepted());
  NavCommand c = nav.step(1.0);
  EXPECT_NE(c.status, NavStatus::kTurningInPlace);
  EXPECT_TRUE(c.planned);  // the arcs, whose footprints are checked, decide
  if (c.status == NavStatus::kDriving) {
    EXPECT_GT(c.plan.arcs[static_cast<std::size_t>(c.plan.best)].free_length, 0.0);
  }
  // The same post just outside the disc: the turn in place.
  ASSERT_TRUE(nav.obstaclesInBase(1.05, {Eigen::Vector2d(0.0, -(r + 0.05))}, 1.05).accepted());
  ASSERT_TRUE(nav.odometry(1.05, Pose2D{}, 0.0, 1.05).accepted());
  c = nav.step(1.05);
  EXPECT_EQ(c.status, NavStatus::kTurningInPlace);
  EXPECT_DOUBLE_EQ(c.angular, p.planner.max_yaw_rate);
  // Boxed in (a ring at 0.6 m): no turn, no arc, a stop.
  std::vector<Eigen::Vector2d> ring;
  for (int i = 0; i < 360; ++i) ring.emplace_back(0.6 * std::cos(i * M_PI / 180), 0.6 * std::sin(i * M_PI / 180));
  ASSERT_TRUE(nav.obstaclesInBase(1.1, ring, 1.1).accepted());
  ASSERT_TRUE(nav.odometry(1.1, Pose2D{}, 0.0, 1.1).accepted());
  c = nav.step(1.1);
  EXPECT_EQ(c.status, NavStatus::kNoFreeArc);
  EXPECT_EQ(c.linear, 0.0);
  EXPECT_EQ(c.angular, 0.0);
}

TEST(Navigator, AClockStepBackSmallerThanTheJumpToleranceStopsUntilThePresentReturns) {
  // 0.9 s back (time_jump_tolerance 1 s: nothing is cleared): the newest odometry is from a future
  // the robot is not in, and scans of the present are refused as out of order. It stops (it drove
  // on the old pose), and drives again once odometry newer than the old one comes.
  Navigator nav(geometric());
  nav.setGoal(Eigen::Vector2d(5.0, 0.0));
  ASSERT_TRUE(nav.odometry(10.0, Pose2D{}, 0.0, 10.0).accepted());
  EXPECT_EQ(nav.step(10.0).status, NavStatus::kDriving);
  const NavCommand c = nav.step(9.1);
  EXPECT_EQ(c.status, NavStatus::kStaleOdometry);
  EXPECT_EQ(c.linear, 0.0);
  EXPECT_EQ(nav.odometry(9.15, Pose2D{}, 0.0, 9.15).result, InputResult::kOutOfOrder);
  EXPECT_EQ(nav.step(9.2).status, NavStatus::kStaleOdometry);
  ASSERT_TRUE(nav.odometry(10.05, Pose2D{}, 0.0, 10.05).accepted());
  EXPECT_EQ(nav.step(10.05).status, NavStatus::kDriving);
}

TEST(Navigator, InputsStampedAheadOfTheClockAgeFromTheirArrival) {
  // Within future_tolerance (0.5 s) a stamp ahead is accepted, but it does not stay fresh for
  // odom_timeout + future_tolerance: odometry that arrived at 10.0 is stale after 10.5.
  NavigatorParams p = geometric();
  Navigator nav(p);
  nav.setGoal(Eigen::Vector2d(5.0, 0.0));
  ASSERT_TRUE(nav.odometry(10.4, Pose2D{}, 0.0, 10.0).accepted());
  EXPECT_EQ(nav.step(10.0).status, NavStatus::kDriving);
  EXPECT_EQ(nav.step(10.0 + p.odom_timeout - 0.01).status, NavStatus::kDriving);
  EXPECT_EQ(nav.step(10.0 + p.odom_timeout + 0.01).status, NavStatus::kStaleOdometry);
  // The same for costmaps.
  Navigator terrain;
  terrain.setGoal(Eigen::Vector2d(5.0, 0.0));
  ASSERT_TRUE(terrain.odometry(20.0, Pose2D{}, 0.0, 20.0).accepted());
  std::vector<int8_t> cells(100, 0);
  ASSERT_TRUE(terrain.costmapFromOccupancy(Pose2D{0.0, -2.5, 0.0}, true, 0.5, 10, 10, cells.data(), cells.size(), 20.4, 20.0)
                  .accepted());
  ASSERT_TRUE(terrain.odometry(21.05, Pose2D{}, 0.0, 21.05).accepted());
  EXPECT_EQ(terrain.step(21.05).status, NavStatus::kStaleCostmap);  // costmap_timeout 1 s from 20.0
}

TEST(Navigator, ANonFiniteClockStopsAndDoesNotDisableTheJumpCheck) {
  Navigator nav(geometric());
  nav.setGoal(Eigen::Vector2d(5.0, 0.0));
  ASSERT_TRUE(nav.odometry(100.0, Pose2D{}, 0.5, 100.0).accepted());
  for (double now : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    const NavCommand c = nav.step(now);
    EXPECT_EQ(c.linear, 0.0);
    EXPECT_EQ(c.angular, 0.0);
    EXPECT_EQ(c.status, NavStatus::kStaleOdometry);
  }
  // The clock restarting at 5 s is still seen as a jump back.
  EXPECT_EQ(nav.odometry(5.0, Pose2D{}, 0.0, 5.0).result, InputResult::kTimeJump);
}

TEST(Navigator, ImplausiblyFarOdometryAndCostmapOriginsAreRefused) {
  // As goals: beyond 1e8 m the footprint's offsets vanish in double precision (at 1e16 m a wall
  // 1 m ahead was not seen).
  Navigator nav(geometric());
  const InputReport r = nav.odometry(1.0, Pose2D{1e16, 0.0, M_PI}, 0.0, 1.0);
  EXPECT_EQ(r.result, InputResult::kInvalid);
  EXPECT_NE(r.message.find("not plausible"), std::string::npos) << r.message;
  EXPECT_FALSE(nav.hasOdometry());
  EXPECT_TRUE(nav.odometry(1.0, Pose2D{1e7, -1e7, 0.0}, 0.0, 1.0).accepted());  // UTM-sized is fine
  Navigator terrain;
  std::vector<int8_t> cells(100, 0);
  EXPECT_EQ(terrain.costmapFromOccupancy(Pose2D{0.0, 2e8, 0.0}, true, 0.5, 10, 10, cells.data(), cells.size(), 1.0, 1.0).result,
            InputResult::kInvalid);
  EXPECT_EQ(terrain.costmaps(), 0u);
}

TEST(Navigator, OdometryRepeatingOneStampDoesNotGrowThePoseHistory) {
  Navigator nav(geometric());
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(nav.odometry(5.0, Pose2D{0.001 * k, 0.0, 0.0}, 0.0, 5.0).accepted());
  EXPECT_EQ(nav.poseHistory(), 1u);
  EXPECT_DOUBLE_EQ(nav.pose().x, 0.999);  // the newest reading of that instant
}

TEST(Navigator, APoseIsNotInterpolatedAcrossAnOdometryGap) {
  // Odometry stops at 1 s and resumes at 30 s 60 m away: a scan stamped 29.5 s cannot be placed
  // (it was, on the straight line across the gap, and a wall 1 m ahead was missed).
  NavigatorParams p = geometric();
  p.obstacle_memory = 10.0;
  Navigator nav(p);
  ASSERT_TRUE(nav.odometry(1.0, Pose2D{}, 0.0, 1.0).accepted());
  ASSERT_TRUE(nav.odometry(30.0, Pose2D{60.0, 0.0, 0.0}, 0.0, 30.0).accepted());
  EXPECT_EQ(nav.obstaclesInBase(29.5, wall(1.0), 30.0).result, InputResult::kNoPose);
  // Within odom_timeout of each other the poses still bracket it.
  ASSERT_TRUE(nav.odometry(30.1, Pose2D{60.2, 0.0, 0.0}, 0.0, 30.1).accepted());
  EXPECT_TRUE(nav.obstaclesInBase(30.05, wall(1.0), 30.1).accepted());
}

TEST(Navigator, AScanThatMeasuredNothingKeepsTheObstaclesSeenBefore) {
  // Boxed in, then one scan of nothing but NaN (or ranges below range_min): it says nothing of the
  // world and is refused; the ring stays, the robot stays stopped. A scan of free rays only (+inf,
  // nothing within range_max) does say something and clears them; -inf (too close) is an obstacle.
  Navigator nav(geometric());
  nav.setGoal(Eigen::Vector2d(6.0, 0.0));
  ASSERT_TRUE(nav.odometry(1.0, Pose2D{}, 0.0, 1.0).accepted());
  std::vector<Eigen::Vector2d> ring;
  for (int i = 0; i < 360; ++i) ring.emplace_back(0.6 * std::cos(i * M_PI / 180), 0.6 * std::sin(i * M_PI / 180));
  ASSERT_TRUE(nav.obstaclesInBase(1.0, ring, 1.0).accepted());
  ASSERT_EQ(nav.step(1.0).status, NavStatus::kNoFreeArc);
  const ScanGeometry g{-2.0f, 0.02f, 0.1f, 8.0f};
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (float bad : {nan, 0.0f, 9.0f}) {
    const std::vector<float> ranges(200, bad);
    const InputReport r = nav.scan(1.02, scanToPoints(g, ranges.data(), ranges.size()), 1.02);
    EXPECT_EQ(r.result, InputResult::kInvalid) << bad;
    EXPECT_NE(r.message.find("no usable range"), std::string::npos) << r.message;
    EXPECT_EQ(nav.obstacles(), ring.size());
    EXPECT_EQ(nav.step(1.02).status, NavStatus::kNoFreeArc);
  }
  std::vector<float> blinded(200, -inf);  // an object against the scanner
  ASSERT_TRUE(nav.scan(1.03, scanToPoints(g, blinded.data(), blinded.size()), 1.03).accepted());
  EXPECT_EQ(nav.obstacles(), blinded.size());
  EXPECT_EQ(nav.step(1.03).status, NavStatus::kNoFreeArc);
  const std::vector<float> clear(200, inf);
  ASSERT_TRUE(nav.scan(1.04, scanToPoints(g, clear.data(), clear.size()), 1.04).accepted());
  EXPECT_EQ(nav.obstacles(), 0u);
  EXPECT_EQ(nav.step(1.04).status, NavStatus::kDriving);
}
