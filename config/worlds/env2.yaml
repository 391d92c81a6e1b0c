# Env. 2: a band of marble rocks across a dirt yard, crossed by a pebble sidewalk that leaves the
# straight line: the straight route drives 4 m of rocks and 16 m of dirt, the sidewalk detour none
# (redesigned so the demonstration keeps to the preferred terrain, issue 10 item 5; before, the
# demonstration drove 14.5 m of dirt to reach a crossing that started in the yard).
name: env2
extent: [0, 0, 24, 14]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 12
boundary_noise: 0.05
default_terrain: dirt
regions:
- name: rocks
  terrain: marble_rocks
  polygon:
  - [10, 0]
  - [14, 0]
  - [14, 14]
  - [10, 14]
- name: pad_start
  terrain: pebble_sidewalk
  polygon:
  - [0.5, 5.5]
  - [3.5, 5.5]
  - [3.5, 8.5]
  - [0.5, 8.5]
- name: pad_goal
  terrain: pebble_sidewalk
  polygon:
  - [20.5, 5.5]
  - [23.5, 5.5]
  - [23.5, 8.5]
  - [20.5, 8.5]
- name: walk_0
  terrain: pebble_sidewalk
  polygon:
  - [1.17, 8.25]
  - [6.17, 11.55]
  - [7.83, 9.05]
  - [2.83, 5.75]
- name: crossing
  terrain: pebble_sidewalk
  polygon:
  - [7.0, 11.8]
  - [17.0, 11.8]
  - [17.0, 8.8]
  - [7.0, 8.8]
- name: walk_2
  terrain: pebble_sidewalk
  polygon:
  - [17.83, 11.55]
  - [22.83, 8.25]
  - [21.17, 5.75]
  - [16.17, 9.05]
- name: walk_joint0
  terrain: pebble_sidewalk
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
  terrain: pebble_sidewalk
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
