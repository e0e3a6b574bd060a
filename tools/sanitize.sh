#!/usr/bin/env bash
# Test runs under AddressSanitizer + UndefinedBehaviorSanitizer; any report
# fails the run.
#
# Usage:
#   tools/sanitize.sh              the whole project built with -DSOOTFIT_SANITIZE=ON
#                                  (gcc) into build-sanitize/, then a representative
#                                  subset of the tests (below) with ctest -R
#   tools/sanitize.sh --all        the same build, then every test
#   tools/sanitize.sh -R REGEX     the same build, then the tests matching REGEX
#   tools/sanitize.sh --readers    the quick run CI does (see below)
#
# The subset: the readers (measured curves, aggregates, scenes, the fuzz
# regressions), the DEM physics (collisions, energy, friction, Hamaker, necks,
# Newton's third law, pair lists, determinism, stability, deposition), the
# cantilever, protocol and tip, and the fitter's small tests (configuration
# errors, features, noise estimate): 174 tests, 77 s on the 2-core machine
# under load. The whole suite is not the default: under ASan each fitter,
# recovery and study test runs for 1-2 minutes (the five that ran took 422 s),
# over an hour in all.
#
# The gcc build is the expensive part: 26 CPU minutes from scratch (46 min
# wall on the 2-core machine under a load of 5). That does not fit in CI, so CI
# runs `--readers`: the readers' tests (tests/io: measured curves, aggregates,
# scenes, the fuzz regressions; about 90 tests) built with clang against the
# instrumented reader sources of the fuzz build (build-fuzz/, shared with
# tools/fuzz.sh, which builds the same library), then ctest there. After
# tools/fuzz.sh: about 40 s to build and 10 s of tests.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
subset='^(AggregateIo|MeasuredCurve|SceneReader|StrictInput|MessageText|FuzzRegression|Saved/FuzzRegression|Collision|Energy|Friction|Hamaker|NeckGraph|Necks|NewtonThirdLaw|PairList|Determinism|Deposition|Stability|Cantilever|CantileverParams|Protocol|Tip)[./]|^Fitter[.](Rejects|Features|Estimate)'
mode=subset
case "${1:-}" in
  '') ;;
  --all) mode=all ;;
  --readers) mode=readers ;;
  -R) [ $# -ge 2 ] || { echo "sanitize: -R needs a regular expression" >&2; exit 2; }
      subset=$2 ;;
  *) echo "usage: tools/sanitize.sh [--all | -R REGEX | --readers]" >&2; exit 2 ;;
esac
bash "$root/tools/setup.sh"

# Reports stop the test with a stack; leaks are reported at exit.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1:check_initialization_order=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:abort_on_error=1:print_stacktrace=1}
# HDF5's own allocations left at exit after a failed close (see the file).
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/tools/lsan-suppressions.txt:print_suppressions=0}

start=$SECONDS
if [ "$mode" = readers ]; then
  build_dir=${SOOTFIT_FUZZ_BUILD_DIR:-$root/build-fuzz}
  cc=clang-14 cxx=clang++-14
  command -v "$cxx" >/dev/null || { cc=clang; cxx=clang++; }
  cmake -S "$root/tests/fuzz" -B "$build_dir" -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" \
    -DSOOTFIT_FUZZ_READER_TESTS=ON >/dev/null
  cmake --build "$build_dir" --target sootfit_reader_tests -j"$(nproc)" -- --no-print-directory >/dev/null
  echo "sanitize: reader tests built in $((SECONDS - start)) s (clang, ASan + UBSan)" >&2
  cd "$build_dir"
  ctest --output-on-failure -j"$(nproc)"
else
  build_dir=${SOOTFIT_SANITIZE_BUILD_DIR:-$root/build-sanitize}
  cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DSOOTFIT_SANITIZE=ON >/dev/null
  cmake --build "$build_dir" -j"$(nproc)"
  echo "sanitize: built in $((SECONDS - start)) s (gcc, ASan + UBSan)" >&2
  cd "$build_dir"
  if [ "$mode" = all ]; then
    ctest --output-on-failure -j"$(nproc)"
  else
    ctest --output-on-failure -j"$(nproc)" -R "$subset"
  fi
fi
echo "sanitize: done in $((SECONDS - start)) s" >&2
