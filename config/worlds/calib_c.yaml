# Calibration C: a red-brick path below bush beds, with a short grass gap the robot must cross.
# Calibration world (README: planner calibration); never part of the benchmark's Table 1.
name: calib_c
extent: [0, -4, 24, 12]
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
  - [6.5, 6.4]
  - [11.0, 6.4]
  - [11.0, 11.0]
  - [6.5, 11.0]
- name: bush_2
  terrain: bush
  polygon:
  - [13.0, 6.4]
  - [17.5, 6.4]
  - [17.5, 11.0]
  - [13.0, 11.0]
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
  - [2.79, 8.27]
  - [6.79, 5.77]
  - [5.21, 3.23]
  - [1.21, 5.73]
- name: path_w_1
  terrain: red_bricks
  polygon:
  - [6.0, 6.0]
  - [11.6, 6.0]
  - [11.6, 3.0]
  - [6.0, 3.0]
- name: path_w_joint0
  terrain: red_bricks
  polygon:
  - [7.39, 5.07]
  - [6.57, 5.89]
  - [5.43, 5.89]
  - [4.61, 5.07]
  - [4.61, 3.93]
  - [5.43, 3.11]
  - [6.57, 3.11]
  - [7.39, 3.93]
- name: path_e_0
  terrain: red_bricks
  polygon:
  - [12.4, 6.0]
  - [18.0, 6.0]
  - [18.0, 3.0]
  - [12.4, 3.0]
- name: path_e_1
  terrain: red_bricks
  polygon:
  - [17.21, 5.77]
  - [21.21, 8.27]
  - [22.79, 5.73]
  - [18.79, 3.23]
- name: path_e_joint0
  terrain: red_bricks
  polygon:
  - [19.39, 5.07]
  - [18.57, 5.89]
  - [17.43, 5.89]
  - [16.61, 5.07]
  - [16.61, 3.93]
  - [17.43, 3.11]
  - [18.57, 3.11]
  - [19.39, 3.93]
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
