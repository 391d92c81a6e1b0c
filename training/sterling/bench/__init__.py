"""`benchmark`: the paper's preference-alignment experiment (Table 1) in closed-loop simulation.

Every trial drives the simulated robot from the environment's start (randomised per trial) to its
goal with the runtime's logic, run in lockstep with the simulator instead of through ROS: the
camera frame is JPEG-compressed and decoded (as the bags and the default transport carry it),
warped by the core's `BevProjector` with the static homography, tiled by the core's
`CostmapTiler`, costed by the exported TorchScript model, quantised to the OccupancyGrid's 0-100,
and planned on by the core's `ArcPlanner` with the robot config's `planner` section, on drifting
odometry. The C++ nodelets run the same core classes; lockstep makes trials reproducible and
independent of the machine's load.

Methods (all learned ones trained once on the same campus data, never per environment):
  geometric   the planner without its terrain term (the nodelet's planner/use_terrain false)
  rca         RCA-like: cost regressed from IMU roughness (ignores the ranking)
  ser         SE-R-like encoder + the ranking's utility
  supervised  encoder + cost head trained on ground-truth labels, costs from the ranking
  sterling    STERLING encoder + the ranking's utility
The demonstration of each trial is the same planner on ground-truth terrain costs (tier i of n ->
i / (n - 1), the linear extrapolation the paper uses for its supervised baseline). A trial succeeds
when the robot reaches the goal and, on every terrain less preferred than the best terrain of the
demonstration's route, drives at most what the demonstration drove there plus `min_traverse` m
(judged per terrain: a corner the demonstration grazed does not allow a method to cross that
terrain wholesale).

Seeds: each seed k of `seeds` trains the learned methods with seed k and draws the trials' starts and
simulator seeds from k, so Table 1 counts len(seeds) x trials trials per cell.

Modules: config (benchmark.yaml, rankings), trial (one lockstep trial and its judging), prepare (the
learned methods' models, each step a `python3 -m sterling` process), run (the trials in worker
processes), report (tables and pictures), calibrate (the planner's terrain weight), worldcheck (`check-worlds`:
the demonstration alone, judged by itself, per environment), plots.
"""
