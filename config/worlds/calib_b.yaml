# Calibration B: a dirt trail bending around a marble-rock bed in a mulch yard.
# Calibration world (README: planner calibration); never part of the benchmark's Table 1.
name: calib_b
extent: [0, -2, 22, 14]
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
  - [7.0, 8.4]
  - [15.0, 8.4]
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
  - [2.9, 10.7]
  - [6.9, 7.7]
  - [5.1, 5.3]
  - [1.1, 8.3]
- name: trail_1
  terrain: dirt
  polygon:
  - [6.0, 8.0]
  - [16.0, 8.0]
  - [16.0, 5.0]
  - [6.0, 5.0]
- name: trail_2
  terrain: dirt
  polygon:
  - [15.1, 7.7]
  - [19.1, 10.7]
  - [20.9, 8.3]
  - [16.9, 5.3]
- name: trail_joint0
  terrain: dirt
  polygon:
  - [7.39, 7.07]
  - [6.57, 7.89]
  - [5.43, 7.89]
  - [4.61, 7.07]
  - [4.61, 5.93]
  - [5.43, 5.11]
  - [6.57, 5.11]
  - [7.39, 5.93]
- name: trail_joint1
  terrain: dirt
  polygon:
  - [17.39, 7.07]
  - [16.57, 7.89]
  - [15.43, 7.89]
  - [14.61, 7.07]
  - [14.61, 5.93]
  - [15.43, 5.11]
  - [16.57, 5.11]
  - [17.39, 5.93]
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
