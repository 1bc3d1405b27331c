#!/usr/bin/env bash
# The conveyor cell as three real processes, against the clock — the demo's simulator, `vgrip tracker`
# (its defaults are the demo cell) and the plant-side `vgrip planner run` with the taught cell file the
# simulator process writes — over LCM's UDP multicast inside a private network namespace whose only
# interface is lo: one part is gripped. With `relay`, the simulator talks on a multicast port of its own
# and a fourth process, `vgrip relay`, carries images and arm status to the nodes and their commands back,
# losing 20 % of the commands and delaying the images, and the part printed with AprilTag Standard41h12
# (simulator and tracker told so): the part is still gripped. With `keychange`, three
# parts at 0.25 m/s and the cell key changed while they run, as an operator does it (a new key as KEY.next
# beside every node's key file, then moved onto it): every part gripped, no message refused for its key.
# Usage: multiprocess_demo.sh VGRIP_BINARY [relay|keychange]
set -euo pipefail
vgrip=$1
mode=${2:-direct}
source "$(dirname "$0")/../support/netns.sh"
source "$(dirname "$0")/../support/cell_procs.sh"
sim_url=$url
if [ "$mode" = relay ]; then
  sim_url="udpm://239.255.76.67:7668?ttl=0&recv_buf_size=4194304"
  "$vgrip" relay --from "$sim_url" --to "$url" --channels "VGRIP_(STEREO|ARM_STATUS)" --back VGRIP_ARM_COMMAND \
    --fault "VGRIP_ARM_COMMAND:drop=0.2" --fault "VGRIP_STEREO:delay=0.005,jitter=0.005" > "$work/relay.log" 2>&1 & relay=$!
fi
family=()
[ "$mode" = relay ] && family=(--tag-family Standard41h12)
cell=(--speed 0.1 --parts 1 --seed 3 --lcm-url "$sim_url" "${family[@]}")
[ "$mode" = keychange ] && cell=(--speed 0.25 --parts 3 --seed 3 --lcm-url "$sim_url")

"$vgrip" keygen "$work/cell.key" > /dev/null
"$vgrip" tracker --lcm-url "$url" --key-file "$work/cell.key" "${family[@]}" > "$work/tracker.log" 2>&1 & tracker=$!
# The simulator process teaches the cell first and writes taught_cell.yaml; the plant-side planner
# command then runs with that file (its place position: A1 swung away from the belt).
"$vgrip" demo conveyor "${cell[@]}" --node sim --no-video --out "$work/out" --key-file "$work/cell.key" > "$work/sim.log" 2>&1 & sim=$!
for _ in $(seq 100); do
  [ -s "$work/out/taught_cell.yaml" ] && grep -q "tracker running" "$work/tracker.log" && break
  sleep 0.1
done
[ -s "$work/out/taught_cell.yaml" ] || fail "no taught cell from the simulator"
"$vgrip" planner run --taught "$work/out/taught_cell.yaml" --lcm-url "$url" --place-deg "-100 -80 100 0 70 0" \
  --key-file "$work/cell.key" > "$work/planner.log" 2>&1 & planner=$!
if [ "$mode" = keychange ]; then
  # The first part is gripped with the old key, the others after the change (parts 7 s apart, the first at 3 s).
  for _ in $(seq 200); do grep -q "part 1/3: gripped" "$work/sim.log" && break; sleep 0.1; done
  "$vgrip" keygen "$work/cell.key.next" > /dev/null
  sleep 2.5  # every node looks at its key file once a second: all accept the new key now
  mv "$work/cell.key.next" "$work/cell.key"
fi
wait $sim || true
kill -TERM $tracker $planner
wait $tracker || fail "tracker did not exit cleanly"
wait $planner || fail "planner did not exit cleanly"
if [ "$mode" = keychange ]; then
  grep -q "gripped 3 of 3 parts" "$work/sim.log" || fail "not every part was gripped across the key change"
  for f in sim tracker planner; do
    grep -q "signs from now on" "$work/$f.log" || fail "$f did not change its key"
    ! grep -Eq "\((unknown_key|unauthenticated|unsigned)\)" "$work/$f.log" || fail "$f refused messages for their key"
  done
  grep -h "signs from now on" "$work"/*.log
else
  grep -q "gripped 1 of 1 parts" "$work/sim.log" || fail "the part was not gripped"
  grep -q '"grasped": 1' "$work/out/report.json" || fail "report.json does not say so"
fi
grep "grasp error" "$work/sim.log"
if [ "$mode" = relay ]; then
  kill -TERM $relay
  wait $relay || fail "relay did not exit cleanly"
  grep "VGRIP_ARM_COMMAND: received" "$work/relay.log" | tail -1
  grep -q "VGRIP_ARM_COMMAND: received [0-9]*, forwarded [0-9]*, dropped [1-9]" "$work/relay.log" || fail "the relay dropped no command"
fi
echo "PASS"
