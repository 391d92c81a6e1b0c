# The other domain (issue 12, the GA-Nav-like baseline): a RUGD-like park, labelled, with its own
# look. The layout of the paper's collection (a block per terrain) over six terrains, mostly trail
# ground, under an appearance shift of its own (greener, more saturated, finer elements, cooler light,
# no detail photos). GA-Nav-like is trained on this world's bags only and never sees campus; its
# classes are the terrain names, mapped to the operator's ranking by name. Fixed before any drive.
name: offroad
extent: [0, 0, 40, 27]
texture_resolution: 100
label_resolution: 20
tile_size: 1024
seed: 7
boundary_noise: 0.08
default_terrain: dirt
appearance:
  hue_deg: -12.0
  saturation: 1.3
  brightness: 1.1
  element_scale: 0.75
  detail_photos: false
  colour_temperature: 7500.0
regions:
  - {name: trail_concrete, terrain: cement_sidewalk, polygon: [[1, 14], [13, 14], [13, 26], [1, 26]], shadows: 0.3}
  - {name: meadow,         terrain: grass,           polygon: [[14, 14], [26, 14], [26, 26], [14, 26]], shadows: 0.2}
  - {name: scrub,          terrain: bush,            polygon: [[27, 14], [39, 14], [39, 26], [27, 26]]}
  - {name: trail_dirt,     terrain: dirt,            polygon: [[1, 1], [13, 1], [13, 13], [1, 13]], shadows: 0.25}
  - {name: boulders,       terrain: marble_rocks,    polygon: [[14, 1], [26, 1], [26, 13], [14, 13]]}
  - {name: bark,           terrain: mulch,           polygon: [[27, 1], [39, 1], [39, 13], [27, 13]]}
