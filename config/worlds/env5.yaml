# Env. 5: a yellow-brick plaza edged by marble rocks; the diagonal crosses the rocks, the bricks go around.
name: env5
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 15
boundary_noise: 0.05
default_terrain: grass
regions:
- name: plaza
  terrain: yellow_bricks
  polygon:
  - [0.5, 0.5]
  - [23.5, 0.5]
  - [23.5, 13.5]
  - [0.5, 13.5]
- name: rock_bed
  terrain: marble_rocks
  polygon:
  - [8, 0.5]
  - [13, 0.5]
  - [17, 9]
  - [12, 9]
- name: dirt_patch
  terrain: dirt
  polygon:
  - [17, 10]
  - [22, 10]
  - [22, 13]
  - [17, 13]
obstacles:
- name: planter
  center: [6.0, 11.0]
  size: [1.0, 1.0]
evaluation:
  start: [2.0, 2.5, 0.0]
  goal: [21.0, 3.0]
  goal_tolerance: 0.6
  start_noise: [0.25, 0.25, 8.0]
  preferences:
  - [cement_sidewalk, pebble_sidewalk, red_bricks, yellow_bricks]
  - dirt
  - mulch
  - grass
  - marble_rocks
  - bush
