# Env. 5: a yellow-brick plaza edged by marble rocks; the straight route crosses the rocks, the bricks go around.
# The rock bed was x 6-18, y 2-9.2 until 2026-12-17: there the ground-truth demonstration itself left
# the bricks (the bed's grass side, or straight through it) in 9 of the 15 starts of `check-worlds`
# (issue 10 item 5). The bed now starts 2 m later and lies 1 m further south, chosen by that check
# alone (docs/benchmark/worldcheck/plan.md: candidate D, the first of four to pass, 15 of 15).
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
  - [0.5, 4]
  - [23.5, 4]
  - [23.5, 13]
  - [0.5, 13]
- name: rock_bed
  terrain: marble_rocks
  polygon:
  - [8, 1]
  - [18, 1]
  - [18, 8.2]
  - [8, 8.2]
- name: pad_start
  terrain: yellow_bricks
  polygon:
  - [0.5, 5.5]
  - [4, 5.5]
  - [4, 8.5]
  - [0.5, 8.5]
- name: pad_goal
  terrain: yellow_bricks
  polygon:
  - [20, 5.5]
  - [23.5, 5.5]
  - [23.5, 8.5]
  - [20, 8.5]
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
