#!/usr/bin/env bash
# The two set-up commands of the README, in one script:
#   bash scripts/setup.sh run    install what is missing, build, run the small default job
#   bash scripts/setup.sh test   install what is missing, build, run the whole test suite
# Environment: AEROGRAD_BUILD_DIR (default: build), AEROGRAD_JOBS (default: nproc).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
mode=${1:-}
case "$mode" in
  run|test) ;;
  *) echo "usage: bash scripts/setup.sh run|test   (got '${mode}')" >&2; exit 2 ;;
esac

# Debian packages the build needs; the test suite needs a few more.
packages=(cmake g++ make git libeigen3-dev googletest libgtest-dev libbenchmark-dev
          libcli11-dev libboost-dev nlohmann-json3-dev gnuplot-nox parallel)
if [ "$mode" = test ]; then
  packages+=()
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "== installing missing packages: ${missing[*]}"
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo=sudo
  $sudo apt-get -o DPkg::Lock::Timeout=600 update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get -o DPkg::Lock::Timeout=600 install -y -qq \
    --no-install-recommends "${missing[@]}"
fi

build=${AEROGRAD_BUILD_DIR:-$root/build}
jobs=${AEROGRAD_JOBS:-$(nproc)}
echo "== configuring and building in $build"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$jobs"

if [ "$mode" = run ]; then
  echo "== running the small default job"
  "$build/apps/aerograd_demo"
else
  echo "== running the test suite"
  ctest --test-dir "$build" --output-on-failure -j "$jobs"
fi
