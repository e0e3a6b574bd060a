#!/usr/bin/env bash
# Builds the libFuzzer harnesses of the input readers (tests/fuzz/, with clang,
# AddressSanitizer and UndefinedBehaviorSanitizer) into build-fuzz/ and runs
# each one for a while.
#
# Usage: tools/fuzz.sh [SECONDS] [HARNESS...]
#   SECONDS   fuzzing time per harness (default 180); `tools/fuzz.sh 5` is the
#             smoke run CI does.
#   HARNESS   fuzz_measured_curve fuzz_aggregate fuzz_scene fuzz_fit_config,
#             and the instrument readers fuzz_jpk_force fuzz_jpk_force_map
#             fuzz_jpk_text fuzz_igor_ibw fuzz_ntmdt_text fuzz_afm_workshop
#             fuzz_nanoscope_text (default: all eleven, one after the other).
#
# The corpus of each harness is kept in build-fuzz/corpus/<harness>/ (seeded
# from tests/fuzz/corpus/<harness>/, and growing from one run to the next);
# inputs that crash, leak, hang or trip a sanitizer are written to
# build-fuzz/crashes/ and the log of each run to build-fuzz/logs/<harness>.log.
# Prints the number of executions per harness and exits non-zero on any crash,
# leak, time-out or sanitizer report.
#
# SOOTFIT_FUZZ_RUNS=N stops each harness after N executions (or SECONDS,
# whichever comes first): `SOOTFIT_FUZZ_RUNS=1000000 tools/fuzz.sh 7200` is the
# long campaign whose counts the README reports.
#
# SOOTFIT_FUZZ_KEEP_GOING=1 fuzzes on after a finding (libFuzzer's fork mode with
# -ignore_crashes/-ignore_timeouts/-ignore_ooms), to collect several bugs in one
# long campaign; every finding is still saved and still fails the run.
#
# A crash input reproduces with `build-fuzz/<harness> build-fuzz/crashes/<file>`;
# a found bug becomes a case in tests/io/test_fuzz_regressions.cpp with its input
# in tests/fuzz/regressions/<harness>/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-180}
shift || true
all=(fuzz_measured_curve fuzz_aggregate fuzz_scene fuzz_fit_config
     fuzz_jpk_force fuzz_jpk_force_map fuzz_jpk_text fuzz_igor_ibw fuzz_ntmdt_text fuzz_afm_workshop
     fuzz_nanoscope_text)
harnesses=("$@")
[ ${#harnesses[@]} -gt 0 ] || harnesses=("${all[@]}")
case $seconds in '' | *[!0-9]*) echo "fuzz: SECONDS must be a whole number, got '$seconds'" >&2; exit 2 ;; esac

bash "$root/tools/setup.sh"
build_dir=${SOOTFIT_FUZZ_BUILD_DIR:-$root/build-fuzz}
cc=clang-14 cxx=clang++-14
command -v "$cxx" >/dev/null || { cc=clang; cxx=clang++; }

start=$SECONDS
cmake -S "$root/tests/fuzz" -B "$build_dir" -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" >/dev/null
cmake --build "$build_dir" --target "${all[@]}" -j"$(nproc)" -- --no-print-directory >/dev/null
echo "fuzz: harnesses built in $((SECONDS - start)) s" >&2

mkdir -p "$build_dir/crashes" "$build_dir/logs"
# Sanitizer reports stop the run (libFuzzer then saves the input) and carry a stack.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:abort_on_error=1:print_stacktrace=1:symbolize=1}

runs=()
[ -n "${SOOTFIT_FUZZ_RUNS:-}" ] && runs=(-runs="$SOOTFIT_FUZZ_RUNS")
keep_going=()
if [ "${SOOTFIT_FUZZ_KEEP_GOING:-0}" = 1 ]; then
  keep_going=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
fi

failed=()
for h in "${harnesses[@]}"; do
  binary="$build_dir/$h"
  [ -x "$binary" ] || { echo "fuzz: no harness '$h' (known: ${all[*]})" >&2; exit 2; }
  corpus="$build_dir/corpus/$h"
  mkdir -p "$corpus"
  # Seeds not yet in the corpus (libFuzzer names its own finds by their hash).
  cp -n "$root/tests/fuzz/corpus/$h"/* "$corpus/" 2>/dev/null || true
  log="$build_dir/logs/$h.log"
  dict=()  # the reader's keywords, to get past its syntax sooner
  [ -f "$root/tests/fuzz/$h.dict" ] && dict=(-dict="$root/tests/fuzz/$h.dict")
  status=0
  artifacts_before=$(find "$build_dir/crashes" -name "$h-*" | wc -l)
  "$binary" -max_total_time="$seconds" -print_final_stats=1 -timeout=30 -rss_limit_mb=2048 -print_funcs=0 \
    "${dict[@]}" "${runs[@]}" "${keep_going[@]}" -artifact_prefix="$build_dir/crashes/$h-" "$corpus" >"$log" 2>&1 || status=$?
  artifacts=$(( $(find "$build_dir/crashes" -name "$h-*" | wc -l) - artifacts_before ))
  if [ ${#keep_going[@]} -eq 0 ]; then
    execs=$(sed -n 's/^stat::number_of_executed_units: *\([0-9]*\).*/\1/p' "$log" | tail -1)
  else  # fork mode prints no final stats: its last status line `#N: cov: ...`
    execs=$(sed -n 's/^#\([0-9]*\): cov:.*/\1/p' "$log" | tail -1)
  fi
  files=$(find "$corpus" -type f | wc -l)
  report=$(grep -E -m1 "ERROR: (AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|libFuzzer)|runtime error:|==[0-9]+== ?ERROR|terminate called|uncaught exception" "$log" || true)
  if [ "$status" -ne 0 ] || [ "$artifacts" -gt 0 ] || [ -n "$report" ] || [ -z "$execs" ]; then
    failed+=("$h")
    echo "fuzz: $h: FAILED (exit $status, $artifacts new inputs in crashes/) after ${execs:-?} executions: ${report:-see the log}" >&2
    echo "fuzz:   log $log" >&2
    grep -E "Test unit written to|^CRASH_|written to .*crashes" "$log" | sed 's/^/fuzz:   /' >&2 || true
  else
    echo "fuzz: $h: $execs executions (at most $seconds s), corpus $files files, no finding" >&2
  fi
done
echo "fuzz: done in $((SECONDS - start)) s" >&2
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in ${failed[*]}: inputs in $build_dir/crashes/" >&2
  exit 1
fi
