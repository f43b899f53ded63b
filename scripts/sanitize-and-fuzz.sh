#!/usr/bin/env bash
# The sanitizer stage of CI, `bash scripts/setup.sh sanitize` (docs/sanitizers.md):
# builds the whole project with clang, AddressSanitizer and
# UndefinedBehaviorSanitizer in its own build directory, on the eigen GEMM
# backend (the test command's build runs libxsmm's), runs every test but the
# slow learning ones there, then runs each libFuzzer target of fuzz/ for a
# bounded time. Any sanitizer report, leak, crash or test failure fails it.
# Environment: AEROGRAD_SAN_BUILD_DIR (default: build-san), AEROGRAD_JOBS
# (default: nproc), AEROGRAD_FUZZ_SECONDS (the fuzzing budget, shared out
# evenly over the targets, at least 10 s each; default 240: 40 s for each of
# the six, 120 s of wall time on two cores).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${AEROGRAD_SAN_BUILD_DIR:-$root/build-san}
jobs=${AEROGRAD_JOBS:-$(nproc)}
fuzz_seconds=${AEROGRAD_FUZZ_SECONDS:-240}
command -v clang++ >/dev/null || { echo "sanitize-and-fuzz: clang++ not found (bash scripts/setup.sh sanitize installs it)" >&2; exit 1; }

# -O2 without NDEBUG: Eigen needs inlining (a training step runs ~5x faster
# than at -O1 under the sanitizers, which pays for the longer compile), and
# the library's, Eigen's and nlohmann-json's asserts stay on. No benchmarks:
# nothing here would measure them. No Python module: an ASan-instrumented
# extension needs the sanitizer runtime preloaded into the interpreter, and the
# C++ it wraps is tested here directly. -DAEROGRAD_GEMM=eigen: the test
# command runs the suite on libxsmm's kernels, so this stage runs it on the
# other backend (autograd/gemm.hpp), and CI has run every test on both; the
# sanitizers see into Eigen's products, not into libxsmm's generated code.
echo "== configuring and building the sanitizer build in $build"
started=$SECONDS
cmake -S "$root" -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DAEROGRAD_SANITIZE=ON -DAEROGRAD_GEMM=eigen -DAEROGRAD_BUILD_BENCH=OFF -DAEROGRAD_PYTHON=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -gline-tables-only" \
  -DAEROGRAD_FUZZ_SECONDS="$fuzz_seconds" >/dev/null
cmake --build "$build" -j "$jobs"
echo "== sanitizer build: $((SECONDS - started)) s"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:check_initialization_order=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# The install test builds a small project against the installed, sanitized
# package: it must use the same compiler (and so the same sanitizer runtime).
export CXX=clang++

echo "== running the test suite under ASan + UBSan (without the slow learning tests)"
started=$SECONDS
ctest --test-dir "$build" --output-on-failure -j "$jobs" -LE '^(slow|fuzz)$'
echo "== sanitized tests: $((SECONDS - started)) s"

echo "== fuzzing: $fuzz_seconds s shared out over the targets"
started=$SECONDS
ctest --test-dir "$build" --output-on-failure -j "$jobs" -L '^fuzz$'
echo "== fuzzing: $((SECONDS - started)) s"
