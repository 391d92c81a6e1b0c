# A second, separate campus instance for validation (issue 12, item 1 (b)): the nine terrains of
# `campus` in another layout (other block shapes and places, leaves and shadows elsewhere), another
# texture seed, and ground that feels a little different in places (per-region `feel`, see
# training/sterling/sim/feel_shift.py): a wet, softer lawn, packed dirt, loose mulch, a worn
# sidewalk. Nothing here was chosen from a method's result: the layout and the shifts were written
# before any data was drawn from this world. `simulate --recipe paper --world campus_b` drives each
# terrain's largest region, as in `campus`; its val/ bags are the separate-instance validation split.
name: campus_b
extent: [0, 0, 44, 36]            # m: x_min, y_min, x_max, y_max
texture_resolution: 100           # px/m
label_resolution: 20              # px/m of the ground-truth label map
tile_size: 1024                   # px, periodic texture tile per terrain
seed: 5                           # appearance of this world (textures, shadows); campus uses 1
boundary_noise: 0.08              # m, roughness of terrain edges
default_terrain: grass
regions:
  - {name: lawn,            terrain: grass,           polygon: [[1, 24], [15, 22], [16, 35], [1, 35]], shadows: 0.35,
     feel: {compliance: 0.1, vibration_gain: 0.85, sinkage: 1.3}}
  - {name: lawn_leaves,     terrain: grass,           polygon: [[9, 28], [14, 28], [14, 33], [9, 33]], leaves: 0.6}
  - {name: sidewalk,        terrain: cement_sidewalk, polygon: [[17, 22], [31, 23], [30, 35], [17, 35]],
     feel: {impulse_rate: 1.5, unevenness: 1.3}}
  - {name: sidewalk_leaves, terrain: cement_sidewalk, polygon: [[25, 29], [30, 29], [30, 34], [25, 34]], leaves: 0.8}
  - {name: dirt,            terrain: dirt,            polygon: [[32, 23], [43, 22], [43, 35], [32, 35]],
     feel: {compliance: -0.1, vibration_gain: 1.2, sinkage: 0.6}}
  - {name: bushes,          terrain: bush,            polygon: [[1, 12], [13, 12], [14, 21], [1, 21]]}
  - {name: red_bricks,      terrain: red_bricks,      polygon: [[15, 12], [28, 12], [28, 21], [15, 21]], shadows: 0.3}
  - {name: mulch,           terrain: mulch,           polygon: [[29, 12], [43, 13], [43, 21], [29, 21]],
     feel: {sinkage: 1.3, resistance: 1.2}}
  - {name: rocks,           terrain: marble_rocks,    polygon: [[1, 1], [14, 1], [14, 10], [1, 10]]}
  - {name: yellow_bricks,   terrain: yellow_bricks,   polygon: [[16, 1], [28, 1], [28, 10], [16, 10]], shadows: 0.2}
  - {name: pebbles,         terrain: pebble_sidewalk, polygon: [[30, 1], [43, 1], [43, 10], [30, 10]], shadows: 0.4}
obstacles:
  - {name: bench,   center: [22, 11.2], size: [1.8, 0.5]}
  - {name: tree,    center: [29.5, 17], size: [0.5, 0.5]}
  - {name: bin,     center: [8, 21.5], size: [0.4, 0.4]}
