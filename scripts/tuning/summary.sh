#!/usr/bin/env bash
# Per-seed final evaluation of a tuning row (eval.json of each run directory
# s<seed> under DIR): success %, battery used %, and the best learning-curve
# point. With --markdown, one table row instead:
#   | DIR's name | per-seed success (best curve point) | mean success | mean battery |
#   bash scripts/tuning/summary.sh [--markdown] DIR
set -euo pipefail
markdown=0
if [ "${1:-}" = --markdown ]; then markdown=1; shift; fi
dir=$1
/usr/bin/python3 - "$dir" "$markdown" <<'PY'
import csv, json, pathlib, statistics, sys
root, markdown = pathlib.Path(sys.argv[1]), sys.argv[2] == "1"
rows = []
for run in sorted(root.glob("s*/eval.json"), key=lambda p: int(p.parent.name[1:])):
    e = json.loads(run.read_text())["summary"]
    curve = list(csv.DictReader(open(run.parent / "curve.csv")))
    best = max(curve, key=lambda r: float(r["success_rate"])) if curve else None
    best_text = f'{100*float(best["success_rate"]):.0f} at {int(float(best["step"]))//1000}k' if best else "-"
    rows.append((run.parent.name, 100 * e["success_rate"], e["battery_used"], best_text))
if not rows:
    sys.exit(f"{root}: no complete run (s<seed>/eval.json)")
srs = [r[1] for r in rows]
mean_sr, mean_bat = statistics.mean(srs), statistics.mean(r[2] for r in rows)
if markdown:
    cells = " / ".join(f"{sr:.1f} ({best})" for _, sr, _, best in rows)
    print(f"| {root.name} | {cells} | {mean_sr:.1f} | {mean_bat:.1f} |")
    sys.exit(0)
for name, sr, bat, best in rows:
    print(f"{root.name} {name}: success {sr:.1f} %, battery {bat:.1f} %, best curve point {best}")
sd = statistics.stdev(srs) if len(srs) > 1 else 0
print(f"{root.name} mean: success {mean_sr:.1f} ± {sd:.1f} % over {len(srs)} seeds "
      f"({', '.join(f'{s:.1f}' for s in srs)}), battery {mean_bat:.1f} %")
PY
