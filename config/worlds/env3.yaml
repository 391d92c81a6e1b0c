# Env. 3: a mulch bed with bushes in the middle of a lawn; a red-brick path curves below it.
name: env3
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 13
boundary_noise: 0.05
default_terrain: grass
regions:
- name: pad_start
  terrain: red_bricks
  polygon:
  - [0.5, 5.5]
  - [3.5, 5.5]
  - [3.5, 8.5]
  - [0.5, 8.5]
- name: pad_goal
  terrain: red_bricks
  polygon:
  - [20.5, 5.5]
  - [23.5, 5.5]
  - [23.5, 8.5]
  - [20.5, 8.5]
- name: mulch_bed
  terrain: mulch
  polygon:
  - [6, 5]
  - [18, 5]
  - [18, 11]
  - [6, 11]
- name: bushes
  terrain: bush
  polygon:
  - [8.5, 6]
  - [15.5, 6]
  - [15.5, 10]
  - [8.5, 10]
- name: walk_0
  terrain: red_bricks
  polygon:
  - [2.67, 7.88]
  - [7.67, 4.08]
  - [6.33, 2.32]
  - [1.33, 6.12]
- name: walk_1
  terrain: red_bricks
  polygon:
  - [7.0, 4.3]
  - [17.0, 4.3]
  - [17.0, 2.1]
  - [7.0, 2.1]
- name: walk_2
  terrain: red_bricks
  polygon:
  - [16.33, 4.08]
  - [21.33, 7.88]
  - [22.67, 6.12]
  - [17.67, 2.32]
- name: walk_joint0
  terrain: red_bricks
  polygon:
  - [8.02, 3.62]
  - [7.42, 4.22]
  - [6.58, 4.22]
  - [5.98, 3.62]
  - [5.98, 2.78]
  - [6.58, 2.18]
  - [7.42, 2.18]
  - [8.02, 2.78]
- name: walk_joint1
  terrain: red_bricks
  polygon:
  - [18.02, 3.62]
  - [17.42, 4.22]
  - [16.58, 4.22]
  - [15.98, 3.62]
  - [15.98, 2.78]
  - [16.58, 2.18]
  - [17.42, 2.18]
  - [18.02, 2.78]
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
