#!/usr/bin/env bash
# `vgrip bench rsi` briefly: four rows (idle and loaded, bare answerer and the node), each with the
# datagrams of half a second at 4 ms and few late, and the driver's per-mode times. Usage: VGRIP_BINARY
set -euo pipefail
out=$("$1" bench rsi --seconds 0.5 --spinners 1)
echo "$out"
for row in "idle +bare answerer" "idle +vgrip arm rsi \(RsiNode\)" "all cores busy +bare answerer" "all cores busy +vgrip arm rsi \(RsiNode\)"; do
  line=$(echo "$out" | grep -E "^$row ") || { echo "FAIL: no row '$row'"; exit 1; }
  read -r sent late <<< "$(echo "$line" | sed -E "s/^$row +//" | awk '{print $1, $2}')"
  [ "$sent" -ge 100 ] && [ "$late" -le $((sent / 2)) ] || { echo "FAIL: '$row': $sent datagrams, $late late"; exit 1; }
done
echo "$out" | grep -Eq "driver alone, per datagram .*hold [0-9.]+ us, PTP [0-9.]+ us, TRACK [0-9.]+ us" || { echo "FAIL: no driver times"; exit 1; }
echo PASS
