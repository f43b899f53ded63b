#!/usr/bin/env bash
# One sitting of the SAC update's ratios (bench/README.md, "rl"), on one
# pinned core: the core's clock and FMA peak (bench_gemm), then ROUNDS rounds
# of BM_SacUpdate (medians of 5 repetitions: the tape, the hand-written
# update, the 45 products alone and their fraction of the peak) each followed
# by the libtorch SAC update (bench/libtorch/sac_update.cpp, medians of 5 x
# 2,000 updates), then the peak again. The CPU and the load average are
# printed before every binary, and a table of the ratios at the end.
#
#   bash scripts/bench-sac-sitting.sh [ROUNDS]        (default 3; scripts/setup.sh bench runs it)
#
# Needs bench_sac and bench_gemm in AEROGRAD_BUILD_DIR (default: build). The
# libtorch side needs Debian's libtorch-dev; it is compiled into the build
# directory, and run on serial OpenBLAS (libtorch calls whichever libblas.so.3
# the system selects, the reference BLAS unless told otherwise): the package
# libopenblas0-serial is unpacked into the build directory with
# `apt-get download`, not installed, so nothing of the system changes.
# Without libtorch-dev the libtorch columns say so and the rest is measured.
# Environment: AEROGRAD_BENCH_CORE (default: the last core).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${AEROGRAD_BUILD_DIR:-$root/build}
rounds=${1:-3}
if ! [[ "$rounds" =~ ^[1-9][0-9]*$ ]]; then
  echo "bench-sac-sitting: ROUNDS = '$rounds': a whole number >= 1" >&2
  exit 2
fi
core=${AEROGRAD_BENCH_CORE:-$(($(nproc) - 1))}
if ! [[ "$core" =~ ^[0-9]+$ ]] || [ "$core" -ge "$(nproc)" ]; then
  echo "bench-sac-sitting: AEROGRAD_BENCH_CORE = '$core': a core number from 0 to $(($(nproc) - 1))" >&2
  exit 2
fi
sac=$build/bench/rl/bench_sac
gemm=$build/bench/autograd/bench_gemm
for b in "$sac" "$gemm"; do
  if [ ! -x "$b" ]; then
    echo "bench-sac-sitting: $b is not built (cmake --build $build --target bench_sac bench_gemm)" >&2
    exit 2
  fi
done

# The libtorch program and its BLAS, both inside the build directory.
torch_bin=""
if [ -f /usr/include/torch/csrc/api/include/torch/torch.h ]; then
  torch_bin=$build/bench/libtorch/sac_update_libtorch
  if [ ! -x "$torch_bin" ] || [ "$root/bench/libtorch/sac_update.cpp" -nt "$torch_bin" ]; then
    echo "== compiling bench/libtorch/sac_update.cpp"
    mkdir -p "$(dirname "$torch_bin")"
    g++ -O2 -std=c++17 "$root/bench/libtorch/sac_update.cpp" -o "$torch_bin.tmp" \
      -I/usr/include/torch/csrc/api/include -ltorch -ltorch_cpu -lc10
    mv "$torch_bin.tmp" "$torch_bin"
  fi
  blas_dir=$build/bench/libtorch/openblas-serial
  if [ ! -d "$blas_dir/usr" ]; then
    echo "== unpacking libopenblas0-serial into $blas_dir (apt-get download; not installed)"
    tmp=$(mktemp -d)
    (cd "$tmp" && apt-get download -qq -o APT::Sandbox::User=root libopenblas0-serial >/dev/null)
    dpkg -x "$tmp"/libopenblas0-serial_*.deb "$blas_dir.tmp"
    rm -rf "$tmp"
    mv "$blas_dir.tmp" "$blas_dir"
  fi
  blas_so=$(find "$blas_dir" -name 'libblas.so.3' | head -1)
  if [ -z "$blas_so" ]; then
    echo "bench-sac-sitting: no libblas.so.3 in $blas_dir (remove it to unpack libopenblas0-serial again)" >&2
    exit 1
  fi
  blas_lib=$(dirname "$blas_so")
else
  echo "== libtorch-dev is not installed: the libtorch columns are left out (scripts/setup.sh bench installs it)"
fi

cpu() {
  lscpu | awk -F: '/^Model name/ {gsub(/^ +/, "", $2); m=$2} /^CPU family/ {gsub(/ /, "", $2); f=$2}
                   /^Model:/ {gsub(/ /, "", $2); n=$2} END {printf "%s (family %s, model %s)", m, f, n}'
}
load() { cut -d' ' -f1-3 /proc/loadavg; }
counter() { grep -o "$1=[0-9.e+-]*" | head -1 | cut -d= -f2; }
peak() {
  echo "== load $(load); bench_gemm Clock|Fma on core $core"
  taskset -c "$core" "$gemm" --benchmark_filter='Clock|Fma' 2>/dev/null | grep -E '^BM_' || true
}

echo "== $(cpu), $(nproc) cores; commit $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo "== $("$sac" --benchmark_filter=BM_SacActDeterministic --benchmark_min_time=0.01 2>&1 |
         grep -E '^(aerograd_gemm|aerograd_native):' | tr '\n' ' ')"
peak
rows=()
for r in $(seq 1 "$rounds"); do
  echo "== round $r: load $(load); bench_sac BM_SacUpdate on core $core"
  line=$(taskset -c "$core" "$sac" --benchmark_filter=BM_SacUpdate --benchmark_repetitions=5 \
           --benchmark_report_aggregates_only=true 2>/dev/null | grep 'BM_SacUpdate/manual_time_median')
  echo "$line"
  tape=$(counter tape_us <<<"$line"); hand=$(counter hand_us <<<"$line"); ratio=$(counter tape_over_hand <<<"$line")
  floor=$(counter floor_us <<<"$line"); of_peak=$(counter floor_of_peak <<<"$line")
  torch="-"; torch_ratio="-"
  if [ -n "$torch_bin" ]; then
    echo "== round $r: load $(load); libtorch SAC update on core $core"
    out=$(LD_LIBRARY_PATH="$blas_lib" OPENBLAS_NUM_THREADS=1 taskset -c "$core" "$torch_bin" 2000 5)
    echo "$out"
    # The median of the rounds' medians.
    torch=$(grep -o 'libtorch_sac_update_us [0-9.]*' <<<"$out" | cut -d' ' -f2 | sort -n |
              awk '{v[NR] = $1} END {if (NR) print v[int((NR + 1) / 2)]}')
    if [ -n "$torch" ]; then
      torch_ratio=$(awk -v a="$torch" -v b="$tape" 'BEGIN {printf "%.2f", a / b}')
    else
      torch="?"
    fi
  fi
  rows+=("| $r | $tape | $hand | **$ratio** | $floor | $of_peak | $torch | **$torch_ratio** |")
done
peak
echo "== load $(load) after the last binary"
echo
echo "| round | tape_us | hand_us | tape / hand (goal <= 1.05) | floor_us | products' fraction of peak | libtorch us | libtorch / tape (goal >= 5) |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
printf '%s\n' "${rows[@]}"
