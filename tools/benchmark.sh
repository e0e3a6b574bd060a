#!/usr/bin/env bash
# Benchmark: runs scenes single-threaded, each several times, and prints the
# median (and range) of particle-steps per second of wall time and of CPU
# time; for a quasi-static scene also the relaxation steps per equilibrium and
# the wall time per curve. The figures are read from each run's summary.json
# (the CPU time from the shell's `time`).
#
# Usage: tools/benchmark.sh [--runs K] [--native] [--set KEY=VALUE ...] [SCENE ...]
#   SCENE     50, 150, 300 or 1000 (data/scenes/bench_deposition_N<n>.json),
#             quasi_static (data/scenes/study_quasi_static/published_afm_quasi_static.json,
#             about 5 minutes a run), or the path of a scene file.
#             Default: the four deposition scenes.
#   --runs K  runs per scene (default 3).
#   --native  builds in build-native/ with -DSOOTFIT_NATIVE=ON and runs that build
#             (default: build/, or SOOTFIT_BUILD_DIR, with SOOTFIT_NATIVE off).
#   --set     passed to every run (sootfit simulate --set).
# SOOTFIT_EXE=path runs that executable instead, without building (an older
# build to compare with).
# The load average is printed before and after: other work on the machine
# slows the runs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
runs=3
native=OFF
sets=()
scenes=()
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --native) native=ON; shift ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) scenes+=("$1"); shift ;;
  esac
done
[ ${#scenes[@]} -gt 0 ] || scenes=(50 150 300 1000)
if [ "$native" = ON ]; then
  build_dir=$root/build-native
else
  build_dir=${SOOTFIT_BUILD_DIR:-$root/build}
fi
exe=${SOOTFIT_EXE:-}
if [ -z "$exe" ]; then
  # The command-line program only (tools/build.sh builds the tests too).
  bash "$root/tools/setup.sh" >/dev/null
  cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DSOOTFIT_NATIVE=$native >/dev/null
  cmake --build "$build_dir" -j"$(nproc)" --target sootfit >/dev/null
  exe=$build_dir/sootfit
fi

scene_file() {
  case "$1" in
    quasi_static) echo "$root/data/scenes/study_quasi_static/published_afm_quasi_static.json" ;;
    *.json) echo "$1" ;;
    *) echo "$root/data/scenes/bench_deposition_N$1.json" ;;
  esac
}

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
if [ -n "${SOOTFIT_EXE:-}" ]; then
  echo "executable: $exe, $runs runs per scene"
else
  echo "build: $build_dir (SOOTFIT_NATIVE=$native), commit $(git -C "$root" rev-parse --short HEAD), $runs runs per scene"
fi
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for scene in "${scenes[@]}"; do
  file=$(scene_file "$scene")
  name=$(basename "$file" .json)
  for ((r = 1; r <= runs; ++r)); do
    # The CPU time of the run as well: on a loaded machine it is closer than the wall time to what the run costs.
    TIMEFORMAT=%U
    { time "$exe" simulate "$file" -o "$out/$name.$r" -q "${sets[@]}" >/dev/null; } 2>"$out/$name.$r.cpu"
  done
  python3 - "$name" "$out" "$runs" <<'PY'
import json, statistics, sys
name, out, runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
s = [json.load(open(f"{out}/{name}.{r}/summary.json")) for r in range(1, runs + 1)]
rate = [x["particle_steps_per_second"] for x in s]
wall = [x["wall_seconds"] for x in s]
cpu = [float(open(f"{out}/{name}.{r}.cpu").read().split()[-1]) for r in range(1, runs + 1)]
cpu_rate = [x["particles"] * x["steps"] / c for x, c in zip(s, cpu)]
print(f"{name}: {s[0]['particles']} particles, {s[0]['steps']} steps; "
      f"particle-steps/s median {statistics.median(rate):.3e} (range {min(rate):.3e}-{max(rate):.3e}); "
      f"wall s median {statistics.median(wall):.2f} (range {min(wall):.2f}-{max(wall):.2f}); "
      f"per CPU second (user time of the process) median {statistics.median(cpu_rate):.3e}")
q = s[0].get("quasi_static")
if q:
    print(f"  quasi-static: {q['equilibria']} equilibria, {q['snaps']} snaps, "
          f"relaxation steps per equilibrium {q['relax_steps_per_equilibrium']:.0f} (most {q['relax_steps_most']}), "
          f"moving share of their particle-steps {q.get('relax_moving_share', 1.0):.3f}, "
          f"wall time per curve median {statistics.median(wall):.1f} s")
PY
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
