# Calibration C: a red-brick path below bush beds, with a short grass gap the robot must cross.
# Calibration world (README: planner calibration); never part of the benchmark's Table 1.
name: calib_c
extent: [0, 0, 24, 12]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 103
boundary_noise: 0.05
default_terrain: grass
regions:
- name: bush_1
  terrain: bush
  polygon:
  - [6.0, 6.0]
  - [11.0, 6.0]
  - [11.0, 11.0]
  - [6.0, 11.0]
- name: bush_2
  terrain: bush
  polygon:
  - [14.0, 6.5]
  - [18.0, 6.5]
  - [18.0, 11.5]
  - [14.0, 11.5]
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
- name: path_w_0
  terrain: red_bricks
  polygon:
  - [2.92, 8.18]
  - [7.42, 4.68]
  - [5.58, 2.32]
  - [1.08, 5.82]
- name: path_w_1
  terrain: red_bricks
  polygon:
  - [6.5, 5.0]
  - [11.2, 5.0]
  - [11.2, 2.0]
  - [6.5, 2.0]
- name: path_w_joint0
  terrain: red_bricks
  polygon:
  - [7.89, 4.07]
  - [7.07, 4.89]
  - [5.93, 4.89]
  - [5.11, 4.07]
  - [5.11, 2.93]
  - [5.93, 2.11]
  - [7.07, 2.11]
  - [7.89, 2.93]
- name: path_e_0
  terrain: red_bricks
  polygon:
  - [12.8, 5.0]
  - [17.5, 5.0]
  - [17.5, 2.0]
  - [12.8, 2.0]
- name: path_e_1
  terrain: red_bricks
  polygon:
  - [16.58, 4.68]
  - [21.08, 8.18]
  - [22.92, 5.82]
  - [18.42, 2.32]
- name: path_e_joint0
  terrain: red_bricks
  polygon:
  - [18.89, 4.07]
  - [18.07, 4.89]
  - [16.93, 4.89]
  - [16.11, 4.07]
  - [16.11, 2.93]
  - [16.93, 2.11]
  - [18.07, 2.11]
  - [18.89, 2.93]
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
