# The unseen-terrain experiment (README "Unseen terrain"): `python3 -m sterling benchmark --config
# config/benchmark_novelty.yaml ...`. One environment whose straight route crosses sand, a terrain
# in no training world; STERLING's models with novelty scoring on (sterling-novelty) and off (sterling).
robot: spot
trials: 5
seed: 0
min_traverse: 0.5
time_per_metre: 4.0
time_extra: 30.0
epochs: 20
cost_epochs: 20
methods: [geometric, sterling, sterling-novelty]
envs:
- {name: "sand", world: env_sand}
