"""The table of the population-recovery study (run.sh): per fit kind, how often
the 95 % interval of each parameter (the profile or grid-profile interval
where the fit has one, else Wald's) holds the truth, the mean estimate, and
the cost. Usage: summary.py RUNS_DIR REPS TRUTH_MEAN_J TRUTH_TIP_J WALL_SECONDS"""
import json
import os
import sys

runs, reps, truth = sys.argv[1], int(sys.argv[2]), {"necks.e_crit.mean_J": float(sys.argv[3]),
                                                   "hamaker.tip.A_J": float(sys.argv[4])}
print(f"# population-recovery: {reps} repetitions, study wall time {sys.argv[5]} s\n")
print("| fit | parameter | truth | fits | coverage of the 95 % interval | mean estimate | mean forward runs | mean wall time (s) |")
print("|---|---|---|---|---|---|---|---|")
for kind in ("ensemble", "naive"):
    reports = []
    for r in range(1, reps + 1):
        path = os.path.join(runs, f"rep{r}", kind, "report.json")
        if os.path.exists(path):
            reports.append(json.load(open(path)))
    for name, value in truth.items():
        inside, estimates = 0, []
        for j in reports:
            p = j["parameters"][name]
            lo, hi = p.get("profile95", p["ci95"])  # a profile or grid-profile interval where there is one
            inside += lo is not None and hi is not None and lo <= value <= hi
            if p["value"] is not None:
                estimates.append(p["value"])
        n = len(reports)
        runs_mean = sum(j["statistics"]["n_forward_runs"] for j in reports) / n if n else float("nan")
        wall = sum(j["statistics"]["wall_seconds"] for j in reports) / n if n else float("nan")
        mean = sum(estimates) / len(estimates) if estimates else float("nan")
        print(f"| {kind} | `{name}` | {value:.3g} | {n} | {inside}/{n} | {mean:.3g} | {runs_mean:.0f} | {wall:.1f} |")
