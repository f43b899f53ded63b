#!/usr/bin/env bash
# The two set-up commands of the README, in one script:
#   bash scripts/setup.sh run       install what is missing, build, run the small default job
#   bash scripts/setup.sh test      install what is missing, build, run the whole test suite, then
#                                   the autograd, nn and rl-loss tests on the other GEMM backend (eigen)
# and the second stage of CI (.ci/run runs test, then this):
#   bash scripts/setup.sh sanitize  install what is missing, then the sanitizer build's tests and
#                                   the fuzzers (scripts/sanitize-and-fuzz.sh, docs/sanitizers.md)
# Environment: AEROGRAD_BUILD_DIR (default: build), AEROGRAD_EIGEN_BUILD_DIR (default:
# build-eigen), AEROGRAD_JOBS (default: nproc).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
mode=${1:-}
case "$mode" in
  run|test|sanitize) ;;
  *) echo "usage: bash scripts/setup.sh run|test|sanitize   (got '${mode}')" >&2; exit 2 ;;
esac

# Debian packages the build needs; the test suite needs a few more.
packages=(cmake g++ make git libeigen3-dev libxsmm-dev googletest libgtest-dev libbenchmark-dev
          libcli11-dev libboost-dev nlohmann-json3-dev gnuplot-nox parallel
          pybind11-dev python3-dev python3-numpy)
if [ "$mode" != run ]; then
  # clang + its runtime libraries (ASan, UBSan, libFuzzer: only recommended by
  # clang, so named) and llvm (llvm-symbolizer, for readable sanitizer reports).
  packages+=(slurmctld slurmd slurm-client munge clang libclang-rt-14-dev llvm)
  # The Python module's tests (pytest; a small PyTorch agent on the module).
  packages+=(python3-pytest python3-torch)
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

if [ "$mode" = run ]; then
  # Only the tool the study needs, not the tests and benchmarks.
  cmake --build "$build" -j "$jobs" --target aerograd
  # A small study: SAC at the paper's preset and at the tuned one beside A*+P
  # on the paper's arena (8 obstacles), 2 seeds, 100,000 steps each.
  out=${AEROGRAD_RUNS:-$root/runs/quickstart}
  echo "== running a small default study in $out"
  "$build/apps/aerograd" experiment main --algos sac --preset paper,tuned --seeds 42,123 --steps 100000 \
    --eval-every 10000 --eval-episodes 40 --jobs 2 --out "$out"
  "$build/apps/aerograd" report "$out"
  echo "== report: $out/report/report.md"
else
  cmake --build "$build" -j "$jobs"
  echo "== running the test suite"
  ctest --test-dir "$build" --output-on-failure -j "$jobs"
  # The other GEMM backend (autograd/gemm.hpp): the tape's and the networks'
  # tests (every gradcheck, the allocation counts), the losses' gradchecks of
  # rl/, and a bitwise-determinism
  # test of training, not the whole suite a second time, which would not fit
  # the time the command may take.
  eigen_build=${AEROGRAD_EIGEN_BUILD_DIR:-$root/build-eigen}
  echo "== the eigen GEMM backend in $eigen_build: autograd and nn tests"
  cmake -S "$root" -B "$eigen_build" -DCMAKE_BUILD_TYPE=Release -DAEROGRAD_GEMM=eigen -DAEROGRAD_BUILD_BENCH=OFF >/dev/null
  targets=()
  for src in "$root"/tests/autograd/test_*.cpp "$root"/tests/nn/test_*.cpp; do targets+=("$(basename "$src" .cpp)"); done
  # The learning library's tests that gradcheck its losses (SAC, TD3, PPO, DQN).
  rl_gradchecks=(test_sac_losses test_td3_losses test_ppo test_dqn)
  targets+=("${rl_gradchecks[@]}")
  cmake --build "$eigen_build" -j "$jobs" --target "${targets[@]}"
  for folder in autograd nn; do
    ctest --test-dir "$eigen_build/tests/$folder" --output-on-failure --no-tests=error -j "$jobs" -LE slow
  done
  ctest --test-dir "$eigen_build/tests/nn" --output-on-failure --no-tests=error -R '^LearnRegression\.SameSeedSameFinalWeightsBitwise$'
  for t in "${rl_gradchecks[@]}"; do "$eigen_build/tests/rl/$t" --gtest_brief=1; done
fi
