#!/usr/bin/env bash
# usage: consumer_test.sh BUILD_DIR CONSUMER_SOURCE SCRATCH_DIR
set -euo pipefail
build=$1 consumer=$2 scratch=$3
rm -rf "$scratch"
mkdir -p "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" >"$scratch/install.log"
test -f "$scratch/prefix/include/aerograd/autograd/tape.hpp"
cmake -S "$consumer" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$scratch/prefix" -DCMAKE_BUILD_TYPE=Release \
  >"$scratch/configure.log"
cmake --build "$scratch/build" >"$scratch/build.log"
out=$("$scratch/build/consumer")
echo "$out"
[ "$out" = "consumer ok" ]
