#!/usr/bin/env bash
# How tests/rsi/data/storm_restart.rsirec was made (run by hand; the replay test reads the file): `vgrip arm
# rsi --record` against rsi_peer, a KUKA controller's RSI end, over UDP on 127.0.0.1 and the cell bus over
# UDP multicast in a private network namespace. The peer sends one signed PTP (+30 deg on A1, -10 on A3).
# While the arm is on its way, the node is stopped (SIGSTOP) for 0.12 s: the controller counts 30 or so
# late answers in Delay and keeps its correction, and the node then answers the queued datagrams
# back to back: a late-answer storm. At 1.5 s the controller switches RSI off and on again within 30 ms
# (less than the node's silence window): its Delay count starts again.
# Usage: record_session.sh VGRIP_BINARY RSI_PEER_BINARY OUT.rsirec
set -euo pipefail
vgrip=$1 peer=$2 out=$3
source "$(dirname "$0")/../support/netns.sh"
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
"$vgrip" keygen "$work/cell.key" > /dev/null
"$vgrip" arm rsi --bind 127.0.0.1:49152 --key-file "$work/cell.key" --duration 2.4 --record "$out" > "$work/arm.out" 2> "$work/arm.log" & arm=$!
for _ in $(seq 100); do grep -q "waiting for the controller" "$work/arm.log" && break; sleep 0.05; done
"$peer" --node 127.0.0.1:49152 --seconds 1.9 --start "10 -80 100 0 40 0" --ptp "30 0 -10 0 0 0" --key-file "$work/cell.key" \
  --restart-at 1.5 --restart-gap-ms 30 --out "$work/peer.json" > "$work/peer.log" 2>&1 & peer_pid=$!
sleep 0.55
kill -STOP $arm
sleep 0.12
kill -CONT $arm
wait $peer_pid
wait $arm
cat "$work/peer.log" "$work/arm.out" "$work/peer.json"
