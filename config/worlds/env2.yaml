# Env. 2: a band of marble rocks across a dirt yard; a pebble-sidewalk crossing off the straight line.
name: env2
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 12
boundary_noise: 0.05
default_terrain: dirt
regions:
- name: rocks
  terrain: marble_rocks
  polygon:
  - [10, 0]
  - [14, 0]
  - [14, 14]
  - [10, 14]
- name: crossing_0
  terrain: pebble_sidewalk
  polygon:
  - [8.0, 11.8]
  - [16.0, 11.8]
  - [16.0, 9.2]
  - [8.0, 9.2]
obstacles: []
evaluation:
  start: [2.0, 7.0, 0.0]
  goal: [22.0, 7.0]
  goal_tolerance: 0.6
  start_noise: [0.25, 0.25, 8.0]
  preferences:
  - [cement_sidewalk, pebble_sidewalk, red_bricks, yellow_bricks]
  - dirt
  - mulch
  - grass
  - marble_rocks
  - bush
