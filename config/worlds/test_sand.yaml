# Tests: the training world of the tests (test_terrains: the same seed, the same regions in the same
# order, so its terrains look as they did in training) with a block of sand after them, a terrain
# the tests' models never saw (test_training.py: novelty scores higher on sand than on each known terrain).
name: test_sand
extent: [0, 0, 45, 10]
texture_resolution: 50
label_resolution: 10
tile_size: 256
seed: 5
boundary_noise: 0.03
margin: 4.0
default_terrain: dirt
regions:
  - {name: walk,  terrain: cement_sidewalk, polygon: [[0, 0], [10, 0], [10, 10], [0, 10]]}
  - {name: lawn,  terrain: grass,           polygon: [[11.5, 0], [21.5, 0], [21.5, 10], [11.5, 10]]}
  - {name: bush,  terrain: bush,            polygon: [[23, 0], [33, 0], [33, 10], [23, 10]]}
  - {name: sand,  terrain: sand,            polygon: [[34.5, 0], [44.5, 0], [44.5, 10], [34.5, 10]]}
