# Table 1 under a shifted look (issue 12, README "Shifted look"): the same environments, trial starts,
# demonstrations and judging, each environment's world replaced by its `_shifted` twin (the same
# layout and labels under another appearance, config/worlds/envN_shifted.yaml). The models are the
# ones trained for Table 1 (campus, the unshifted look).
robot: spot
trials: 5                 # per environment and method; start pose and sensor noise differ per trial
seed: 0                   # trial starts and simulator seeds derive from it
min_traverse: 0.5         # m driven on a terrain before it counts as traversed (half a Spot body length)
time_per_metre: 4.0       # s of time limit per metre of start-goal distance ...
time_extra: 30.0          # ... plus this, s
epochs: 20                # training epochs of the STERLING and SE-R-like encoders (prepare step)
cost_epochs: 20           # epochs of the fully-supervised and RCA-like cost models (the encoders' budget; with --val the epoch of lowest held-out MSE is kept)
methods: [geometric, rca, ser, supervised, sterling]
envs:
- {name: "1", world: env1_shifted}
- {name: "2", world: env2_shifted}
- {name: "3", world: env3_shifted}
- {name: "4", world: env4_shifted}
- {name: "5", world: env5_shifted}
- {name: "6 (a)", world: env6_shifted, variant: a}
- {name: "6 (b)", world: env6_shifted, variant: b}
