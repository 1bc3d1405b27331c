#!/usr/bin/env bash
# Issue 20's faults, tested the way they were found: `vgrip tracker` and `vgrip planner run` as
# processes over UDP multicast in a private network namespace, fed a recorded run's stereo pairs and arm
# states (bus_player). Before the real messages come, on each input: case `forge`, one far-future copy
# (seq + 1e6, utime + 1e12 us, sealed with the cell's key: a sender with a wrong clock); case `burst`,
# the hostile burst (truncations, hostile lengths, corruptions half sealed and half not, another type,
# duplicates) and the forged copy after it. The planner's features input gets them too, its real
# features then coming from the live tracker. Both nodes must live through it, stay small, and answer
# the real traffic within 0.5 s of its coming (features of a real pair, a command stamped with a real
# status), and the planner must track the part on the live features before the 3 s played are over.
# Usage: forged_inputs.sh VGRIP_BINARY BUS_PLAYER_BINARY
set -euo pipefail
vgrip=$1
player=$2
source "$(dirname "$0")/../support/netns.sh"
source "$(dirname "$0")/../support/cell_procs.sh"
"$vgrip" keygen "$work/cell.key" > /dev/null
"$vgrip" demo conveyor --parts 1 --speed 0.25 --seed 2 --no-video --out "$work/out" --record "$work/run.log" \
  --key-file "$work/cell.key" > "$work/demo.log" 2>&1 || fail "the recorded run"
for case in forge burst; do
  flags=(--forge)
  [ "$case" = burst ] && flags+=(--burst)
  "$vgrip" tracker --config "$work/out/tracker.yaml" --lcm-url "$url" --key-file "$work/cell.key" > "$work/tracker-$case.log" 2>&1 & tracker=$!
  "$vgrip" planner run --config "$work/out/planner.yaml" --lcm-url "$url" --key-file "$work/cell.key" > "$work/planner-$case.log" 2>&1 & planner=$!
  for _ in $(seq 100); do
    grep -q "tracker running" "$work/tracker-$case.log" && grep -q "planner running" "$work/planner-$case.log" && break
    sleep 0.1
  done
  "$player" --log "$work/run.log" --url "$url" --key-file "$work/cell.key" --play VGRIP_STEREO,VGRIP_ARM_STATUS \
    --attack-only VGRIP_FEATURES --watch VGRIP_FEATURES,VGRIP_ARM_COMMAND,VGRIP_GRIP_STATUS "${flags[@]}" --seconds 3 > "$work/player-$case.log" 2>&1 || fail "$case: player"
  echo "== $case: $(grep recovered "$work/player-$case.log" | tr '\n' ' ')"
  kill -0 $tracker && kill -0 $planner || fail "$case: a node died"
  for p in $tracker $planner; do
    rss=$(awk '/VmRSS/ {print $2}' /proc/$p/status)
    echo "   pid $p resident $((rss / 1024)) MB"
    [ "$rss" -lt 600000 ] || fail "$case: a node grew to $((rss / 1024)) MB"
  done
  kill -TERM $tracker $planner
  wait $tracker || fail "$case: tracker did not exit cleanly"
  wait $planner || fail "$case: planner did not exit cleanly"
  for c in VGRIP_FEATURES VGRIP_ARM_COMMAND; do
    ms=$(awk -v c=$c '$1 == "recovered" && $2 == c {print $3}' "$work/player-$case.log")
    [ "$ms" != never ] || fail "$case: nothing on $c answered the real traffic"
    awk -v m="$ms" 'BEGIN {exit !(m < 500)}' || fail "$case: $c answered the real traffic only after $ms ms"
  done
  grep -q "recovered VGRIP_GRIP_STATUS [0-9.]* ms" "$work/player-$case.log" || fail "$case: the planner never tracked the part" 
done
echo PASS
