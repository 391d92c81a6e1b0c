#!/usr/bin/env bash
# Installs and builds (scripts/setup.sh), then runs every test suite: gtest (core, no roscore),
# rostest (nodelets and pipeline, each with its own master on loopback) and pytest (training
# package). Prints one summary line per suite and exits non-zero if anything failed or did not run.
#
#   scripts/test.sh                 everything
#   scripts/test.sh -k periodogram  extra arguments go to pytest
set -eo pipefail
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH   # Debian's python3 first
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="$root/_build"
t_start=$(date +%s)

bash "$root/scripts/setup.sh"

# shellcheck disable=SC1091
source "$build/devel/setup.bash"   # not under `set -u`: catkin's setup.bash reads unset variables
export ROS_IP=127.0.0.1 ROS_HOSTNAME=127.0.0.1
export ROS_HOME="$build/ros_home" ROS_LOG_DIR="$build/ros_home/log"
export PYTHONDONTWRITEBYTECODE=1
results="$build/test_results"
rm -rf "$results"
mkdir -p "$results/sterling"

jobs=${STERLING_JOBS:-$(nproc)}
echo "== building tests"
cmake --build "$build" --target tests -j "$jobs"

# Sanitizers and fuzzing (scripts/sanitize.sh, its own clang build in _build/sanitize): every core
# gtest and the model loader's test under ASan + UBSan (asan-*.xml), every fuzz target for a fixed
# number of runs on its committed corpus (fuzz-*.xml). STERLING_SKIP_SANITIZE=1 leaves it out.
# The whole stage runs in the background at low priority, beside the rostests (they mostly wait on
# simulated time and leave about one of two cores idle: measured 3.5 min at 102 % CPU) and then
# pytest: the build at nice 10, its tests and fuzzing at nice 19, so they take the CPU the other
# suites leave idle (the rostests' waits, pytest's last minutes on one worker) and barely any of the
# rest (CFS gives a nice-19 process 1.5 % of a core against a busy nice-0 one). Its output is
# printed after pytest, where it waits for it.
sanitize_pid=""
sanitize_log="$build/sanitize/background.log"
if [ -z "${STERLING_SKIP_SANITIZE:-}" ]; then
  mkdir -p "$build/sanitize"
  ( nice -n 10 bash "$root/scripts/sanitize.sh" --build-only --results "$results/sterling" --jobs "$jobs" \
      && nice -n 19 bash "$root/scripts/sanitize.sh" --results "$results/sterling" --jobs "$jobs" ) \
    >"$sanitize_log" 2>&1 &
  sanitize_pid=$!
fi

echo "== gtest and rostest (catkin run_tests)"
# run_tests exits 0 even when tests fail; the summary below reads the result files instead.
cmake --build "$build" --target run_tests -j 1 || true

echo "== pytest"
# Test files in parallel processes (python3-pytest-xdist), each file in one process (--dist loadfile
# keeps a module's fixtures to one process), the end-to-end file first: it is the longest.
pytest_workers=${STERLING_PYTEST_WORKERS:-$(( jobs < 4 ? jobs : 4 ))}
# torch's threads per pytest process: the cores shared out among them (a command given 0 threads
# takes OMP_NUM_THREADS, sterling/threads.py): one torch thread trains in 0.8x the CPU of two (README
# "OpenBLAS's thread pool"), and the pytest processes already fill the cores.
omp_threads=${OMP_NUM_THREADS:-$(( jobs / pytest_workers > 0 ? jobs / pytest_workers : 1 ))}
pytest_rc=0
OMP_NUM_THREADS="$omp_threads" /usr/bin/python3 -m pytest -n "$pytest_workers" --dist loadfile "$root/training/tests/test_end_to_end.py" \
  "$root/training/tests" -q -p no:cacheprovider --junitxml="$results/sterling/pytest-training.xml" "$@" \
  || pytest_rc=$?
if [ "$pytest_rc" != 0 ] && [ "$pytest_rc" != 1 ]; then
  echo "pytest exited with $pytest_rc (5 = no tests collected, 2-4 = usage or internal error)"
fi

sanitize_rc=0
if [ -n "$sanitize_pid" ]; then
  echo "== sanitizers and fuzzing (scripts/sanitize.sh, in the background since the rostests)"
  wait "$sanitize_pid" || sanitize_rc=$?
  cat "$sanitize_log"
fi

# Result files each suite must produce, as registered by CMakeLists.txt.
expect=(--expect pytest=1)
while IFS= read -r line; do expect+=(--expect "$line"); done < "$build/expected_tests.txt"
if [ -z "${STERLING_SKIP_SANITIZE:-}" ]; then  # one file per gtest binary and per fuzz target
  shopt -s nullglob
  san_tests=("$root"/test/core/test_*.cpp "$root"/test/fuzz/test_*.cpp)
  fuzz_targets=("$root"/test/fuzz/fuzz_*.cpp)
  shopt -u nullglob
  expect+=(--expect "asan=${#san_tests[@]}" --expect "fuzz=${#fuzz_targets[@]}")
fi

echo
echo "== summary ($(( $(date +%s) - t_start )) s including set-up)"
rc=0
/usr/bin/python3 "$root/scripts/test_summary.py" "$results" "${expect[@]}" || rc=1
catkin_test_results "$results" >/dev/null 2>&1 || rc=1
[ "$pytest_rc" = 0 ] || rc=1
[ "$sanitize_rc" = 0 ] || rc=1
if [ "$rc" = 0 ]; then echo "ALL TESTS PASSED"; else echo "TESTS FAILED"; fi
exit "$rc"
