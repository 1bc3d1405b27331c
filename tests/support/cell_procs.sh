# Sourced by the multi-process cell tests, after netns.sh: room in the receiving sockets for 600 kB
# stereo pairs (the kernel default, 208 kB, drops fragments when the simulator outruns real time), a
# scratch folder removed on exit with every background process, fail() that shows the processes' logs,
# and the LCM URL of the cell.
sysctl -qw net.core.rmem_max=4194304 2>/dev/null || true
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; for f in "$work"/*.log; do echo "--- $f"; tail -40 "$f"; done; exit 1; }
url="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
