#!/usr/bin/env bash
# Installs what sterling needs from Debian 12's own packages, then builds the catkin package in
# Release into _build/ (git-ignored; not "build/": rosrun ignores executables below
# <package>/build/). Idempotent: a second run installs nothing and only runs an incremental build. Prints the one `source` line that puts the package on ROS and Python paths.
#
#   scripts/setup.sh            install (if needed) + build
#   scripts/setup.sh PKG ...    also these Debian packages (e.g. rviz_screenshot.sh: rviz xvfb imagemagick)
#   STERLING_SKIP_APT=1 ...     build only (no package check)
#   STERLING_JOBS=N ...         parallel build jobs (default: number of cores)
set -eo pipefail
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH   # Debian's python3 first: see README "Platform"
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="$root/_build"

# Debian packages (names verified on Debian 12; ROS 1 comes from Debian, not /opt/ros).
packages=(
  build-essential cmake pkg-config
  # ROS 1 (ros_comm 1.15), catkin, nodelets, tf2, images, bags, tests
  ros-core-dev catkin ros-message-generation ros-message-runtime
  libnodeletlib-dev libnodelet-dev libnodeletlib-tools python3-nodelet pluginlib-dev libclass-loader-dev
  libtf2-ros-dev libtf2-eigen-dev libtf2-geometry-msgs-dev python3-tf2-ros python3-tf2-msgs
  libcv-bridge-dev python3-cv-bridge libimage-transport-dev
  librosbag-dev python3-rosbag librostest-dev python3-rostest python3-roslaunch rosbash
  libsensor-msgs-dev libnav-msgs-dev python3-nav-msgs libgeometry-msgs-dev
  libvisualization-msgs-dev python3-visualization-msgs libstd-srvs-dev python3-std-srvs
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  libdiagnostic-msgs-dev python3-diagnostic-msgs libdiagnostic-updater-dev
  # C++ libraries
  libopencv-dev libeigen3-dev pybind11-dev libtorch-dev libgtest-dev nlohmann-json3-dev
  liblog4cxx-dev  # the nodelets' safe ~get_loggers (src/ros/logger_service.cpp)
  # Python (Debian's /usr/bin/python3)
  python3-pybind11 python3-torch python3-numpy python3-scipy python3-opencv python3-yaml python3-tqdm
  python3-sklearn python3-matplotlib python3-skimage python3-pytest python3-pytest-xdist
  # the ranking page's end-to-end test (headless Chromium through Selenium)
  chromium chromium-driver python3-selenium
  # scripts/sanitize.sh: clang + libFuzzer/ASan/UBSan runtimes; the bag fuzz target's ROS pieces
  clang-14 libclang-rt-14-dev libtopic-tools-dev python3-gencpp
)

packages+=("$@")

if [ -z "${STERLING_SKIP_APT:-}" ]; then
  # dpkg-query exits 1 when some package is unknown to it: that is the case we handle below.
  installed=$( { dpkg-query -W -f='${db:Status-Abbrev} ${Package}\n' "${packages[@]}" 2>/dev/null || true; } \
              | awk '$1 == "ii" {print $2}' | sed 's/:.*//' | sort -u)
  missing=()
  for p in "${packages[@]}"; do
    grep -qx "$p" <<<"$installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    sudo=""
    if [ "$(id -u)" != 0 ]; then
      command -v sudo >/dev/null || { echo "setup.sh: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
      sudo=sudo
    fi
    echo "setup.sh: installing ${#missing[@]} Debian packages: ${missing[*]}"
    t0=$(date +%s)
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" \
      >"${TMPDIR:-/tmp}/sterling-apt.log" 2>&1 || {
        tail -n 30 "${TMPDIR:-/tmp}/sterling-apt.log" >&2
        echo "setup.sh: apt-get install failed (full log: ${TMPDIR:-/tmp}/sterling-apt.log)" >&2
        exit 1
      }
    echo "setup.sh: installed in $(( $(date +%s) - t0 )) s"
  else
    echo "setup.sh: all ${#packages[@]} Debian packages present"
  fi
fi

jobs=${STERLING_JOBS:-$(nproc)}
t0=$(date +%s)
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" \
    -DCMAKE_BUILD_TYPE=Release \
    -DCATKIN_DEVEL_PREFIX="$build/devel" \
    -DCMAKE_INSTALL_PREFIX="$build/install" \
    -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
    -DCATKIN_ENABLE_TESTING=ON
fi
touch "$build/CATKIN_IGNORE"   # keeps rospack from crawling the build tree
cmake --build "$build" -j "$jobs"
echo "setup.sh: build finished in $(( $(date +%s) - t0 )) s"
echo
echo "To use sterling in this shell (rosrun/roslaunch sterling ..., /usr/bin/python3 -c 'import sterling'):"
echo "  source $build/devel/setup.bash"
