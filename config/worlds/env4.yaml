# Env. 4: leaves everywhere: a leaf-covered sidewalk curve and a leaf-covered lawn on the direct route (look alike, feel different).
name: env4
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 14
boundary_noise: 0.05
default_terrain: grass
regions:
- name: leafy_lawn
  terrain: grass
  polygon:
  - [0, 0]
  - [24, 0]
  - [24, 14]
  - [0, 14]
  leaves: 0.55
- name: pad_start
  terrain: cement_sidewalk
  polygon:
  - [0.5, 5.5]
  - [3.5, 5.5]
  - [3.5, 8.5]
  - [0.5, 8.5]
  leaves: 0.55
- name: pad_goal
  terrain: cement_sidewalk
  polygon:
  - [20.5, 5.5]
  - [23.5, 5.5]
  - [23.5, 8.5]
  - [20.5, 8.5]
  leaves: 0.55
- name: walk_0
  terrain: cement_sidewalk
  polygon:
  - [2.64, 8.01]
  - [8.14, 4.51]
  - [6.86, 2.49]
  - [1.36, 5.99]
  leaves: 0.55
- name: walk_1
  terrain: cement_sidewalk
  polygon:
  - [7.5, 4.7]
  - [16.5, 4.7]
  - [16.5, 2.3]
  - [7.5, 2.3]
  leaves: 0.55
- name: walk_2
  terrain: cement_sidewalk
  polygon:
  - [15.86, 4.51]
  - [21.36, 8.01]
  - [22.64, 5.99]
  - [17.14, 2.49]
  leaves: 0.55
- name: walk_joint0
  terrain: cement_sidewalk
  polygon:
  - [8.61, 3.96]
  - [7.96, 4.61]
  - [7.04, 4.61]
  - [6.39, 3.96]
  - [6.39, 3.04]
  - [7.04, 2.39]
  - [7.96, 2.39]
  - [8.61, 3.04]
  leaves: 0.55
- name: walk_joint1
  terrain: cement_sidewalk
  polygon:
  - [17.61, 3.96]
  - [16.96, 4.61]
  - [16.04, 4.61]
  - [15.39, 3.96]
  - [15.39, 3.04]
  - [16.04, 2.39]
  - [16.96, 2.39]
  - [17.61, 3.04]
  leaves: 0.55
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
