# Env. 6: sidewalk, grass and bush for two preference orders: (a) sidewalk > grass > bush, (b) sidewalk > bush > grass.
name: env6
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 16
boundary_noise: 0.05
default_terrain: grass
regions:
- name: bushes
  terrain: bush
  polygon:
  - [4, 4]
  - [20, 4]
  - [20, 10]
  - [4, 10]
- name: pad_start
  terrain: cement_sidewalk
  polygon:
  - [0.5, 5]
  - [4, 5]
  - [4, 9]
  - [0.5, 9]
- name: pad_goal
  terrain: cement_sidewalk
  polygon:
  - [20, 5]
  - [23.5, 5]
  - [23.5, 9]
  - [20, 9]
- name: loop_left
  terrain: cement_sidewalk
  polygon:
  - [0.5, 5]
  - [2.5, 5]
  - [2.5, 13.5]
  - [0.5, 13.5]
- name: loop_top
  terrain: cement_sidewalk
  polygon:
  - [0.5, 11.8]
  - [23.5, 11.8]
  - [23.5, 13.5]
  - [0.5, 13.5]
- name: loop_right
  terrain: cement_sidewalk
  polygon:
  - [21.5, 5]
  - [23.5, 5]
  - [23.5, 13.5]
  - [21.5, 13.5]
obstacles: []
evaluation:
  start: [2.0, 7.0, 0.0]
  goal: [22.0, 7.0]
  goal_tolerance: 0.6
  start_noise: [0.25, 0.25, 8.0]
  preferences:
    a: [cement_sidewalk, grass, bush]
    b: [cement_sidewalk, bush, grass]
