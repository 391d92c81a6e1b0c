# Env. 3: a mulch bed with bushes in the middle of a lawn, a red-brick path below it.
name: env3
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 13
boundary_noise: 0.05
default_terrain: grass
regions:
- name: mulch
  terrain: mulch
  polygon:
  - [7, 3]
  - [17, 3]
  - [17, 12]
  - [7, 12]
- name: bushes
  terrain: bush
  polygon:
  - [9, 4.5]
  - [15, 4.5]
  - [15, 10.5]
  - [9, 10.5]
- name: bricks
  terrain: red_bricks
  polygon:
  - [0.5, 0.5]
  - [23.5, 0.5]
  - [23.5, 2.8]
  - [0.5, 2.8]
- name: pad_start
  terrain: red_bricks
  polygon:
  - [0.5, 0.5]
  - [3.5, 0.5]
  - [3.5, 8.5]
  - [0.5, 8.5]
- name: pad_goal
  terrain: red_bricks
  polygon:
  - [20.5, 0.5]
  - [23.5, 0.5]
  - [23.5, 8.5]
  - [20.5, 8.5]
obstacles: []
evaluation:
  start: [2.0, 7.5, 0.0]
  goal: [22.0, 7.5]
  goal_tolerance: 0.6
  start_noise: [0.25, 0.25, 8.0]
  preferences:
  - [cement_sidewalk, pebble_sidewalk, red_bricks, yellow_bricks]
  - dirt
  - mulch
  - grass
  - marble_rocks
  - bush
