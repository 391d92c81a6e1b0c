# A third long trail, held out (issue 14, item 2): the generator and parameters of trail_km.yaml
# with other random draws (world seed 23, trail seed 5: texture, surface and edge stretches, fork
# places) and a 41 m winding wavelength (trail_km 45 m, trail_km_b 37 m), so that its bends and forks
# are neither trail's. Written 2026-12-18 (session 25) before any method drove it, for the hikes
# pre-registered in docs/hike/trail_c_plan.md; nothing here is to be changed after they run.
# Known before the hikes: as on both other trails, a fork's end runs past the texture's edge and is
# cut there (World logs a warning; here the top row's fork, x 232 m, toward y 120 m: about 4 m cut).
name: trail_km_c
extent: [0, 0, 290, 112]          # m
texture_resolution: 100           # px/m, as every world the models saw
label_resolution: 10              # px/m of the ground-truth label map (pictures)
tile_size: 1024
margin: 4.0                       # m of default terrain beyond the extent (the texture stays < 32000 px)
seed: 23
boundary_noise: 0.05
default_terrain: grass
trail:
  origin: [25, 12]                # m, start of the first row
  rows: 4
  row_length: 240                 # m
  row_spacing: 30                 # m (the turns' diameter)
  wiggle: 3.0                     # m, amplitude of the winding
  wavelength: 41                  # m (trail_km: 45, trail_km_b: 37)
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
  seed: 5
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
