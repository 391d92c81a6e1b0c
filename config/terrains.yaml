# Terrain library of the simulator: how each terrain looks and how it feels.
#
# appearance:
#   pattern      procedural generator: slabs, aggregate, bricks, chips, blades, rocks, foliage, soil, sand
#   colors       BGR base colours (0-255) the generator draws from
#   image        optional photograph from Debian's python3-skimage (skimage/data/<name>.png) used as a
#                luminance detail layer; image_weight in [0, 1] is how strongly it modulates
#   scale        m, characteristic element size (slab, brick length, pebble, chip, blade, rock, leaf)
#   contrast     multiplier of the pattern's variation around the base colour
# feel (the inertial-proprioceptive-tactile response; vibration amplitudes are at 1 m/s and scale
# with speed^speed_exponent):
#   vibration        band-limited body vibration in linear acceleration z: [freq Hz, bandwidth Hz, rms m/s^2]
#   impulse_rate     impacts per metre travelled (stones, edges, roots)
#   impulse_gain     m/s^2 peak of one impact ring at 1 m/s
#   periodic         bumps every `spacing` m (brick joints, slab joints) -> a spectral line at v/spacing Hz
#   unevenness       rad rms of low-frequency body roll/pitch from the uneven surface
#   compliance       0 rigid (sharp footfall impacts) .. 1 very soft (damped, slow impacts)
#   sinkage_mean/std m, foot ground penetration in stance (tactile)
#   resistance       N m of extra leg effort per m/s from vegetation pushing the legs (proprioceptive)
#   slip             m std of foot slip in stance
#   contact_loss     probability that a stance foot reports no contact (tall, springy vegetation)
#   drag             fraction of commanded speed lost on this terrain
#   wheel_slip       extra odometry scale error on wheels (wheeled robots)
# A world file can shift the feel of every terrain in it, or of one region only (its `feel` key:
# multipliers of vibration rms and frequency, impacts, unevenness, sinkage, resistance, slip, drag,
# and a compliance offset; training/sterling/sim/feel_shift.py), e.g. a wetter, softer lawn.
# Look-alike pairs on purpose: grass vs bush (both green foliage: bush is darker and coarser but
# feels completely different), and any terrain under the `leaves` overlay (world files put fallen
# leaves on sidewalk and on grass). Red and yellow bricks feel alike but look different.

terrains:
  cement_sidewalk:
    appearance: {pattern: slabs, colors: [[168, 172, 176], [150, 156, 160], [180, 182, 184]], scale: 1.5, contrast: 1.0}
    feel:
      vibration: [[45.0, 15.0, 0.05]]
      impulse_rate: 0.05
      impulse_gain: 0.4
      periodic: {spacing: 1.5, gain: 0.6}
      unevenness: 0.004
      compliance: 0.0
      sinkage_mean: 0.0
      sinkage_std: 0.001
      resistance: 0.0
      slip: 0.002
      contact_loss: 0.0
      drag: 0.0
      wheel_slip: 0.0
  pebble_sidewalk:
    appearance: {pattern: aggregate, colors: [[150, 160, 172], [110, 125, 140], [200, 205, 210], [80, 95, 120]], scale: 0.012, contrast: 1.0, image: gravel, image_weight: 0.25}
    feel:
      vibration: [[60.0, 25.0, 0.22], [30.0, 10.0, 0.08]]
      impulse_rate: 0.3
      impulse_gain: 0.5
      periodic: {spacing: 1.2, gain: 0.4}
      unevenness: 0.006
      compliance: 0.05
      sinkage_mean: 0.0
      sinkage_std: 0.0015
      resistance: 0.0
      slip: 0.003
      contact_loss: 0.0
      drag: 0.0
      wheel_slip: 0.0
  red_bricks:
    appearance: {pattern: bricks, colors: [[50, 60, 150], [40, 50, 125], [60, 75, 165]], mortar: [140, 145, 150], scale: 0.2, contrast: 1.0, image: brick, image_weight: 0.3}
    feel:
      vibration: [[38.0, 12.0, 0.12]]
      impulse_rate: 0.2
      impulse_gain: 0.6
      periodic: {spacing: 0.1, gain: 0.8}
      unevenness: 0.008
      compliance: 0.0
      sinkage_mean: 0.0
      sinkage_std: 0.001
      resistance: 0.0
      slip: 0.002
      contact_loss: 0.0
      drag: 0.0
      wheel_slip: 0.0
  yellow_bricks:
    appearance: {pattern: bricks, colors: [[90, 170, 200], [70, 150, 185], [110, 185, 210]], mortar: [120, 130, 135], scale: 0.22, contrast: 1.0, image: brick, image_weight: 0.3}
    feel:
      vibration: [[36.0, 12.0, 0.12]]
      impulse_rate: 0.2
      impulse_gain: 0.6
      periodic: {spacing: 0.11, gain: 0.8}
      unevenness: 0.008
      compliance: 0.0
      sinkage_mean: 0.0
      sinkage_std: 0.001
      resistance: 0.0
      slip: 0.002
      contact_loss: 0.0
      drag: 0.0
      wheel_slip: 0.0
  mulch:
    appearance: {pattern: chips, colors: [[40, 75, 130], [30, 55, 100], [60, 100, 155], [20, 35, 60]], scale: 0.04, contrast: 1.0}
    feel:
      vibration: [[12.0, 6.0, 0.10]]
      impulse_rate: 0.4
      impulse_gain: 0.25
      unevenness: 0.012
      compliance: 0.6
      sinkage_mean: 0.03
      sinkage_std: 0.01
      resistance: 2.0
      slip: 0.012
      contact_loss: 0.02
      drag: 0.05
      wheel_slip: 0.06
  grass:
    appearance: {pattern: blades, colors: [[40, 120, 70], [30, 95, 55], [60, 145, 95], [50, 110, 100]], scale: 0.03, contrast: 1.0, image: grass, image_weight: 0.35}
    feel:
      vibration: [[18.0, 8.0, 0.08]]
      impulse_rate: 0.15
      impulse_gain: 0.2
      unevenness: 0.010
      compliance: 0.45
      sinkage_mean: 0.015
      sinkage_std: 0.006
      resistance: 1.5
      slip: 0.008
      contact_loss: 0.01
      drag: 0.04
      wheel_slip: 0.05
  marble_rocks:
    appearance: {pattern: rocks, colors: [[200, 205, 210], [170, 175, 180], [225, 228, 230], [140, 145, 150]], scale: 0.09, contrast: 1.0, image: gravel, image_weight: 0.2}
    feel:
      vibration: [[25.0, 15.0, 0.25], [70.0, 30.0, 0.15]]
      impulse_rate: 4.0
      impulse_gain: 1.6
      unevenness: 0.05
      compliance: 0.1
      sinkage_mean: 0.005
      sinkage_std: 0.02
      resistance: 1.0
      slip: 0.025
      contact_loss: 0.05
      drag: 0.15
      wheel_slip: 0.08
  bush:
    appearance: {pattern: foliage, colors: [[42, 125, 72], [32, 100, 55], [58, 150, 92], [38, 110, 80]], scale: 0.06, contrast: 1.0, image: grass, image_weight: 0.25}
    feel:
      vibration: [[6.0, 4.0, 0.18]]
      impulse_rate: 0.8
      impulse_gain: 0.3
      unevenness: 0.03
      compliance: 0.85
      sinkage_mean: 0.08
      sinkage_std: 0.03
      resistance: 9.0
      slip: 0.03
      contact_loss: 0.15
      drag: 0.3
      wheel_slip: 0.2
  dirt:
    appearance: {pattern: soil, colors: [[60, 95, 130], [45, 75, 105], [80, 115, 150]], scale: 0.02, contrast: 1.0, image: gravel, image_weight: 0.15}
    feel:
      vibration: [[22.0, 10.0, 0.10]]
      impulse_rate: 0.6
      impulse_gain: 0.45
      unevenness: 0.015
      compliance: 0.3
      sinkage_mean: 0.008
      sinkage_std: 0.004
      resistance: 0.3
      slip: 0.01
      contact_loss: 0.0
      drag: 0.03
      wheel_slip: 0.04
  # Not in any training world: the unseen terrain of the novelty experiment (README "Unseen terrain",
  # config/worlds/env_sand.yaml). Appended last so that the other terrains keep their ids.
  sand:
    appearance: {pattern: sand, colors: [[150, 190, 215], [125, 168, 198], [170, 205, 228]], scale: 0.08, contrast: 1.0}
    feel:
      vibration: [[9.0, 6.0, 0.05]]
      impulse_rate: 0.05
      impulse_gain: 0.1
      unevenness: 0.02
      compliance: 0.75
      sinkage_mean: 0.05
      sinkage_std: 0.02
      resistance: 3.0
      slip: 0.04
      contact_loss: 0.0
      drag: 0.2
      wheel_slip: 0.25

# Visual overlays that hide the terrain's own look without changing its feel.
overlays:
  leaves:
    colors: [[40, 110, 190], [30, 80, 150], [50, 150, 210], [35, 60, 110], [60, 130, 160]]
    scale: 0.05        # m, leaf length
    # density (fraction of ground covered) is set per region in the world file
