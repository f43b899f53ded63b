#!/usr/bin/env bash
# Copies the raw data of tuning rows (every run directory s<seed> below ROOT:
# config.json, episodes.csv, curve.csv, eval.json; no weights, no checkpoints,
# no logs) into DEST, keeping the paths below ROOT. DEST must not exist yet.
#   bash scripts/tuning/archive.sh runs/tuning results/tuning/2026-12
set -euo pipefail
root=$1 dest=$2
[ -d "$root" ] || { echo "archive.sh: '$root' is not a directory" >&2; exit 2; }
[ -e "$dest" ] && { echo "archive.sh: '$dest' exists; give a new directory" >&2; exit 2; }
tmp="$dest.tmp.$$"
trap 'rm -rf "$tmp"' EXIT
n=0
while IFS= read -r eval; do
  run=$(dirname "$eval")
  rel=${run#"$root"/}
  mkdir -p "$tmp/$rel"
  for f in config.json episodes.csv curve.csv eval.json; do
    [ -f "$run/$f" ] || { echo "archive.sh: '$run' lacks $f" >&2; exit 2; }
    cp "$run/$f" "$tmp/$rel/$f"
  done
  n=$((n + 1))
done < <(find "$root" -path '*/s[0-9]*/eval.json' | sort)
[ "$n" -gt 0 ] || { echo "archive.sh: no complete run (s<seed>/eval.json) under '$root'" >&2; exit 2; }
mkdir -p "$(dirname "$dest")"
mv "$tmp" "$dest"
trap - EXIT
echo "$n runs archived in $dest ($(du -sh "$dest" | cut -f1))"
