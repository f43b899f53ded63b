#!/usr/bin/env bash
# usage: run_fuzzer.sh FUZZER SEED_CORPUS WORK_DIR SECONDS
#
# Runs one libFuzzer target for SECONDS, starting from the committed seeds.
# New inputs go to WORK_DIR/corpus/<name> (the seeds stay untouched), crashes
# to WORK_DIR/artifacts/<name>/. Exits non-zero on any crash, leak, timeout,
# sanitizer report or uncaught exception.
set -euo pipefail
fuzzer=$1 seeds=$2 work=$3 seconds=$4
name=$(basename "$fuzzer")
name=${name#fuzz_}
[ -x "$fuzzer" ] || { echo "run_fuzzer.sh: $fuzzer is not built" >&2; exit 1; }
[ -d "$seeds" ] || { echo "run_fuzzer.sh: no seed corpus $seeds" >&2; exit 1; }
mkdir -p "$work/corpus/$name" "$work/artifacts/$name"
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
# Targets whose loader reads a file write each input to a temporary one; on a
# disk, rewriting and renaming a file thousands of times a second waits on
# writeback, so prefer memory.
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then
  export TMPDIR=/dev/shm
fi
# -timeout: one input taking longer is a bug (a hang), not slowness.
# -rss_limit_mb / -malloc_limit_mb: an input asking for gigabytes is reported.
exec "$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
  -print_final_stats=1 -artifact_prefix="$work/artifacts/$name/" "$work/corpus/$name" "$seeds"
