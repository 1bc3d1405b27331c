#!/usr/bin/env bash
# Three real processes over LCM's default UDP multicast, inside a private network namespace whose only
# interface is lo (no packet can leave the machine): delivery, order, hostile packets, and a relay
# killed and restarted while the others keep running. Usage: multiprocess_udpm.sh PEER_BINARY
set -euo pipefail
peer=$1
source "$(dirname "$0")/../support/netns.sh"
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
key="$work/cell.key"
head -c 32 /dev/urandom > "$key"
chmod 600 "$key"
P=("$peer" --key-file "$key")
fail() { echo "FAIL: $*"; for f in "$work"/*.log; do echo "--- $f"; cat "$f"; done; exit 1; }
ready() {  # waits until the relay writing $1 has subscribed (slow starts under the sanitizers)
  for _ in $(seq 100); do grep -q "relay ready" "$1" && return 0; sleep 0.05; done
  fail "relay did not start"
}

echo "== 1: source -> relay -> sink, 300 sealed messages at 200 Hz, a hostile unsigned packet after every 50"
"${P[@]}" --role sink --count 300 --timeout 5 > "$work/sink1.log" 2>&1 & sink=$!
"${P[@]}" --role relay > "$work/relay1.log" 2>&1 & relay=$!
ready "$work/relay1.log"
sleep 0.2
"${P[@]}" --role source --count 300 --rate 200 --junk-every 50 > "$work/source1.log" 2>&1
wait $sink || fail "sink reported disorder or nothing"
kill -TERM $relay; wait $relay || fail "relay did not exit cleanly"
line=$(grep '^sink received' "$work/sink1.log")
echo "$line"
read -r _ _ received _ last _ gaps _ ordered _ relay_rej _ <<<"$line"
# The first message of each stream waits for the next to follow it (runtime/order.hpp): the relay takes
# 299, the sink 298 of them.
[ "$received" -eq 298 ] || fail "expected 298 delivered, got $received"
[ "$last" -eq 299 ] && [ "$gaps" -eq 0 ] && [ "$ordered" -eq 1 ] || fail "order or gaps"
[ "$relay_rej" -ge 6 ] || fail "relay should have counted 6 hostile packets, its health says $relay_rej"
grep -q "relay accepted 299 rejected 6" "$work/relay1.log" || fail "relay counts"

echo "== 2: the relay is killed and restarted mid-stream; source and sink keep running"
"${P[@]}" --role sink --count 800 --timeout 5 > "$work/sink2.log" 2>&1 & sink=$!
"${P[@]}" --role relay > "$work/relay2.log" 2>&1 & relay=$!
ready "$work/relay2.log"
sleep 0.2
# 4 s of traffic: the relay is down from 0.6 s until its restart has subscribed (about 0.5 s, longer
# under the sanitizers on a busy machine), and most of the stream comes after.
"${P[@]}" --role source --count 800 --rate 200 > "$work/source2.log" 2>&1 & source=$!
sleep 0.6
kill -KILL $relay; wait $relay 2>/dev/null || true
sleep 0.3
kill -0 $source && kill -0 $sink || fail "source or sink died with the relay"
"${P[@]}" --role relay > "$work/relay3.log" 2>&1 & relay=$!
wait $source || fail "source failed"
wait $sink || fail "sink failed"
kill -TERM $relay; wait $relay || true
line=$(grep '^sink received' "$work/sink2.log")
echo "$line"
read -r _ _ received _ last _ gaps _ ordered _ <<<"$line"
[ "$last" -eq 799 ] || fail "sink did not resynchronise to the end of the stream (last $last)"
[ "$ordered" -eq 1 ] || fail "disorder after restart"
[ "$gaps" -ge 1 ] && [ "$received" -lt 800 ] || fail "expected a gap while the relay was down"
[ "$received" -ge 500 ] || fail "too little delivered around the restart: $received"
echo "PASS"
