#!/usr/bin/env bash
# The two set-up commands of the README, in one script:
#   bash scripts/setup.sh run       install what is missing, build, run the small default job
#   bash scripts/setup.sh test      install what is missing, build, run the whole test suite
#                                   (on libxsmm's GEMM kernels)
# and the second stage of CI (.ci/run runs test, then this):
#   bash scripts/setup.sh sanitize  install what is missing, then the whole suite again in the
#                                   sanitizer build, on the other GEMM backend (eigen), and the
#                                   fuzzers (scripts/sanitize-and-fuzz.sh, docs/sanitizers.md)
# and, for the benchmarks (bench/README.md):
#   bash scripts/setup.sh bench     install what is missing (with libtorch-dev), build the SAC and
#                                   GEMM benchmarks, run one sitting of the SAC update's ratios
#                                   against libtorch (scripts/bench-sac-sitting.sh)
# Environment: AEROGRAD_BUILD_DIR (default: build), AEROGRAD_JOBS (default: nproc).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
mode=${1:-}
t0=$(date +%s)
case "$mode" in
  run|test|sanitize|bench) ;;
  *) echo "usage: bash scripts/setup.sh run|test|sanitize|bench   (got '${mode}')" >&2; exit 2 ;;
esac

# Debian packages the build needs; the test suite needs a few more.
packages=(cmake g++ make git libeigen3-dev libxsmm-dev googletest libgtest-dev libbenchmark-dev
          libcli11-dev libboost-dev nlohmann-json3-dev gnuplot-nox parallel
          pybind11-dev python3-dev python3-numpy)
# The libtorch SAC update the bench holds the tape's against (not a dependency of the build).
[ "$mode" = bench ] && packages+=(libtorch-dev)
if [ "$mode" = test ] || [ "$mode" = sanitize ]; then
  # clang + its runtime libraries (ASan, UBSan, libFuzzer: only recommended by
  # clang, so named) and llvm (llvm-symbolizer, for readable sanitizer reports).
  packages+=(slurmctld slurmd slurm-client munge clang libclang-rt-14-dev llvm)
  # The Python module's tests (pytest; a small PyTorch agent on the module);
  # `pip install ./python` into a venv, offline (pip, venv, setuptools, wheel,
  # pybind11's Python package); the Optuna tuner (SQLite storage, its figures
  # through matplotlib, fANOVA importance through scikit-learn).
  packages+=(python3-pytest python3-torch python3-pip python3-venv python3-setuptools python3-wheel
             python3-pybind11 python3-optuna python3-matplotlib python3-sklearn)
  # The exported C policy is also cross-built for AArch64 and run under qemu.
  packages+=(gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user)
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
  # Without a policy-rc.d, the munge and Slurm packages' init scripts try to
  # start their daemons (with no configuration yet) during the install.
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    printf '#!/bin/sh\nexit 101\n' | $sudo tee /usr/sbin/policy-rc.d >/dev/null
    $sudo chmod 0755 /usr/sbin/policy-rc.d
    trap '$sudo rm -f /usr/sbin/policy-rc.d' EXIT
  fi
  DEBIAN_FRONTEND=noninteractive $sudo apt-get -o DPkg::Lock::Timeout=600 install -y -qq \
    --no-install-recommends "${missing[@]}"
fi

if [ "$mode" = sanitize ]; then
  # The whole suite again under ASan + UBSan in its own clang build, then the
  # fuzz targets. Apart from `test`, which must stay well under 30 minutes on
  # two cores; CI runs both.
  exec bash "$root/scripts/sanitize-and-fuzz.sh"
fi

build=${AEROGRAD_BUILD_DIR:-$root/build}
jobs=${AEROGRAD_JOBS:-$(nproc)}
echo "== configuring and building in $build"
# -DAEROGRAD_PYTHON=ON: the Python module too (docs/python.md), with Debian's python3.
# -DAEROGRAD_GEMM=xsmm: libxsmm's kernels under the tape's products (installed above).
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DAEROGRAD_PYTHON=ON -DAEROGRAD_GEMM=xsmm >/dev/null

if [ "$mode" = bench ]; then
  cmake --build "$build" -j "$jobs" --target bench_sac bench_gemm
  AEROGRAD_BUILD_DIR=$build exec bash "$root/scripts/bench-sac-sitting.sh"
elif [ "$mode" = run ]; then
  # Only the tool the study needs, not the tests and benchmarks.
  cmake --build "$build" -j "$jobs" --target aerograd
  # A small study at the paper's protocol: SAC at the paper's preset and at the
  # tuned one beside A*+P on the paper's arena (8 obstacles), 2 seeds, 200,000
  # steps each, 40 evaluation episodes; its report shows success, crashes and
  # battery. The wall time and the load average are printed beside it.
  out=${AEROGRAD_RUNS:-$root/runs/quickstart}
  echo "== running a small default study in $out (load average $(cut -d' ' -f1-3 /proc/loadavg))"
  start=$(date +%s)
  "$build/apps/aerograd" experiment main --algos sac --preset paper,tuned --seeds 42,123 --steps 200000 \
    --eval-every 10000 --eval-episodes 40 --jobs "$jobs" --out "$out"
  "$build/apps/aerograd" report "$out"
  end=$(date +%s)
  echo "== the study took $(( end - start )) s, the whole command $(( end - t0 )) s, on $(nproc) cores" \
       "(load average now $(cut -d' ' -f1-3 /proc/loadavg))"
  echo "== report: $out/report/report.md"
else
  cmake --build "$build" -j "$jobs"
  echo "== running the test suite"
  ctest --test-dir "$build" --output-on-failure -j "$jobs"
fi
