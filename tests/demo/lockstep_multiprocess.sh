#!/usr/bin/env bash
# Lockstep across processes: `vgrip tracker --lockstep` and `vgrip planner run --lockstep` (with the config
# files the demo writes) and the demo's simulator with --node sim --lockstep, over LCM's UDP multicast in
# a private network namespace, grip the part exactly as the one-process demo over memq:// does: the
# ground truth of the two runs (flange and part poses, every 4 ms) is identical, byte for byte, until the
# simulator process stops (it cannot see the planner's phase, so it stops once the part is placed;
# the one-process run waits until the planner is back at Look). The simulator process records the run
# (--record: every message on the wire, its own images as they came back to it), and the tracker and
# planner replayed from that log publish what they did live. Not lcm-logger: a passive listener that falls
# behind under load loses a 600 kB stereo pair from its receive buffer (seen in CI rehearsals), while the
# simulator reads its socket all the time it waits for the lockstep answers. Planner and simulator share a
# key file (signed commands); the one-process run signs with a key of its own.
# Usage: lockstep_multiprocess.sh VGRIP_BINARY LOG_DIFF_BINARY
set -euo pipefail
vgrip=$1
log_diff=$2
source "$(dirname "$0")/../support/netns.sh"
source "$(dirname "$0")/../support/cell_procs.sh"
cell=(--parts 1 --speed 0.25 --seed 5 --no-video)

"$vgrip" demo conveyor "${cell[@]}" --out "$work/ref" > "$work/ref.log" 2>&1 || fail "the one-process run"
"$vgrip" keygen "$work/cell.key" > /dev/null
"$vgrip" tracker --config "$work/ref/tracker.yaml" --lcm-url "$url" --lockstep --key-file "$work/cell.key" > "$work/tracker.log" 2>&1 & tracker=$!
"$vgrip" planner run --config "$work/ref/planner.yaml" --lcm-url "$url" --lockstep --key-file "$work/cell.key" > "$work/planner.log" 2>&1 & planner=$!
"$vgrip" demo conveyor "${cell[@]}" --out "$work/steps" --node sim --lockstep --lcm-url "$url" --key-file "$work/cell.key" \
  --record "$work/wire.lcmlog" > "$work/sim.log" 2>&1 \
  || fail "the simulator process"
kill -TERM $tracker $planner
wait $tracker || fail "tracker did not exit cleanly"
wait $planner || fail "planner did not exit cleanly"
grep -q "gripped 1 of 1" "$work/sim.log" || fail "the part was not gripped across processes"
grep "grasp error" "$work/ref.log" "$work/sim.log"
if grep -q "did not answer" "$work/sim.log"; then fail "a lockstep answer was missing"; fi
rows=$(wc -l < "$work/steps/truth.csv")
[ "$rows" -gt 2000 ] || fail "the lockstep run's truth has only $rows rows"
head -n "$rows" "$work/ref/truth.csv" | cmp - "$work/steps/truth.csv" || fail "the runs differ"
echo "truth.csv: $rows rows ($(tail -1 "$work/steps/truth.csv" | cut -d, -f1) s), identical"
"$vgrip" tracker --config "$work/ref/tracker.yaml" --lcm-url "file://$work/wire.lcmlog" --replay-out "$work/tracker.lcmlog" --key-file "$work/cell.key"
"$vgrip" planner run --config "$work/ref/planner.yaml" --lcm-url "file://$work/wire.lcmlog" --replay-out "$work/planner.lcmlog" --key-file "$work/cell.key"
"$log_diff" "$work/wire.lcmlog" "$work/tracker.lcmlog" VGRIP_FEATURES || fail "the tracker replayed from the run's log differs"
"$log_diff" "$work/wire.lcmlog" "$work/planner.lcmlog" VGRIP_ARM_COMMAND || fail "the planner replayed from the run's log differs"
echo PASS
