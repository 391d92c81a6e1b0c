#!/usr/bin/env bash
# rviz screenshot of the pipeline in the closed-loop simulator (Xvfb, software OpenGL):
#   scripts/rviz_screenshot.sh MODEL.pt [OUT.png] [WORLD]
# Starts sim.launch with the model, sends a goal 10 m ahead, waits, and grabs the screen.
set -eo pipefail
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
model=${1:?usage: rviz_screenshot.sh MODEL.pt [OUT.png] [WORLD]}
out=${2:-$root/docs/rviz.png}
world=${3:-env1}
# The package's own packages and build, plus rviz and a virtual screen (setup.sh: idempotent, sudo
# when not root, apt's log shown on failure).
bash "$root/scripts/setup.sh" rviz xvfb imagemagick
# shellcheck disable=SC1091
source "$root/_build/devel/setup.bash"
export ROS_IP=127.0.0.1 ROS_HOSTNAME=127.0.0.1 ROS_MASTER_URI=http://127.0.0.1:11399 ROS_HOME=${ROS_HOME:-$root/_build/ros_home}
export DISPLAY=:97 LIBGL_ALWAYS_SOFTWARE=1
pids=()
cleanup() { for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT
Xvfb :97 -screen 0 1400x900x24 >/dev/null 2>&1 & pids+=($!)
roscore -p 11399 >/dev/null 2>&1 & pids+=($!)
sleep 3
roslaunch sterling sim.launch world:="$world" model:="$model" >/tmp/sterling_rviz_launch.log 2>&1 & pids+=($!)
sleep 8
rviz -d "$root/config/sterling.rviz" >/tmp/sterling_rviz.log 2>&1 & pids+=($!)
sleep 6
rostopic pub -1 /move_base_simple/goal geometry_msgs/PoseStamped \
  '{header: {frame_id: odom}, pose: {position: {x: 10.0, y: 0.0}, orientation: {w: 1.0}}}' >/dev/null
sleep 12
import -window root "$out"
echo "wrote $out"
