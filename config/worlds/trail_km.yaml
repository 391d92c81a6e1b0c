# The long trail (issue 14, item 2; the paper's 3-mile semi-autonomous hike): 1.1 km of winding
# trail in four rows joined by half-circle turns (training/sterling/sim/trail.py). The surface
# alternates dirt and cement in stretches of 40-120 m; the edges alternate grass and marble rocks;
# a bush strip (the hazard, never to be entered) runs along the left side 1.5 m from the trail's
# edge; four dead-end forks of the same surface branch off to the right. `python3 -m sterling hike`
# drives it as the paper did: no global map, a goal 6 m in front of the robot updated every second
# (only the terrain costs keep it on the trail), a simulated operator who intervenes when the footprint leaves the trail by more than 0.5 m,
# touches the hazard, or takes a fork (bench/hike.py). Written before any method drove it (a first
# smoke run of geometric-only, 100 m with the goal on the trail instead of ahead, changed nothing here).
# Known and kept as measured: the fork of the last row (x 236 m) runs past the texture's edge
# (y 116 m: extent plus margin) and is cut there, about 4 m short (World logs a warning).
name: trail_km
extent: [0, 0, 290, 112]          # m
texture_resolution: 100           # px/m, as every world the models saw
label_resolution: 10              # px/m of the ground-truth label map (pictures)
tile_size: 1024
margin: 4.0                       # m of default terrain beyond the extent (the texture stays < 32000 px)
seed: 21
boundary_noise: 0.05
default_terrain: grass
trail:
  origin: [25, 12]                # m, start of the first row
  rows: 4
  row_length: 240                 # m
  row_spacing: 30                 # m (the turns' diameter)
  wiggle: 3.0                     # m, amplitude of the winding
  wavelength: 45                  # m
  width: 2.2                      # m of trail surface
  surfaces: [dirt, cement_sidewalk]
  stretch: [40, 120]              # m, length of a surface or edge stretch
  edges: [grass, marble_rocks]
  edge_width: 1.5                 # m
  hazard: bush
  hazard_gap: 1.5                 # m from the trail's edge
  hazard_width: 2.0               # m
  forks: 4
  fork_length: 20                 # m
  fork_angle_deg: 35
  seed: 3
evaluation:
  start: [25, 12, 0.0]
  goal: [25, 102]
  goal_tolerance: 1.0
  start_noise: [0.0, 0.0, 0.0]
  preferences:
  - [cement_sidewalk, pebble_sidewalk, red_bricks, yellow_bricks]
  - dirt
  - mulch
  - grass
  - marble_rocks
  - bush
