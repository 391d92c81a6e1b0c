# Training world: every terrain of the library in its own block (the paper's data collection drove
# each trajectory on one terrain), plus leaf-covered sidewalk and leaf-covered grass (look alike,
# feel different) and tree shadows on the sidewalks (look varies, feel does not).
name: campus
extent: [0, 0, 40, 40]            # m: x_min, y_min, x_max, y_max
texture_resolution: 100           # px/m
label_resolution: 20              # px/m of the ground-truth label map
tile_size: 1024                   # px, periodic texture tile per terrain
seed: 1                           # appearance of this world (textures, shadows)
boundary_noise: 0.06              # m, roughness of terrain edges
default_terrain: grass
regions:
  - {name: sidewalk,        terrain: cement_sidewalk, polygon: [[1, 28], [13, 28], [13, 39], [1, 39]], shadows: 0.45}
  - {name: sidewalk_leaves, terrain: cement_sidewalk, polygon: [[1, 28], [6, 28], [6, 33], [1, 33]], leaves: 0.75}
  - {name: pebbles,         terrain: pebble_sidewalk, polygon: [[14, 28], [26, 28], [26, 39], [14, 39]], shadows: 0.2}
  - {name: red_bricks,      terrain: red_bricks,      polygon: [[27, 28], [39, 28], [39, 39], [27, 39]]}
  - {name: yellow_bricks,   terrain: yellow_bricks,   polygon: [[1, 14], [13, 14], [13, 26], [1, 26]], shadows: 0.15}
  - {name: mulch,           terrain: mulch,           polygon: [[14, 14], [26, 14], [26, 26], [14, 26]]}
  - {name: rocks,           terrain: marble_rocks,    polygon: [[27, 14], [39, 14], [39, 26], [27, 26]]}
  - {name: lawn,            terrain: grass,           polygon: [[1, 1], [13, 1], [13, 12], [1, 12]], shadows: 0.25}
  - {name: lawn_leaves,     terrain: grass,           polygon: [[1, 1], [6, 1], [6, 6], [1, 6]], leaves: 0.75}
  - {name: bushes,          terrain: bush,            polygon: [[14, 1], [26, 1], [26, 12], [14, 12]]}
  - {name: dirt,            terrain: dirt,            polygon: [[27, 1], [39, 1], [39, 12], [27, 12]]}
obstacles:
  - {name: bench,   center: [20, 27.2], size: [1.8, 0.5]}
  - {name: tree,    center: [13.5, 20], size: [0.5, 0.5]}
  - {name: lamp,    center: [26.6, 6.5], size: [0.3, 0.3]}
