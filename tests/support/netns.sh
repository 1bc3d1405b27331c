# Sourced by the multi-process tests: re-runs the calling script inside a private network namespace
# whose only interface is lo, with a route for the multicast group (nothing can leave the machine).
if [ -z "${VGRIP_IN_NETNS:-}" ]; then
  exec unshare --net env VGRIP_IN_NETNS=1 bash "$0" "$@"
fi
ip link set lo up multicast on
ip route add 224.0.0.0/4 dev lo
