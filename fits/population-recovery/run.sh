#!/usr/bin/env bash
# The population-recovery study (fits/population-recovery/README.md): per
# repetition, CURVES synthetic measured curves from CURVES aggregates whose
# seeds are not in the ensemble (1000 + 100 r + c), made at a known truth
# (E_crit mean, A_tip) with noise; then the ensemble fit (MEMBERS generated
# members with seeds of their own per repetition, MEMBERS (r - 1) + 1 ..
# MEMBERS r with FIXED_MEMBERS unset, else 1..MEMBERS in every repetition;
# probe highest, the rule of the synthetic curves) and the naive fit (the
# ensemble's first aggregate alone, probed at its highest particle) of the
# same curves in population mode. study.md gets the coverage of both and the cost.
#
# Usage: fits/population-recovery/run.sh [REPS]   (default 10)
# Environment: N (particles, 10), MEMBERS (8), FIXED_MEMBERS (set: seeds 1..MEMBERS in every repetition), CURVES (10), EVALS (GN_DIRECT_L
# evaluations per fit before 10 of LN_BOBYQA, 30), THRESHOLD (the rupture
# threshold of the features, N, 2e-10 = 20 noise levels; empty: the fitter's
# default of 5 noise levels), TRANSFORM (the features' transform, none or
# asinh; asinh), INTERVALS (wald, profile or grid), COV_STEP (the covariance's difference
# step in scaled units, 1.0; empty: the fitter's default of 0.01), JOBS (threads,
# 2), SOOTFIT_BUILD_DIR, RUNS (the folder of the runs, runs/), STUDY_MD
# (the summary, study.md), GRID (points per parameter of a grid stage in place of
# GN_DIRECT_L (then 20 LN_BOBYQA), 16; empty: none, GN_DIRECT_L with EVALS; with
# INTERVALS grid: the intervals from the grid's profile),
# LIKELIHOOD (the ensemble's: gaussian or moments, fits/README.md; moments).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
exe=${SOOTFIT_BUILD_DIR:-$root/build}/sootfit
reps=${1:-10}
n=${N:-10}
members=${MEMBERS:-8}
curves=${CURVES:-10}
evals=${EVALS:-30}
threshold=${THRESHOLD-2e-10}
transform=${TRANSFORM:-asinh}
intervals=${INTERVALS:-wald}
cov_step=${COV_STEP-1.0}
grid=${GRID-16}
likelihood=${LIKELIHOOD:-moments}
jobs=${JOBS:-2}
truth_mean=1e-22 truth_sd=3e-23 truth_tip=1e-18 noise=1e-11 radius=1.4e-8
runs=${RUNS:-$here/runs}
mkdir -p "$runs"
started=$(date +%s)
for r in $(seq 1 "$reps"); do
  d=$runs/rep$r
  mkdir -p "$d/aggregates" "$d/curves" "$d/ensemble" "$d/naive"
  # Seeds 1000 + 100 r + 1, 2, ...; an aggregate whose synthetic run is
  # unstable (exit code 3) is skipped and listed in unstable.txt.
  made=$(find "$d/curves" -name '*.csv' | wc -l)
  seed=$((1000 + 100 * r))
  while [ "$made" -lt "$curves" ]; do
    seed=$((seed + 1))
    agg=$d/aggregates/agg_$seed.xyz
    [ ! -f "$d/curves/curve_$seed.csv" ] || continue
    grep -qx "$seed" "$d/unstable.txt" 2>/dev/null && continue
    [ -f "$agg" ] || "$exe" aggregate -n "$n" --seed "$seed" --format xyz -o "$agg" >/dev/null
    if "$exe" synth "$here/scene.json" \
      --set "aggregate.file=$agg" --set aggregate.format=xyz --set "aggregate.length_unit_m=$radius" \
      --set "protocol.probe_particle=$(python3 "$here/highest.py" "$agg")" \
      --set "seed=$seed" --set "necks.e_crit.mean_J=$truth_mean" --set "necks.e_crit.stddev_J=$truth_sd" \
      --set "hamaker.tip.A_J=$truth_tip" --noise "$noise" --seed "$seed" -o "$d/curves/curve_$seed.csv" >/dev/null 2>"$d/synth.err"; then
      made=$((made + 1))
    else
      echo "$seed" >> "$d/unstable.txt"
      rm -f "$d/curves/curve_$seed.csv"
    fi
  done
  # The ensemble is part of what is repeated: each repetition draws its own
  # members, so that the coverage counts the error of a finite ensemble too.
  if [ -n "${FIXED_MEMBERS:-}" ]; then first=1; else first=$(( members * (r - 1) + 1 )); fi
  [ -f "$d/naive/first_member.xyz" ] || "$exe" aggregate -n "$n" --seed "$first" --format xyz -o "$d/naive/first_member.xyz" >/dev/null
  python3 "$here/configs.py" "$here" "$d" "$members" "$n" "$evals" "$threshold" "$transform" "$intervals" "$cov_step" "$first" "$grid" "$likelihood"
  for kind in ensemble naive; do
    [ -f "$d/$kind/report.json" ] || "$exe" fit "$d/$kind/fit.json" -q -j "$jobs" >/dev/null || true
  done
done
study_md=${STUDY_MD:-$here/study.md}
python3 "$here/summary.py" "$runs" "$reps" "$truth_mean" "$truth_tip" "$(( $(date +%s) - started ))" > "$study_md.tmp"
mv "$study_md.tmp" "$study_md"
cat "$study_md"
