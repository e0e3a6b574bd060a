#!/usr/bin/env bash
# The MPI tests (CTest: Mpi.*), on the demo fit (fits/demo/fit.json, about
# 200 forward runs of a few milliseconds each):
#   same-report: mpirun -n 1, -n 2 and -n 3 --oversubscribe each write a
#     report.json byte-identical to the one-process fit's (timings excluded);
#   dead-rank: a serving rank killed with SIGKILL part-way ends the fit with
#     an error naming the rank and the run it held; the same command run
#     again resumes from the evaluation cache to the one-process result.
# Usage: test_mpi.sh same-report|dead-rank SOOTFIT_EXE SOURCE_DIR SCRATCH_DIR
set -euo pipefail
what=$1 exe=$2 src=$3 scratch=$4
rm -rf "$scratch"
mkdir -p "$scratch"
# mpirun refuses root without --allow-run-as-root (CI runs as root).
mpi=(mpirun --allow-run-as-root --oversubscribe --bind-to none)
config=$src/fits/demo/fit.json

# report.json without its timing (wall_seconds) and cache count (n_cached_runs).
stripped() {
  python3 - "$1" <<'PY'
import json, sys
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in ("wall_seconds", "n_cached_runs")}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
print(json.dumps(strip(json.load(open(sys.argv[1]))), sort_keys=True, indent=1))
PY
}

same_as_reference() {
  if ! diff <(stripped "$scratch/plain/report.json") <(stripped "$1/report.json") > "$1.diff"; then
    echo "FAIL: $1/report.json differs from the one-process report:" >&2
    head -20 "$1.diff" >&2
    exit 1
  fi
}

"$exe" fit "$config" -o "$scratch/plain" -q --no-cache > /dev/null

case $what in
  same-report)
    for n in 1 2 3; do
      "${mpi[@]}" -n "$n" "$exe" fit "$config" -o "$scratch/n$n" -q > /dev/null
      same_as_reference "$scratch/n$n"
      echo "mpirun -n $n: report.json identical to the one-process fit's"
    done
    ;;
  dead-rank)
    out=$scratch/killed
    "${mpi[@]}" -n 3 "$exe" fit "$config" -o "$out" -q > "$scratch/killed.out" 2> "$scratch/killed.err" &
    job=$!
    trap 'kill "$job" 2>/dev/null || true' EXIT
    # Wait for some finished runs, then kill the serving rank 2 (SIGKILL).
    for _ in $(seq 1 600); do
      entries=$(find "$out/cache" -name '*.run' 2>/dev/null | wc -l || true)
      [ "$entries" -ge 40 ] && break
      sleep 0.05
    done
    # Its pid from /proc (no procps needed): the process of this fit whose
    # environment says rank 2.
    rank2=""
    for dir in /proc/[0-9]*; do
      tr '\0' ' ' < "$dir/cmdline" 2>/dev/null | grep -q -- "fit $config -o $out" || continue
      tr '\0' '\n' < "$dir/environ" 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=2' || continue
      rank2=${dir#/proc/}
      break
    done
    [ -n "$rank2" ] || { echo "FAIL: rank 2 not found (the fit ended before the kill?)" >&2; exit 1; }
    kill -9 "$rank2"
    status=0
    wait "$job" || status=$?
    [ "$status" -ne 0 ] || { echo "FAIL: the fit exited 0 after its rank 2 was killed" >&2; exit 1; }
    # It names the run it held (or says it held none, if it was between runs).
    grep -Eq "error: MPI rank 2 \(pid $rank2 on .*\) died while it held (the run curve .* at .*=|no run)" "$scratch/killed.err" || {
      echo "FAIL: no error naming rank 2 and its run:" >&2; cat "$scratch/killed.err" >&2; exit 1; }
    [ ! -e "$out/report.json" ] || { echo "FAIL: a report was written after the rank died" >&2; exit 1; }
    kept=$(find "$out/cache" -name '*.run' | wc -l)
    "${mpi[@]}" -n 2 "$exe" fit "$config" -o "$out" -q > /dev/null
    same_as_reference "$out"
    cached=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['statistics']['n_cached_runs'])" "$out/report.json")
    [ "$cached" -ge "$kept" ] || { echo "FAIL: $cached runs from the cache, $kept were in it" >&2; exit 1; }
    echo "rank 2 killed: named in the error; resumed from $kept cached runs to the one-process report"
    ;;
  *)
    echo "usage: $0 same-report|dead-rank SOOTFIT_EXE SOURCE_DIR SCRATCH_DIR" >&2
    exit 2
    ;;
esac
