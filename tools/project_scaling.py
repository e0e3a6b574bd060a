#!/usr/bin/env python3
"""Projects the wall time and the parallel efficiency of a fit over MPI ranks
from measured forward-run costs (README: "Running on a cluster").

The run costs are the wall times stored in evaluation-cache entries (every
finished run of a fit, src/fit/run_cache.cpp) or a file of seconds, one per
line. A fit is a sequence of batches: each optimiser step asks for `points`
parameter points (1 for an NLopt stage, 2p for a Ceres Jacobian), and every
point needs curves x members forward runs. A batch's runs are handed out
longest first to the free slots (one per core); rank 0 hands out one run per
`overhead` seconds (the measured dispatch overhead), so a batch also takes at
least runs x overhead. Each batch's run costs are drawn from the measured ones
(bootstrap), `trials` times, for the mean and the spread of the wall time.

Usage: tools/project_scaling.py (--cache DIR | --seconds FILE) --overhead-ms X
           [--curves 50 --members 16 --evaluations 300 --points 1
            --cores-per-node 32 --nodes 1 8 64 --trials 20 --seed 1]
"""
import argparse
import heapq
import math
import pathlib
import random
import statistics
import struct
import sys

MAGIC = b"sootfit evaluation cache entry 1\n"


def entry_seconds(path):
    """The wall time of a finished run (status Done) in a cache entry, or None."""
    data = path.read_bytes()
    if not data.startswith(MAGIC):
        return None
    key_end = data.index(b"\n", len(MAGIC))
    payload = data[key_end + 1 + 64 + 1:]
    at = 4  # tag
    status = payload[at]
    at += 1
    for _ in range(3):  # error file, where, problem
        (n,) = struct.unpack_from("<Q", payload, at)
        at += 8 + n
    if status != 0:
        return None
    (samples,) = struct.unpack_from("<Q", payload, at)
    at += 8 + samples * (5 * 8 + 8 + 1 + 4)
    (breaks,) = struct.unpack_from("<Q", payload, at)
    at += 8 + breaks * (8 + 4 + 4 + 8 + 8)
    at += 8  # steps
    (wall,) = struct.unpack_from("<d", payload, at)
    return wall


def batch_makespan(costs, slots, overhead):
    """Longest first onto `slots` cores; rank 0 starts one run per `overhead` s."""
    free = [0.0] * slots
    heapq.heapify(free)
    end = 0.0
    for i, c in enumerate(sorted(costs, reverse=True)):
        start = max(heapq.heappop(free), (i + 1) * overhead)
        heapq.heappush(free, start + c)
        end = max(end, start + c)
    return end


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--cache", type=pathlib.Path, help="evaluation-cache folder(s) of measured runs")
    src.add_argument("--seconds", type=pathlib.Path, help="file of run wall times, one per line")
    p.add_argument("--overhead-ms", type=float, required=True, help="dispatch overhead per run, ms")
    p.add_argument("--curves", type=int, default=50)
    p.add_argument("--members", type=int, default=16)
    p.add_argument("--evaluations", type=int, default=300)
    p.add_argument("--points", type=int, default=1, help="parameter points per batch")
    p.add_argument("--cores-per-node", type=int, default=32)
    p.add_argument("--nodes", type=int, nargs="+", default=[1, 8, 64])
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()

    if a.cache:
        costs = [s for f in sorted(a.cache.rglob("*.run")) if (s := entry_seconds(f)) is not None]
    else:
        costs = [float(line) for line in a.seconds.read_text().split() if line.strip()]
    if len(costs) < 2:
        sys.exit(f"error: {a.cache or a.seconds}: expected at least 2 measured runs, found {len(costs)}")
    mean = statistics.fmean(costs)
    sd = statistics.stdev(costs)
    runs_per_batch = a.curves * a.members * a.points
    batches = math.ceil(a.evaluations / a.points)
    total_runs = batches * runs_per_batch
    overhead = a.overhead_ms * 1e-3
    print(f"measured runs: {len(costs)}, mean {mean:.3g} s, sd {sd:.3g} s (cv {sd / mean:.2f}), "
          f"min {min(costs):.3g} s, max {max(costs):.3g} s; dispatch overhead {a.overhead_ms:g} ms per run")
    print(f"fit: {a.curves} curves x {a.members} members x {a.evaluations} evaluations = {total_runs} runs, "
          f"{batches} batches of {runs_per_batch} runs ({a.points} point(s) each); "
          f"{total_runs * mean / 3600:.4g} core-hours of runs")
    print()
    print("| nodes | cores | wall time | sd | efficiency |")
    print("|---|---|---|---|---|")
    rng = random.Random(a.seed)
    for nodes in a.nodes:
        cores = nodes * a.cores_per_node
        walls = []
        work = []
        for _ in range(a.trials):
            wall = used = 0.0
            for _ in range(batches):
                batch = [rng.choice(costs) for _ in range(runs_per_batch)]
                wall += batch_makespan(batch, cores, overhead)
                used += sum(batch)
            walls.append(wall)
            work.append(used)
        w = statistics.fmean(walls)
        eff = statistics.fmean(u / (cores * t) for u, t in zip(work, walls))
        print(f"| {nodes} | {cores} | {w / 3600:.3g} h | {statistics.stdev(walls) / 3600:.2g} h | {100 * eff:.0f} % |")


if __name__ == "__main__":
    main()
