#!/usr/bin/env bash
# Quick start, second command: set up, build, and run the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/build.sh"
build_dir=${SOOTFIT_BUILD_DIR:-$root/build}
cd "$build_dir"
ctest --output-on-failure -j"$(nproc)"
