# Calibration B: a dirt trail bending around a marble-rock bed in a mulch yard.
# Calibration world (README: planner calibration); never part of the benchmark's Table 1.
name: calib_b
extent: [0, 0, 22, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 102
boundary_noise: 0.05
default_terrain: mulch
regions:
- name: rock_bed
  terrain: marble_rocks
  polygon:
  - [7.0, 5.5]
  - [15.0, 5.5]
  - [15.0, 12.5]
  - [7.0, 12.5]
- name: pad_start
  terrain: dirt
  polygon:
  - [0.5, 8.0]
  - [3.5, 8.0]
  - [3.5, 11.0]
  - [0.5, 11.0]
- name: pad_goal
  terrain: dirt
  polygon:
  - [18.5, 8.0]
  - [21.5, 8.0]
  - [21.5, 11.0]
  - [18.5, 11.0]
- name: trail_0
  terrain: dirt
  polygon:
  - [3.06, 10.56]
  - [7.56, 6.06]
  - [5.44, 3.94]
  - [0.94, 8.44]
- name: trail_1
  terrain: dirt
  polygon:
  - [6.67, 6.49]
  - [15.67, 5.49]
  - [15.33, 2.51]
  - [6.33, 3.51]
- name: trail_2
  terrain: dirt
  polygon:
  - [14.34, 4.95]
  - [18.84, 10.45]
  - [21.16, 8.55]
  - [16.66, 3.05]
- name: trail_joint0
  terrain: dirt
  polygon:
  - [7.89, 5.57]
  - [7.07, 6.39]
  - [5.93, 6.39]
  - [5.11, 5.57]
  - [5.11, 4.43]
  - [5.93, 3.61]
  - [7.07, 3.61]
  - [7.89, 4.43]
- name: trail_joint1
  terrain: dirt
  polygon:
  - [16.89, 4.57]
  - [16.07, 5.39]
  - [14.93, 5.39]
  - [14.11, 4.57]
  - [14.11, 3.43]
  - [14.93, 2.61]
  - [16.07, 2.61]
  - [16.89, 3.43]
obstacles: []
evaluation:
  start: [2.0, 9.5, 0.0]
  goal: [20.0, 9.5]
  goal_tolerance: 0.6
  start_noise: [0.25, 0.25, 8.0]
  preferences:
  - [cement_sidewalk, pebble_sidewalk, red_bricks, yellow_bricks]
  - dirt
  - mulch
  - grass
  - marble_rocks
  - bush
