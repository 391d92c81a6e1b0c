#!/usr/bin/env bash
# The main job in one command, on the built-in simulated data (README command 1):
#   install + build -> simulate a small campus training set -> extract -> train STERLING (fast
#   preset) -> cluster -> a preset operator ranking -> fit the cost head -> export TorchScript ->
#   the full nodelet pipeline drives the closed-loop simulator in Env. 1 to its goal.
# Prints whether the goal was reached, the time, the terrains traversed and the pictures written.
#
#   scripts/demo.sh                 outputs in _demo/ (reuses finished steps; DEMO_FRESH=1 redoes all)
#   DEMO_DIR=/tmp/d scripts/demo.sh elsewhere
#   DEMO_WORLD=env6 DEMO_EPOCHS=30 ...   another evaluation world / more epochs
set -eo pipefail
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH   # Debian's python3 first
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${DEMO_DIR:-$root/_demo}
world=${DEMO_WORLD:-env1}
epochs=${DEMO_EPOCHS:-20}
seed=${DEMO_SEED:-1}
# The operator's ranking (the same as Env. 1-5's preferences in config/worlds): sidewalks and bricks
# first, then dirt, mulch, grass, marble rocks, bush. A simulated operator applies it to the
# clusters by the terrain most of their patches are (`rank --order-terrains`); on a real robot
# you would rank the cluster grids on the page `python3 -m sterling rank --clusters ...` serves.
ranking=${DEMO_RANKING:-"cement_sidewalk=pebble_sidewalk=red_bricks=yellow_bricks>dirt>mulch>grass>marble_rocks>bush"}
t0=$(date +%s)

bash "$root/scripts/setup.sh"
# shellcheck disable=SC1091
source "$root/_build/devel/setup.bash"
export ROS_HOME="$out/ros_home" ROS_LOG_DIR="$out/ros_home/log" PYTHONDONTWRITEBYTECODE=1
[ -n "${DEMO_FRESH:-}" ] && rm -rf "$out"
mkdir -p "$out"
sterling() { /usr/bin/python3 -m sterling "$@"; }
step() { echo; echo "== [$(( ($(date +%s) - t0) / 60 )) min] $*"; }

step "simulate: 9 terrains x 2 trajectories of 75 s in the campus world (1 train, 1 validation each)"
sterling simulate --recipe paper --world campus --scale 0.25 --trajectories 2 --seed "$seed" --out "$out/bags"

step "extract: multi-viewpoint patches + IPT spectra (the C++ core through pybind11)"
sterling extract "$out/bags/train" --out "$out/data/train"
sterling extract "$out/bags/val" --out "$out/data/val"

step "train STERLING (VICReg: viewpoint invariance + multi-modal correlation), $epochs epochs"
if [ ! -f "$out/run/model.pt" ]; then  # --resume: an interrupted earlier demo continues from its checkpoint
  sterling train "$out/data/train" --val "$out/data/val" --out "$out/run" --epochs "$epochs" --seed 0 --resume
fi

step "cluster the features (k by silhouette)"
# cluster refuses a folder holding an earlier result (it would number the clusters anew): the demo
# keeps its clusters while they are of the model it has, and clusters again after a new training.
[ "$out/run/model.pt" -nt "$out/clusters/clusters.yaml" ] && rm -rf "$out/clusters"
if [ ! -f "$out/clusters/clusters.yaml" ]; then
  sterling cluster --model "$out/run/model.pt" --data "$out/data/train" --out "$out/clusters"
fi

step "rank the clusters: preset operator ranking $ranking"
sterling rank --clusters "$out/clusters" --order-terrains "$ranking"

step "fit the cost head (rank regression on the operator tiers, checked on the validation data) and export one TorchScript file"
sterling fit-utility --model "$out/run/model.pt" --clusters "$out/clusters" \
  --preferences "$out/clusters/preferences.yaml" --data "$out/data/train" --val "$out/data/val" --out "$out/utility.pt"
sterling export --model "$out/run/model.pt" --utility "$out/utility.pt" --data "$out/data/train" --out "$out/sterling.pt"

step "drive: roslaunch sterling sim.launch world:=$world model:=$out/sterling.pt (BEV, IPT, costmap, planner nodelets)"
rc=0
sterling drive --world "$world" --model "$out/sterling.pt" --out "$out/drive" --seed 0 | tee "$out/drive.txt" || rc=$?

echo
echo "== outcome ($(( $(date +%s) - t0 )) s wall in total)"
cat "$out/drive.txt"
echo "cluster grids: $out/clusters/clusters.png (one per cluster: $out/clusters/cluster_*.png)"
echo "t-SNE of the features: $out/clusters/tsne.png"
echo "training losses: $out/run/losses.png"
echo "model: $out/sterling.pt   (roslaunch sterling sim.launch world:=$world model:=$out/sterling.pt to watch it in rviz)"
exit "$rc"
