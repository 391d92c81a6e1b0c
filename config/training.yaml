# Defaults of the offline commands (python3 -m sterling extract | train | evaluate | cluster |
# fit-utility | export). Pass another file with --config; command-line options override it.
extract:
  skip_start: 5.0          # s at the start of each bag not sampled (authors' code)
  sample_spacing: 0.2      # m of travel between samples
  min_patches: 2           # viewpoints a sample needs (paper: 2 to 20)
  max_patches: 20          # viewpoints stored per sample at most
  label_tolerance: 0.1     # s, ground-truth label to sample distance

train:                     # the paper's hyperparameter table unless noted
  method: sterling         # sterling | rae | ser | random
  objective: vi+mm         # vi+mm | vi | mm
  loss_weights: paper      # paper: L_VI + L_MM; code: 0.5 L_VI + 0.5 L_MM
  epochs: 50
  batch_size: 128
  lr: 3.0e-4
  weight_decay: 5.0e-5
  optimizer: adam          # adam (paper) | adamw (authors' code)
  seed: 0
  augment: true            # flips, shift-scale-rotate, perspective (authors' code)
  photometric_exposure: 0.0       # std of a log-exposure gain per view (neither paper nor code; 0 = off)
  photometric_white_balance: 0.0  # std of a per-channel gain per view (neither paper nor code; 0 = off)
  ipt_log: false           # log10 before min-max normalisation (neither paper nor code)
  activation: relu         # relu (paper) | mish (authors' code)
  threads: 0               # 0 = all cores (OMP_NUM_THREADS when set)
  device: auto             # auto | cpu | cuda
  rae_beta: 1.0e-3
  ser_clusters: 0          # 0 = by silhouette over 2..12
  ser_embedding: learned   # learned: cluster a time-contrastive IPT embedding (Zurn et al.) | raw: the spectra

cluster:
  k_max: 19                # k-means for k = 2..k_max (authors), best silhouette
  n_init: 20
  examples: 16             # example patches per cluster in the PNG grids
  seed: 0

utility:
  epochs: 300
  lr: 1.0e-3
  margin: 1.0              # utility gap between adjacent preference tiers
  seed: 0
