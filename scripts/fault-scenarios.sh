#!/usr/bin/env bash
# The conveyor demo under injected faults (issue 9's scenarios), one process, deterministic: the clean
# run, 20 % loss on features and commands, 100 ms latency spikes, duplicated and reordered features, and
# the tracker and the planner killed and restarted mid-grasp (of the second part). Prints a table: fault,
# success rate, worst grasp error, gripper collisions, watchdog holds, arm at rest after a planner kill.
# Usage: scripts/fault-scenarios.sh [PARTS] [OUT_DIR]   (the release build must exist)
set -euo pipefail
cd "$(dirname "$0")/.."
parts=${1:-10}
out=${2:-fault-scenarios}
vgrip=./build/release/vgrip
mkdir -p "$out"
# Part k (from 1) is fed at 7 (k - 1) s; the second part is tracked from about 7.8 s and gripped from 9.1 s.
declare -a names specs
names+=(clean);                 specs+=("")
names+=(loss20);                specs+=("--fault VGRIP_FEATURES:drop=0.2 --fault VGRIP_ARM_COMMAND:drop=0.2")
names+=(spikes100ms);           specs+=("--fault VGRIP_(FEATURES|ARM_COMMAND|ARM_STATUS):spike=0.1,spike_prob=0.05")
names+=(dup_reorder);           specs+=("--fault VGRIP_FEATURES:dup=0.2,reorder=0.2")
names+=(tracker_restart);       specs+=("--restart tracker@8.3+1.0")
names+=(planner_restart);       specs+=("--restart planner@9.5+1.0")
printf "| %-16s | %-10s | %-24s | %-10s | %-8s | %-14s |\n" fault gripped "worst error mm / deg" collisions "holds" "kill to rest s"
printf "|%s|%s|%s|%s|%s|%s|\n" ------------------ ------------ -------------------------- ------------ ---------- ----------------
for i in "${!names[@]}"; do
  n=${names[$i]}
  # shellcheck disable=SC2086
  "$vgrip" demo conveyor --parts "$parts" --seed 1 --no-video --out "$out/$n" ${specs[$i]} > "$out/$n.log" 2>&1 || true
  python3 - "$out/$n/report.json" "$n" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
k = ", ".join("%.3f" % x for x in r.get("planner_kill_to_rest_s", [])) or "-"
print("| %-16s | %2d/%-2d %3.0f%% | %7.2f / %-14.2f | %-10d | %-8d | %-14s |" % (sys.argv[2], r["grasped"], r["parts"],
      100 * r["success_rate"], r["grasp_error_mm"]["max"], r["grasp_error_deg"]["max"], r["collisions"]["samples"], r["watchdog_holds"], k))
PY
done
