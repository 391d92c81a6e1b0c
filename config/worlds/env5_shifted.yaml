# Env. 5 under another appearance (issue 12: the second Table 1, README "Shifted look"): the layout,
# labels, evaluation and feel of env5.yaml, the look of a wet evening. The shift is the same for
# every shifted environment and was fixed before any method drove one.
#   hue_deg             deg, rotation of every terrain's palette hue
#   saturation          palette saturation gain
#   brightness          palette value gain
#   element_scale       multiplier of every terrain's element size (slabs, blades, pebbles, bricks...)
#   detail_photos       false: no skimage detail photo on any terrain
#   wetness             0 dry .. 1 soaked: darker, more saturated, patches of sheen
#   colour_temperature  K of the light on the ground (6500 neutral; lower is warmer)
base: env5
name: env5_shifted
appearance:
  hue_deg: 15.0
  saturation: 0.8
  brightness: 0.85
  element_scale: 1.3
  detail_photos: false
  wetness: 0.5
  colour_temperature: 4000.0
