#!/usr/bin/env bash
# `vgrip bench lcm --stream-s`: signed stereo pairs at 60 Hz for 3 s between two processes over UDP
# multicast, in a private network namespace. Every pair must come back when the sockets may have the
# README's 4 MB receive buffers (net.core.rmem_max); with the kernel's default they may drop a few
# fragments under load, so then at most 5 % may be lost. Usage: VGRIP_BINARY
set -euo pipefail
source "$(dirname "$0")/../support/netns.sh"
sysctl -qw net.core.rmem_max=4194304 2>/dev/null || true
out=$("$1" bench lcm --lcm-url 'udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304' --stream-s 3 --stream-hz 60 2>&1)
echo "$out"
read -r bytes sent back lost p50 p99 max rate <<< "$(echo "$out" | grep -E '^[0-9]+ +[0-9]+ +[0-9]+ +[0-9]+ ' | head -1)"
[ "${sent:-0}" -eq 180 ] || { echo "FAIL: $sent pairs sent, not 180"; exit 1; }
[ "$((back + lost))" -eq "$sent" ] || { echo "FAIL: back $back + lost $lost is not $sent"; exit 1; }
[ "$bytes" -gt 614400 ] || { echo "FAIL: a pair of $bytes bytes"; exit 1; }
awk -v a="$p50" -v b="$p99" -v c="$max" 'BEGIN { exit !(a > 0 && a <= b && b <= c && c <= 500000) }' || { echo "FAIL: round trips p50 $p50 p99 $p99 max $max us"; exit 1; }
if [ "$(sysctl -n net.core.rmem_max)" -ge 4194304 ]; then
  [ "$lost" -eq 0 ] || { echo "FAIL: $lost pairs lost with 4 MB receive buffers"; exit 1; }
else
  [ "$lost" -le 9 ] || { echo "FAIL: $lost of 180 pairs lost"; exit 1; }
fi
echo PASS
