# Tests: three terrain blocks (sidewalk, and the look-alike pair grass / bush) for fast training runs.
name: test_terrains
extent: [0, 0, 33, 10]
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
