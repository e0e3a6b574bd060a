#!/usr/bin/env bash
# Quick start, first command: set up, build, and run sootfit's main job: the
# demo fit (fits/demo/fit.json) on the bundled synthetic curve. Prints where
# the report is.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/build.sh"
build_dir=${SOOTFIT_BUILD_DIR:-$root/build}
cd "$root"
"$build_dir/sootfit" fit fits/demo/fit.json
