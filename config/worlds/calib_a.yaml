# Calibration A: a sidewalk dogleg across a lawn, start high on the left, goal low on the right.
# Calibration world (README: planner calibration); never part of the benchmark's Table 1.
name: calib_a
extent: [0, -2, 22, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 101
boundary_noise: 0.05
default_terrain: grass
regions:
- name: pad_start
  terrain: cement_sidewalk
  polygon:
  - [0.5, 8.5]
  - [3.5, 8.5]
  - [3.5, 11.5]
  - [0.5, 11.5]
- name: pad_goal
  terrain: cement_sidewalk
  polygon:
  - [18.5, 2.5]
  - [21.5, 2.5]
  - [21.5, 5.5]
  - [18.5, 5.5]
- name: walk_0
  terrain: cement_sidewalk
  polygon:
  - [2.0, 11.5]
  - [8.5, 11.5]
  - [8.5, 8.5]
  - [2.0, 8.5]
- name: walk_1
  terrain: cement_sidewalk
  polygon:
  - [9.5, 11.11]
  - [14.5, 6.61]
  - [12.5, 4.39]
  - [7.5, 8.89]
- name: walk_2
  terrain: cement_sidewalk
  polygon:
  - [13.84, 6.96]
  - [20.34, 5.46]
  - [19.66, 2.54]
  - [13.16, 4.04]
- name: walk_joint0
  terrain: cement_sidewalk
  polygon:
  - [9.89, 10.57]
  - [9.07, 11.39]
  - [7.93, 11.39]
  - [7.11, 10.57]
  - [7.11, 9.43]
  - [7.93, 8.61]
  - [9.07, 8.61]
  - [9.89, 9.43]
- name: walk_joint1
  terrain: cement_sidewalk
  polygon:
  - [14.89, 6.07]
  - [14.07, 6.89]
  - [12.93, 6.89]
  - [12.11, 6.07]
  - [12.11, 4.93]
  - [12.93, 4.11]
  - [14.07, 4.11]
  - [14.89, 4.93]
obstacles: []
evaluation:
  start: [2.0, 10.0, 0.0]
  goal: [20.0, 4.0]
  goal_tolerance: 0.6
  start_noise: [0.25, 0.25, 8.0]
  preferences:
  - [cement_sidewalk, pebble_sidewalk, red_bricks, yellow_bricks]
  - dirt
  - mulch
  - grass
  - marble_rocks
  - bush
