# docs/hike/trail_c_plan.md: config/hike.yaml with the world changed to the held-out trail_km_c, nothing else.
# The semi-autonomous hike (`python3 -m sterling hike`, README "The long trail"): the trail world,
# the methods and training seeds (models prepared as the benchmark prepares them, in --work), and
# the simulated operator. Fixed before any method drove the trail.
world: trail_km_c            # the held-out trail (docs/hike/trail_c_plan.md); config/hike.yaml drives trail_km
robot: spot
seeds: [0]
# sterling-novelty (STERLING's exports with ~costmap/novelty on) added 2026-12-18 by the rule written
# before its hikes (docs/hike/novelty_heldout_plan.md): at simulator seeds 3-5 it needed 4
# interventions in 10.2 km against sterling's 10 (README "The long trail").
methods: [geometric, supervised, sterling, sterling-novelty]
epochs: 20                # encoder epochs (as config/benchmark.yaml)
cost_epochs: 20           # supervised / RCA-like epochs
sim_seed: 0               # simulator seed of the hike (sensor noise, odometry drift, lighting)
operator:
  lookahead: 6.0          # m: the paper's "moving goal of six meters in front of the robot"
  goal_mode: heading      # heading: in front along the robot's heading, no map (the paper); trail: on the trail ahead
  goal_period: 1.0        # s between goal updates
  tolerance: 0.5          # m the footprint may leave the trail before the operator intervenes
  check_period: 0.1       # s between the operator's looks
  handback: 1.0           # s the robot stands after being put back on the trail
  stuck_time: 30.0        # s without 1 m of progress: the operator intervenes and carries it 2 m on
  time_per_metre: 3.0     # s of time limit per metre of trail
  end_margin: 1.0         # m before the trail's end that count as arrived
