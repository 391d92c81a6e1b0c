# Env. 1: a sidewalk U around a lawn; the straight route crosses 16 m of grass.
name: env1
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 11
boundary_noise: 0.05
default_terrain: grass
regions:
- name: pad_start
  terrain: cement_sidewalk
  polygon:
  - [0.5, 5]
  - [3.5, 5]
  - [3.5, 9]
  - [0.5, 9]
- name: left
  terrain: cement_sidewalk
  polygon:
  - [0.5, 5]
  - [3.5, 5]
  - [3.5, 13]
  - [0.5, 13]
- name: top
  terrain: cement_sidewalk
  polygon:
  - [0.5, 10.5]
  - [23.5, 10.5]
  - [23.5, 13]
  - [0.5, 13]
  shadows: 0.3
- name: right
  terrain: cement_sidewalk
  polygon:
  - [20.5, 5]
  - [23.5, 5]
  - [23.5, 13]
  - [20.5, 13]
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
