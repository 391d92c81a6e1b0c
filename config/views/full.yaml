# The full view: a BEV over what the Spot's front camera sees of the ground ahead, loaded on top of
# config/ROBOT.yaml into the BEV nodelet (roslaunch sterling sterling.launch view:=full). Only the
# BEV's extent changes; its resolution (and so the model's 0.5 m patches) stays. Cost and what it
# buys: README "Full view" (bench/runtime_bench.py measures it next to the 5 m x +-2.5 m default).
bev:
  x_max: 8.0                    # m, farthest ground ahead of base_link (default 5.0)
  half_width: 4.0               # m, to each side (default 2.5)
