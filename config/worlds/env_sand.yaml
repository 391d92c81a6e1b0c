# Sand pit: Env. 1's lawn and sidewalk with a pit of sand across the straight route (10 m of it
# between 3.5 m of grass on either side). Sand is in no training world (config/terrains.yaml): the
# novelty experiment (README "Unseen terrain") asks whether STERLING costs it as the nearest known
# cluster. The operator's ranking is Env. 1's; the unranked sand counts as the worst tier.
name: env_sand
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 21
boundary_noise: 0.05
default_terrain: grass
regions:
- name: sand_pit
  terrain: sand
  polygon:
  - [7.0, 3.5]
  - [17.0, 3.5]
  - [17.0, 8.5]
  - [7.0, 8.5]
- name: pad_start
  terrain: cement_sidewalk
  polygon:
  - [0.5, 5.5]
  - [3.5, 5.5]
  - [3.5, 8.5]
  - [0.5, 8.5]
- name: pad_goal
  terrain: cement_sidewalk
  polygon:
  - [20.5, 5.5]
  - [23.5, 5.5]
  - [23.5, 8.5]
  - [20.5, 8.5]
- name: walk_0
  terrain: cement_sidewalk
  polygon:
  - [1.17, 8.25]
  - [6.17, 11.55]
  - [7.83, 9.05]
  - [2.83, 5.75]
- name: walk_1
  terrain: cement_sidewalk
  polygon:
  - [7.0, 11.8]
  - [17.0, 11.8]
  - [17.0, 8.8]
  - [7.0, 8.8]
- name: walk_2
  terrain: cement_sidewalk
  polygon:
  - [17.83, 11.55]
  - [22.83, 8.25]
  - [21.17, 5.75]
  - [16.17, 9.05]
- name: walk_joint0
  terrain: cement_sidewalk
  polygon:
  - [8.39, 10.87]
  - [7.57, 11.69]
  - [6.43, 11.69]
  - [5.61, 10.87]
  - [5.61, 9.73]
  - [6.43, 8.91]
  - [7.57, 8.91]
  - [8.39, 9.73]
- name: walk_joint1
  terrain: cement_sidewalk
  polygon:
  - [18.39, 10.87]
  - [17.57, 11.69]
  - [16.43, 11.69]
  - [15.61, 10.87]
  - [15.61, 9.73]
  - [16.43, 8.91]
  - [17.57, 8.91]
  - [18.39, 9.73]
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
