#!/usr/bin/env bash
# `vgrip demo conveyor` end to end: one part gripped, and everything a person looks at is written.
# Usage: demo_cli.sh VGRIP_BINARY OUT_DIR
set -euo pipefail
vgrip=$1 out=$2
rm -rf "$out"
"$vgrip" demo conveyor --parts 1 --speed 0.25 --out "$out"
grep -q '"grasped": 1' "$out/report.json"
for f in overview.mp4 views_part0.png grip_error.png predictor_error.png taught_cell.yaml truth.csv tracker.yaml planner.yaml part.cao; do
  test -s "$out/$f" || { echo "FAIL: $f missing or empty"; exit 1; }
done
head -1 "$out/truth.csv" | grep -q '^t_s,body,x_m'
grep -q ',part0,' "$out/truth.csv"
echo PASS
