#!/usr/bin/env bash
# Quick start, first command: set up, build, and run sootfit's main job.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/build.sh"
build_dir=${SOOTFIT_BUILD_DIR:-$root/build}
"$build_dir/sootfit" simulate "$root/data/scenes/bench_deposition_N150.json" -o "$root/data/scenes/out/bench_deposition_N150"
