# The Jackal table (README "The Jackal"): Table 1's environments, trial starts and judging, driven by
# the wheeled Jackal (config/jackal.yaml: its camera 0.45 m high, 20 deg down, a 4 m x +-2 m BEV, IMU
# only). Run with Spot-trained models in --work for the zero-shot row, or with Jackal bags as --train
# (and a --work of their own) for STERLING-Jackal.
robot: jackal
trials: 5
seed: 0
min_traverse: 0.5
time_per_metre: 4.0
time_extra: 30.0
epochs: 20
cost_epochs: 20
methods: [geometric, sterling]
envs:
- {name: "1", world: env1}
- {name: "2", world: env2}
- {name: "3", world: env3}
- {name: "4", world: env4}
- {name: "5", world: env5}
- {name: "6 (a)", world: env6, variant: a}
- {name: "6 (b)", world: env6, variant: b}
