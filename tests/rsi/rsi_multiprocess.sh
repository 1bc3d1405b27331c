#!/usr/bin/env bash
# `vgrip arm rsi` as a process against rsi_peer, a KUKA controller's RSI end written from the protocol,
# over UDP on 127.0.0.1 and the cell bus over UDP multicast, inside a private network namespace whose only
# interface is lo. The peer sends a datagram every 4 ms against the clock and, once it sees the node's arm
# status, one signed PTP (+5 deg on A1, -3 deg on A3): every datagram is answered with its IPOC, the axes
# arrive at the target, a malformed datagram is held, a controller restart (0.3 s of silence, RSI on again)
# starts a new session from hold. Usage: rsi_multiprocess.sh VGRIP_BINARY RSI_PEER_BINARY
set -euo pipefail
vgrip=$1 peer=$2
source "$(dirname "$0")/../support/netns.sh"
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; for f in "$work"/*.log "$work"/*.json; do echo "--- $f"; cat "$f"; done; exit 1; }
json() { python3 -c "import json; r=json.load(open('$work/peer.json')); print($1)"; }
"$vgrip" keygen "$work/cell.key" > /dev/null
"$vgrip" arm rsi --bind 127.0.0.1:49152 --key-file "$work/cell.key" --duration 5 > "$work/arm.out" 2> "$work/arm.log" & arm=$!
for _ in $(seq 100); do grep -q "waiting for the controller" "$work/arm.log" && break; sleep 0.05; done
"$peer" --node 127.0.0.1:49152 --seconds 3 --start "10 -80 100 0 40 0" --ptp "5 0 -3 0 0 0" --key-file "$work/cell.key" \
  --garbage-at 2.0 --restart-at 2.5 --out "$work/peer.json" > "$work/peer.log" 2>&1 || fail "the peer failed"
wait $arm || fail "the arm node did not exit cleanly"
cat "$work/peer.log" "$work/arm.out"
[ "$(json 'r["ptp_sent"]')" = True ] || fail "the peer never saw the node's arm status"
[ "$(json 'r["wrong_ipoc"]')" = 0 ] || fail "an answer with an IPOC the controller never sent"
[ "$(json 'r["sessions"]')" = 2 ] || fail "the peer did not restart RSI"
# The node answers every datagram it gets (the one cut short too: its IPOC is still read); in time for
# the next cycle as the peer sees it, barring a scheduler hiccup on a loaded machine (at most 5 %).
grep -Eq "rsi: ([0-9]+) datagrams, \1 answered, 0 unanswerable" "$work/arm.out" || fail "the node left datagrams unanswered"
[ "$(json 'r["late"] <= 0.05 * r["sent"]')" = True ] || fail "more than 5 % of the answers came after the next cycle"
# The PTP reached its target before the restart; after it, the correction starts again from 0 where the axes were.
[ "$(json 'max(abs(a - b) for a, b in zip(r["axes_deg"], [15, -80, 97, 0, 40, 0])) < 1e-3')" = True ] || fail "the axes are not at the PTP target"
[ "$(json 'max(abs(a) for a in r["ak_deg"]) < 1e-9')" = True ] || fail "the new session did not start from hold"
# Links lost: the restart, and the peer stopping before the node does.
grep -q "2 sessions, 2 links lost" "$work/arm.out" || fail "the node did not see the restart as a new session"
grep -q "1 malformed" "$work/arm.out" || fail "the malformed datagram was not counted"
json '"round trip (peer): p50 %.0f us, p99 %.0f us, max %.0f us; late %d of %d" % (r["round_trip_us"]["p50"], r["round_trip_us"]["p99"], r["round_trip_us"]["max"], r["late"], r["sent"])'
echo PASS
