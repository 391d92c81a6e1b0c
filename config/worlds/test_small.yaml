# A small world for tests: sidewalk, grass and a bush patch; a goal behind the bush.
name: test_small
extent: [0, 0, 14, 8]
texture_resolution: 50
label_resolution: 10
tile_size: 256
seed: 3
boundary_noise: 0.04
default_terrain: grass
regions:
  - {name: walk,  terrain: cement_sidewalk, polygon: [[0, 0], [14, 0], [14, 2.5], [0, 2.5]], shadows: 0.3}
  - {name: bush,  terrain: bush,            polygon: [[5, 3.5], [9, 3.5], [9, 8], [5, 8]]}
  - {name: leafy, terrain: grass,           polygon: [[0, 5], [3, 5], [3, 8], [0, 8]], leaves: 0.7}
obstacles:
  - {name: post, center: [11, 6], size: [0.4, 0.4]}
evaluation:
  start: [1.0, 1.2, 0.0]        # x m, y m, yaw deg
  goal: [13.0, 1.2]
  goal_tolerance: 0.5
  start_noise: [0.2, 0.2, 5.0]  # std of x m, y m, yaw deg per trial
  preferences: [cement_sidewalk, grass, bush]
