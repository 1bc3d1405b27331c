#!/usr/bin/env bash
# LCM latency and throughput, memq and UDP multicast. The multicast run happens inside a private
# network namespace whose only interface is lo, so nothing leaves the machine. Needs root (unshare).
# Then a minute of 60 Hz stereo pairs between two processes with the README's 4 MB receive buffers.
# Usage: scripts/bench-lcm.sh [VGRIP_BINARY] [COUNT] [STREAM_SECONDS]
set -euo pipefail
vgrip=${1:-build/release/vgrip}
count=${2:-2000}
stream_s=${3:-60}
"$vgrip" bench lcm --lcm-url memq:// --count "$count"
unshare --net bash -c "ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo && \
  sysctl -qw net.core.rmem_max=16777216 net.core.rmem_default=16777216 2>/dev/null; \
  '$vgrip' bench lcm --lcm-url 'udpm://239.255.76.67:7667?ttl=0&recv_buf_size=16777216' --count $count && \
  '$vgrip' bench lcm --lcm-url 'udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304' --stream-s $stream_s --stream-hz 60"
