#!/usr/bin/env bash
# Record and replay: the demo records every message of a run (one process, memq://, lockstep) into an
# LCM log; `vgrip tracker` and `vgrip planner run`, given the demo's config files and the log as a
# file:// URL, publish exactly what the run's own tracker and planner did (features without their
# wall-clock processing time; arm commands and grip status byte for byte).
# Usage: record_replay.sh VGRIP_BINARY LOG_DIFF_BINARY
set -euo pipefail
vgrip=$1
log_diff=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$vgrip" demo conveyor --parts 1 --speed 0.25 --seed 2 --no-video --out "$work/out" --record "$work/run.log" \
  > "$work/demo.log" 2>&1 || { cat "$work/demo.log"; fail "the recorded run"; }
grep -q "gripped 1 of 1" "$work/demo.log" || fail "the recorded run did not grip its part"
"$vgrip" tracker --config "$work/out/tracker.yaml" --lcm-url "file://$work/run.log" --replay-out "$work/tracker.log" --insecure \
  || fail "tracker replay"
"$vgrip" planner run --config "$work/out/planner.yaml" --lcm-url "file://$work/run.log?speed=0" --replay-out "$work/planner.log" --insecure \
  || fail "planner replay"
"$log_diff" "$work/run.log" "$work/tracker.log" VGRIP_FEATURES || fail "the replayed tracker's features differ"
"$log_diff" "$work/run.log" "$work/planner.log" VGRIP_ARM_COMMAND VGRIP_GRIP_STATUS || fail "the replayed planner's outputs differ"
# A planner with another taught cell publishes other commands from the same log: the comparison can fail.
sed 's/^method: 15a/method: 15b/' "$work/out/planner.yaml" > "$work/planner_15b.yaml"
"$vgrip" planner run --config "$work/planner_15b.yaml" --lcm-url "file://$work/run.log" --replay-out "$work/planner_15b.log" --insecure
if "$log_diff" "$work/run.log" "$work/planner_15b.log" VGRIP_ARM_COMMAND > /dev/null; then fail "log_diff did not tell 15b from 15a"; fi
echo PASS
