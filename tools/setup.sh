#!/usr/bin/env bash
# Installs every Debian package sootfit needs to build, test, fuzz and plot.
# Idempotent: when everything is present it only checks (a second or two).
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libceres-dev libnlopt-cxx-dev libnlopt-dev
  libhdf5-dev libgtest-dev libgmock-dev
  nlohmann-json3-dev libcli11-dev
  libzip-dev                            # JPK .jpk-force archives
  libopenmpi-dev openmpi-bin            # mpirun -n K sootfit fit: forward runs over MPI ranks
  gnuplot-nox python3
  clang-14 libclang-rt-14-dev llvm-14   # tools/fuzz.sh: libFuzzer, sanitizer runtimes, llvm-symbolizer
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} Debian packages present" >&2
  exit 0
fi

echo "setup: installing ${missing[*]}" >&2
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done" >&2
