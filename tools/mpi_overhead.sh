#!/usr/bin/env bash
# Dispatch overhead per forward run, MPI against threads: the demo fit's
# scene (one particle pulled off, a few milliseconds a run) under a serial
# optimiser (GN_DIRECT_L, one run per batch, no covariance), timed as
#   threads: sootfit fit -j 1 --no-cache            (the run on this process)
#   cache:   sootfit fit -j 1 (evaluation cache on; every run written to it)
#   mpi:     mpirun -n 2 sootfit fit --no-cache      (every run sent to rank 1 and back)
# The overhead per run is the difference of the wall times over the runs;
# each case is run RUNS times (default 3) and the median is taken.
# Usage: tools/mpi_overhead.sh [EVALUATIONS]   (default 300)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
exe=${SOOTFIT_BUILD_DIR:-$root/build}/sootfit
evaluations=${1:-300}
runs=${RUNS:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 - "$root" "$work/fit.json" "$evaluations" <<'PY'
import json, sys
root, out, evaluations = sys.argv[1], sys.argv[2], int(sys.argv[3])
c = json.load(open(root + "/fits/demo/fit.json"))
c["scene"] = root + "/data/scenes/single_particle_pull.json"
c["curves"][0]["file"] = root + "/data/curves/demo_single_particle_pull.csv"
c["optimizer"] = {"pipeline": [{"method": "GN_DIRECT_L", "max_evaluations": evaluations}], "covariance": False}
json.dump(c, open(out, "w"), indent=1)
PY
wall() { python3 -c "import json,sys; s=json.load(open(sys.argv[1]))['statistics']; print(s['wall_seconds'], s['n_forward_runs'])" "$1/report.json"; }
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
declare -A seconds
for case in threads cache mpi; do
  for r in $(seq 1 "$runs"); do
    out=$work/$case$r
    case $case in
      threads) "$exe" fit "$work/fit.json" -o "$out" -j 1 -q --no-cache > /dev/null 2>&1 || true ;;
      cache) "$exe" fit "$work/fit.json" -o "$out" -j 1 -q > /dev/null 2>&1 || true ;;
      mpi) mpirun --allow-run-as-root -n 2 --bind-to none "$exe" fit "$work/fit.json" -o "$out" -j 1 -q --no-cache \
             > /dev/null 2>&1 || true ;;
    esac
    wall "$out" >> "$work/$case.txt"
  done
  seconds[$case]=$(cut -d' ' -f1 "$work/$case.txt" | median)
done
n=$(cut -d' ' -f2 "$work/threads.txt" | head -1)
load=$(cut -d' ' -f1 /proc/loadavg)
echo "forward runs per fit: $n (GN_DIRECT_L, one run per batch); median of $runs fits; load $load"
for case in threads cache mpi; do
  python3 -c "
import sys
t, base, n = float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
print(f'{sys.argv[1]:8s} {t:8.3f} s per fit, {1e3 * t / n:8.3f} ms per run, overhead {1e3 * (t - base) / n:+.3f} ms per run')
" "$case" "${seconds[$case]}" "${seconds[threads]}" "$n"
done
