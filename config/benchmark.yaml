# The closed-loop preference-alignment benchmark (`python3 -m sterling benchmark`), laid out like
# the paper's Table 1. Each environment's start, goal, start noise and operator preferences are in
# its world file (config/worlds/ENV.yaml, section evaluation).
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
- {name: "1", world: env1}
- {name: "2", world: env2}
- {name: "3", world: env3}
- {name: "4", world: env4}
- {name: "5", world: env5}
- {name: "6 (a)", world: env6, variant: a}
- {name: "6 (b)", world: env6, variant: b}
