# Env. 4: leaves everywhere: a leaf-covered sidewalk curve and leaf-covered lawn on the direct route (look alike, feel different).
name: env4
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 14
boundary_noise: 0.05
default_terrain: grass
regions:
- name: walk_a
  terrain: cement_sidewalk
  polygon:
  - [0.5, 5]
  - [4, 5]
  - [9, 11]
  - [9, 13.5]
  - [5.5, 13.5]
  - [0.5, 8.5]
  leaves: 0.55
- name: walk_b
  terrain: cement_sidewalk
  polygon:
  - [5.5, 10.5]
  - [18.5, 10.5]
  - [18.5, 13.5]
  - [5.5, 13.5]
  leaves: 0.55
- name: walk_c
  terrain: cement_sidewalk
  polygon:
  - [15, 10.5]
  - [18.5, 10.5]
  - [23.5, 5]
  - [23.5, 9]
  - [19, 13.5]
  - [15, 13.5]
  leaves: 0.55
- name: goal_pad
  terrain: cement_sidewalk
  polygon:
  - [20.5, 5]
  - [23.5, 5]
  - [23.5, 9]
  - [20.5, 9]
  leaves: 0.55
- name: leafy_lawn
  terrain: grass
  polygon:
  - [4, 2]
  - [20, 2]
  - [20, 9.5]
  - [4, 9.5]
  leaves: 0.55
obstacles: []
evaluation:
  start: [2.0, 6.8, 0.0]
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
