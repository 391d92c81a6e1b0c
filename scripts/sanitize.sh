#!/usr/bin/env bash
# Sanitizers and fuzzing: builds the ROS-free core, the TorchScript model loader, their gtests and
# the libFuzzer targets of test/fuzz/ with clang-14 and AddressSanitizer + UndefinedBehaviorSanitizer
# into _build/sanitize (test/fuzz/CMakeLists.txt), runs every gtest, then every fuzz target on its
# committed corpus (test/fuzz/corpus/<target>/) for a fixed number of runs. Writes one JUnit file per
# gtest binary (asan-<test>.xml) and per fuzz target (fuzz-<target>.xml) for scripts/test_summary.py,
# prints one line each and exits non-zero when anything failed. scripts/test.sh calls it.
#
#   scripts/sanitize.sh                       the CI stage (fixed runs per target, seed 1)
#   scripts/sanitize.sh --fuzz-seconds 600    fuzz each target for 600 s instead (random seed; the
#                                             working corpus is kept and grows from run to run)
#   scripts/sanitize.sh --runs 100000         N runs per target instead of the CI counts
#   scripts/sanitize.sh --only fuzz_navigator --fuzz-seconds 60   some targets only, no gtests
#   scripts/sanitize.sh --no-fuzz             build and gtests only
#   scripts/sanitize.sh --build-only          build only (scripts/test.sh builds in the background
#                                             while the rostests run, then runs the stage)
#   options: --results DIR (JUnit files; default _build/sanitize/results), --jobs N (build and
#            parallel fuzz runs; default STERLING_JOBS or the number of cores)
#
# New inputs the fuzzers find go to _build/sanitize/fuzz/<target>/corpus (not committed; emptied
# before a fixed-runs run so that CI starts from the committed seeds only), crashes, leaks, OOMs and
# timeouts to _build/sanitize/fuzz/<target>/{crash,leak,oom,timeout}-* (rerun: _build/sanitize/<target> FILE).
set -eo pipefail
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="$root/_build/sanitize"
results="$build/results"
jobs=${STERLING_JOBS:-$(nproc)}
seconds=""
runs_override=""
only=()
fuzz=1
gtests=1
build_only=0

# Runs per target in CI: 5-15 s each on a loaded 2-core machine; the whole stage took 4.5 min there
# (3.3 min of it the clean build).
declare -A ci_runs=(
  [fuzz_arc_planner]=3000
  [fuzz_bag_reader]=200
  [fuzz_camera_bev]=5000
  [fuzz_costmap_tiler]=50000
  [fuzz_image_check]=300000
  [fuzz_model_reader]=400
  [fuzz_navigator]=2500
  [fuzz_preference_order]=20000
  [fuzz_spectral_window]=4000
  [fuzz_viewpoint_buffer]=2000
)
default_runs=2000

while [ $# -gt 0 ]; do
  case "$1" in
    --fuzz-seconds) seconds=$2; shift 2 ;;
    --runs) runs_override=$2; shift 2 ;;
    --only) only+=("$2"); gtests=0; shift 2 ;;
    --no-fuzz) fuzz=0; shift ;;
    --build-only) build_only=1; shift ;;
    --results) results=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "sanitize.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
mkdir -p "$results"
logs="$build/logs"
mkdir -p "$logs"

# A JUnit file with one test case: junit FILE SUITE CASE SECONDS [FAILURE_LOG]
junit() {
  /usr/bin/python3 - "$@" <<'EOF'
import sys
from xml.sax.saxutils import escape, quoteattr
path, suite, case, secs = sys.argv[1:5]
log = sys.argv[5] if len(sys.argv) > 5 else None
body = ""
if log:
    try:
        text = open(log, errors="replace").read()[-20000:]
    except OSError as e:
        text = str(e)
    body = f'<failure message={quoteattr("see " + log)}>{escape(text)}</failure>'
with open(path, "w") as f:
    f.write(f'<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name={quoteattr(suite)} tests="1" '
            f'failures="{1 if log else 0}" errors="0" skipped="0" time="{secs}">\n'
            f'  <testcase classname={quoteattr(suite)} name={quoteattr(case)} time="{secs}">{body}</testcase>\n'
            f'</testsuite>\n')
EOF
}

elapsed() {  # seconds since a `date +%s%N`, one decimal
  local d=$(( ($(date +%s%N) - $1) / 100000000 ))
  echo "$(( d / 10 )).$(( d % 10 ))"
}

t0=$(date +%s)
# --- build ----------------------------------------------------------------------------------------
if ! command -v clang++-14 >/dev/null; then
  echo "sanitize.sh: clang++-14 not found (scripts/setup.sh installs clang-14 and libclang-rt-14-dev)" >&2
  junit "$results/asan-build.xml" asan build 0 /dev/null
  exit 1
fi
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root/test/fuzz" -B "$build" -DCMAKE_CXX_COMPILER=clang++-14 >"$logs/configure.log" 2>&1 || {
    tail -n 30 "$logs/configure.log" >&2
    junit "$results/asan-build.xml" asan configure 0 "$logs/configure.log"
    exit 1
  }
fi
echo "sanitize.sh: building the ASan + UBSan core, model loader, gtests and fuzz targets (-j $jobs)"
if ! cmake --build "$build" -j "$jobs" >"$logs/build.log" 2>&1; then
  grep -E "error|Error" "$logs/build.log" | head -n 20 >&2 || true
  echo "sanitize.sh: build failed (full log: $logs/build.log)" >&2
  junit "$results/asan-build.xml" asan build 0 "$logs/build.log"
  exit 1
fi
t_build=$(( $(date +%s) - t0 ))
echo "sanitize.sh: built in ${t_build} s"
[ "$build_only" = 0 ] || exit 0
# The binaries must run the instrumented core and model loader, never the Release ones of _build/devel.
loaded=$(ldd "$build/test_se2" "$build/test_torch_cost_model" 2>&1 || true)
for lib in sterling_core_sanitize sterling_model_sanitize; do
  if ! grep -q "lib$lib.so => $build/" <<<"$loaded"; then
    echo "sanitize.sh: the test binaries do not load lib$lib.so from $build:" >&2
    grep sterling <<<"$loaded" >&2 || true
    junit "$results/asan-build.xml" asan "instrumented libraries" 0 /dev/null
    exit 1
  fi
done

# Sanitizer settings. Leak checking is on (LSan). libtorch, OpenCV, rosbag and gtest are Debian's,
# not instrumented: ASan still sees their heap use through malloc. One suppression, for one target:
# test/fuzz/lsan_libtorch.supp (a leak inside libtorch on damaged archives).
export ASAN_OPTIONS="detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:abort_on_error=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export TMPDIR="$build/tmp"
mkdir -p "$TMPDIR"
failed=0

# --- gtests ---------------------------------------------------------------------------------------
if [ "$gtests" = 1 ]; then
  echo "== gtests under ASan + UBSan"
  while IFS= read -r t; do
    [ -n "$t" ] || continue
    xml="$results/asan-$t.xml"
    rm -f "$xml"
    s=$(date +%s%N)
    rc=0
    "$build/$t" --gtest_output="xml:$xml" >"$logs/$t.log" 2>&1 || rc=$?
    secs=$(elapsed "$s")
    summary=$(grep -E '^\[  (PASSED|FAILED)  \]' "$logs/$t.log" | head -n 1 || true)
    if [ "$rc" != 0 ]; then
      # A sanitizer report aborts the binary (no XML) or comes after it at exit (leaks): record it.
      failed=1
      junit "$results/asan-$t-exit.xml" asan "$t (exit code $rc)" "$secs" "$logs/$t.log"
      echo "  FAILED $t (exit $rc, ${secs} s): $(grep -m1 -E 'ERROR: |runtime error:|FAILED' "$logs/$t.log" || true)"
      echo "         log: $logs/$t.log"
    else
      echo "  ok     $t (${secs} s) ${summary#*]}"
    fi
  done <"$build/gtests.txt"
fi

# --- fuzz targets ---------------------------------------------------------------------------------
run_fuzz() {  # run_fuzz TARGET -> fuzz-TARGET.xml
  local f=$1 dir="$build/fuzz/$1" log="$logs/$1.log" args rc=0 s secs execs
  rm -rf "$dir"/crash-* "$dir"/leak-* "$dir"/oom-* "$dir"/timeout-*
  [ -n "$seconds" ] || rm -rf "$dir/corpus"
  mkdir -p "$dir/corpus"
  if [ -n "$seconds" ]; then
    args=(-max_total_time="$seconds")
  else
    args=(-runs="${runs_override:-${ci_runs[$f]:-$default_runs}}" -seed=1)
  fi
  local lsan=""
  [ "$f" != fuzz_model_reader ] || lsan="suppressions=$root/test/fuzz/lsan_libtorch.supp"
  s=$(date +%s%N)
  # -timeout is wall time per input. The stage runs at nice 19 beside whatever else the machine
  # does: on this session's loaded CI run the fuzzers got a fortieth of their unloaded speed, so an
  # input of 1 s would have taken 40. Every target's slowest input takes under a second unloaded;
  # 120 s still catches a hang.
  LSAN_OPTIONS="$lsan" "$build/$f" "${args[@]}" -timeout=120 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$dir/" "$dir/corpus" "$root/test/fuzz/corpus/$f" >"$log" 2>&1 || rc=$?
  secs=$(elapsed "$s")
  execs=$(grep -m1 -o 'number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  if [ "$rc" != 0 ]; then
    junit "$results/fuzz-$f.xml" fuzz "$f ($execs runs)" "$secs" "$log"
    echo "  FAILED $f after $execs runs (exit $rc, ${secs} s): $(grep -m1 -E 'ERROR: |runtime error:|invariant violated' "$log" || true)"
    echo "         log: $log; reproduce: $build/$f $(ls "$dir"/crash-* "$dir"/leak-* "$dir"/oom-* "$dir"/timeout-* 2>/dev/null | head -n 1)"
    return 1
  fi
  junit "$results/fuzz-$f.xml" fuzz "$f ($execs runs)" "$secs"
  echo "  ok     $f: $execs runs in ${secs} s, $(grep -E '^#[0-9]+' "$log" | tail -n 1 | grep -o 'cov: [0-9]* ft: [0-9]*' || true)"
}

if [ "$fuzz" = 1 ]; then
  if [ ${#only[@]} -gt 0 ]; then targets=("${only[@]}"); else mapfile -t targets <"$build/fuzz_targets.txt"; fi
  if [ -n "$seconds" ]; then how="$seconds s each"; else how="${runs_override:-fixed} runs each, seed 1"; fi
  echo "== fuzz targets ($how, $jobs at a time)"
  for f in "${targets[@]}"; do
    [ -n "$f" ] || continue
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do sleep 0.2; done
    mkdir -p "$build/fuzz/$f"
    echo 1 >"$build/fuzz/$f/status"
    ( rc=0; run_fuzz "$f" || rc=$?; echo "$rc" >"$build/fuzz/$f/status" ) &
  done
  wait
  for f in "${targets[@]}"; do
    [ -z "$f" ] || [ "$(cat "$build/fuzz/$f/status")" = 0 ] || failed=1
  done
fi

echo "sanitize.sh: finished in $(( $(date +%s) - t0 )) s (build ${t_build} s)"
exit "$failed"
