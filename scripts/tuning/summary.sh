#!/usr/bin/env bash
# Per-seed final evaluation of a tuning row (eval.json of each run directory
# under DIR): success %, battery used %, and the best learning-curve point.
set -euo pipefail
dir=$1
/usr/bin/python3 - "$dir" <<'PY'
import json, pathlib, statistics, sys, csv
root = pathlib.Path(sys.argv[1])
rows = []
for run in sorted(root.glob("s*/eval.json"), key=lambda p: int(p.parent.name[1:])):
    e = json.loads(run.read_text())
    curve = list(csv.DictReader(open(run.parent / "curve.csv")))
    best = max(curve, key=lambda r: float(r["success_rate"])) if curve else None
    rows.append((run.parent.name, 100 * e["summary"]["success_rate"], e["summary"]["battery_used"],
                 f'{100*float(best["success_rate"]):.0f} at {int(float(best["step"]))}' if best else "-"))
for name, sr, bat, best in rows:
    print(f"{root.name} {name}: success {sr:.1f} %, battery {bat:.1f} %, best curve point {best}")
if rows:
    srs = [r[1] for r in rows]
    sd = statistics.stdev(srs) if len(srs) > 1 else 0
    print(f"{root.name} mean: success {statistics.mean(srs):.1f} ± {sd:.1f} % over {len(srs)} seeds "
          f"({', '.join(f'{s:.1f}' for s in srs)}), battery {statistics.mean(r[2] for r in rows):.1f} %")
PY
