#!/usr/bin/env bash
# Benchmark: runs the deposition scenes (N = 50, 150, 300, 1000; 1e5 steps of
# 5e-14 s, set A, all touching pairs necked) single-threaded and prints
# particle-steps per second for each. Usage: tools/benchmark.sh [N ...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/build.sh" >/dev/null
build_dir=${SOOTFIT_BUILD_DIR:-$root/build}
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(50 150 300 1000)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '%-28s %10s %10s %12s %22s\n' scene particles steps wall_s particle_steps_per_s
for n in "${sizes[@]}"; do
  scene="$root/data/scenes/bench_deposition_N$n.json"
  "$build_dir/sootfit" simulate "$scene" -o "$out/N$n" -q >/dev/null
  python3 - "$out/N$n/summary.json" "bench_deposition_N$n" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"{sys.argv[2]:<28} {s['particles']:>10} {s['steps']:>10} {s['wall_seconds']:>12.2f} {s['particle_steps_per_second']:>22.3e}")
PY
done
