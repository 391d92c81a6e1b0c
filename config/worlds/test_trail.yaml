# Tests: a 60 m trail with one fork, its hazard strip and edges (training/tests/test_trail.py).
name: test_trail
extent: [0, 0, 80, 30]
texture_resolution: 20
label_resolution: 10
tile_size: 128
seed: 2
boundary_noise: 0.0
default_terrain: grass
trail:
  origin: [10, 15]
  rows: 1
  row_length: 60
  row_spacing: 20
  wiggle: 2.0
  wavelength: 30
  width: 2.2
  surfaces: [dirt, cement_sidewalk]
  stretch: [20, 40]
  edges: [grass, marble_rocks]
  edge_width: 1.5
  hazard: bush
  hazard_gap: 1.5
  hazard_width: 2.0
  forks: 1
  fork_length: 12
  fork_angle_deg: 35
  seed: 1
evaluation:
  start: [10, 15, 0.0]
  goal: [69, 15]
  goal_tolerance: 1.0
  start_noise: [0.0, 0.0, 0.0]
  preferences:
  - [cement_sidewalk, pebble_sidewalk, red_bricks, yellow_bricks]
  - dirt
  - mulch
  - grass
  - marble_rocks
  - bush
