"""Writes the two fit configurations of one repetition of the population-recovery
study (run.sh): <rep>/ensemble/fit.json and <rep>/naive/fit.json, both fitting
the mean E_crit and A_tip to every curve of <rep>/curves/ in population mode.
Usage: configs.py STUDY_DIR REP_DIR MEMBERS N DIRECT_EVALUATIONS [RUPTURE_THRESHOLD_N [TRANSFORM [INTERVALS [COV_STEP [FIRST_SEED [GRID [LIKELIHOOD]]]]]]]
(without a threshold, the fitter's default: 5 times the noise; TRANSFORM the
residual's feature_transform, "none" or "asinh"; INTERVALS "wald" or "profile";
COV_STEP the covariance's difference step in scaled units, empty: the fitter's default;
FIRST_SEED the seed of the first member, the others follow, 1 by default;
GRID the points per parameter of a grid stage in place of GN_DIRECT_L, empty: none;
LIKELIHOOD the ensemble's likelihood, "gaussian" or "moments", empty: gaussian)"""
import json
import os
import sys

from highest import highest

study, rep, members, n, evaluations = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
threshold = float(sys.argv[6]) if len(sys.argv) > 6 and sys.argv[6] else None
transform = sys.argv[7] if len(sys.argv) > 7 and sys.argv[7] else "none"
intervals = sys.argv[8] if len(sys.argv) > 8 and sys.argv[8] else "wald"
cov_step = float(sys.argv[9]) if len(sys.argv) > 9 and sys.argv[9] else None
first_seed = int(sys.argv[10]) if len(sys.argv) > 10 and sys.argv[10] else 1
grid = int(sys.argv[11]) if len(sys.argv) > 11 and sys.argv[11] else None
likelihood = sys.argv[12] if len(sys.argv) > 12 and sys.argv[12] else "gaussian"
features = ["max_pull_force_N", "rupture_count", "mean_rupture_drop_N", "max_rupture_drop_N", "impulse_of_detachment_N_s"]


def config(ensemble):
    c = {
        "description": "population-recovery study: " + ("ensemble" if ensemble else "naive single-aggregate") + " fit",
        "scene": os.path.join(study, "scene.json"),
        "curves": [{"files": "../curves/*.csv", "axis": "time", "noise_N": 1e-11}],
        "residual": {"kind": "features", "features": features, "feature_transform": transform},
        "parameters": {
            "necks.e_crit.mean_J": {"initial": 3e-22, "lower": 2e-23, "upper": 2e-21, "scale": "log"},
            "hamaker.tip.A_J": {"initial": 3e-18, "lower": 2e-19, "upper": 2e-17, "scale": "log"},
        },
        # A coarse global search of the box, then a local refinement.
        "optimizer": {"pipeline": [{"method": "GN_DIRECT_L", "max_evaluations": evaluations},
                                   {"method": "LN_BOBYQA", "max_evaluations": 10}], "covariance": True,
                      "intervals": intervals},
    }
    if grid is not None:
        # Every node of a grid over the box (the cost's wells are narrow), the
        # best node polished, and the intervals from the grid's profile.
        c["optimizer"]["pipeline"] = [{"method": "grid", "points_per_axis": grid},
                                      {"method": "LN_BOBYQA", "max_evaluations": 20}]
    if ensemble:
        c["ensemble"] = {"generate": {"n": n, "df": 1.8, "kf": 1.3, "seeds": list(range(first_seed, first_seed + members))},
                         "probe": "highest", "likelihood": likelihood}
        c["optimizer"]["scale_covariance"] = False  # Sigma models the scatter of the curves
    else:
        # The naive fit: the ensemble's first aggregate alone, as a user with one guessed geometry would fit.
        c["scene_overrides"] = {"aggregate.file": os.path.join(rep, "naive", "first_member.xyz"), "aggregate.format": "xyz",
                                "aggregate.length_unit_m": 1.4e-8, "protocol.probe_particle": highest(os.path.join(rep, "naive", "first_member.xyz"))}
    if cov_step is not None:
        # Rupture counts and drops change in jumps: difference over them.
        c["optimizer"]["covariance_step"] = cov_step
    if threshold is not None:
        # A drop counts as a rupture above this threshold: well above the noise
        # of the synthetic curves (1e-11 N), whose wiggles must not count.
        c["residual"]["rupture_threshold_N"] = threshold
    return c


for kind in ("ensemble", "naive"):
    with open(os.path.join(rep, kind, "fit.json"), "w") as out:
        json.dump(config(kind == "ensemble"), out, indent=2)
