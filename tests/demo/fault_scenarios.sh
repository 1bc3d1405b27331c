#!/usr/bin/env bash
# Issue 9's fault scenarios, bounded (3 parts each, one process, deterministic): with 20 % loss on
# features and commands, duplicated and reordered features and 100 ms latency spikes every part is still
# gripped; with the arm status cut during TRACK the planner's watchdog holds the arm; with the tracker and
# the planner killed and restarted mid-grasp the arm is at rest within 0.5 s of losing the planner; with the
# planner killed in the blind final approach the belt stops with the arm and the restarted planner backs
# out first; no run lets the gripper touch the belt or a part it does not hold. (scripts/fault-scenarios.sh: the table.)
# Usage: fault_scenarios.sh VGRIP_BINARY OUT_DIR
set -euo pipefail
vgrip=$1 out=$2
rm -rf "$out"
mkdir -p "$out"
fail() { echo "FAIL: $*"; tail -30 "$out"/*.log; exit 1; }
json() { python3 -c "import json,sys; r=json.load(open('$1')); print($2)"; }

"$vgrip" demo conveyor --parts 3 --no-video --out "$out/lossy" \
  --fault "VGRIP_FEATURES:drop=0.2,dup=0.1,reorder=0.1,spike=0.1,spike_prob=0.05" \
  --fault "VGRIP_ARM_COMMAND:drop=0.2,spike=0.1,spike_prob=0.05" --fault "VGRIP_ARM_STATUS:spike=0.1,spike_prob=0.05" \
  > "$out/lossy.log" 2>&1 || fail "lossy run"
[ "$(json "$out/lossy/report.json" 'r["grasped"]')" = 3 ] || fail "lossy run: not every part gripped"
[ "$(json "$out/lossy/report.json" 'r["collisions"]["samples"]')" = 0 ] || fail "lossy run: a collision"
grep -q "VGRIP_FEATURES: received [0-9]*, forwarded [0-9]*, dropped [1-9]" "$out/lossy.log" || fail "no features were dropped"

"$vgrip" demo conveyor --parts 3 --no-video --out "$out/cut" --fault "VGRIP_ARM_STATUS:outage=1.0-1.3" \
  --restart tracker@8.3+1.0 --restart planner@16.2+1.0 > "$out/cut.log" 2>&1 || true
grep -q "HOLD: watchdog: no arm status" "$out/cut.log" || fail "the planner did not hold on stale arm status"
grep -q "HOLD: watchdog: features" "$out/cut.log" || fail "the planner did not hold when the tracker died"
[ "$(json "$out/cut/report.json" 'r["collisions"]["samples"]')" = 0 ] || fail "restart run: a collision"
[ "$(json "$out/cut/report.json" 'len(r["planner_kill_to_rest_s"]) == 1 and r["planner_kill_to_rest_s"][0] < 0.5')" = True ] \
  || fail "the arm was not at rest within 0.5 s of losing the planner"
[ "$(json "$out/cut/report.json" 'r["grasped"] >= 1')" = True ] || fail "nothing gripped around the restarts"
json "$out/cut/report.json" '"restart run: gripped %d of 3, arm at rest %.3f s after the planner died" % (r["grasped"], r["planner_kill_to_rest_s"][0])'

# The planner killed in the blind final approach (GRIP runs from 1.5 s to 2.8 s for the first part): the
# arm stops over the belt, the interlock stops the belt, and the restarted planner backs out along the
# approach before anything else; the belt runs again and the part rides on, untouched. At 2.5 s the
# approach is fast and 13 mm short of Ga: an arm that extrapolated the descent for its 0.1 s watchdog, and
# then braked joint by joint, pushed the fingers 0.9 mm into the belt here.
"$vgrip" demo conveyor --parts 1 --no-video --out "$out/blind" --restart planner@2.5+1.0 > "$out/blind.log" 2>&1 || true
grep -q "planner killed" "$out/blind.log" || fail "blind run: the planner was not killed"
grep -q "GRIP.*planner in another process" "$out/blind.log" || fail "blind run: the planner was not killed in GRIP"
grep -q "belt stopped until the TCP leaves" "$out/blind.log" || fail "blind run: the belt did not stop with the arm"
grep -q "backing out along the approach first" "$out/blind.log" || fail "blind run: the restarted planner did not back out"
grep -q "belt running again" "$out/blind.log" || fail "blind run: the belt did not run again"
[ "$(json "$out/blind/report.json" 'r["collisions"]["samples"]')" = 0 ] || fail "blind run: a collision"
[ "$(json "$out/blind/report.json" 'r["belt_interlock_stops"]')" = 1 ] || fail "blind run: not one interlock stop"
[ "$(json "$out/blind/report.json" 'r["planner_kill_to_rest_s"][0] < 0.5')" = True ] || fail "blind run: the arm was not at rest within 0.5 s"
echo "blind run: planner killed in GRIP, belt stopped once, backed out, no contact"
echo PASS
