#!/usr/bin/env bash
# vgrip camera in a cell, as processes over UDP multicast in a private network namespace: a rendered
# stereo recording with its truth (render_sequence) played at 30 Hz through `vgrip camera` into
# `vgrip tracker`, an arm held still on the bus (camera_peer, which also records what both publish).
# Every pair published in order, paired within the skew, given the arm's pose; the tracker's poses against
# the truth; at the recording's end the node says so in its health and the tracker publishes STATUS_LOST.
# Then the same with camera 2's file 20 unreadable: the source fails there, said in health, no pair after.
# Usage: camera_cell.sh VGRIP RENDER_SEQUENCE CAMERA_PEER
set -euo pipefail
vgrip=$1
render=$2
peer=$3
source "$(dirname "$0")/../support/netns.sh"
source "$(dirname "$0")/../support/cell_procs.sh"
"$render" "$work/seq" --frames 60 > /dev/null 2>&1 || fail "render_sequence"
s=$work/seq
"$vgrip" keygen "$work/cell.key" > /dev/null

# run NAME SOURCE2: tracker and peer up, the camera node through the recording, then both down.
run() {
  local name=$1 source2=$2
  "$vgrip" tracker --camera1 "$s/camera1.yaml" --camera2 "$s/camera2.yaml" --hand-eye "$s/hand_eye.yaml" --lcm-url "$url" \
    --key-file "$work/cell.key" > "$work/$name-tracker.log" 2>&1 &
  local tracker=$!
  for _ in $(seq 100); do grep -q "tracker running" "$work/$name-tracker.log" && break; sleep 0.1; done
  "$peer" --url "$url" --key-file "$work/cell.key" --seconds 5 --features-out "$work/$name-features.csv" > "$work/$name-peer.log" 2>&1 &
  local p=$!
  sleep 0.5
  "$vgrip" camera --source1 "$s/c1/image%04d.png" --source2 "$source2" --fps 30 --lcm-url "$url" --key-file "$work/cell.key" \
    --exit-at-end > "$work/$name-camera.log" 2>&1 || fail "$name: the camera node did not exit cleanly"
  wait $p || fail "$name: camera_peer"
  kill -TERM $tracker
  wait $tracker || fail "$name: the tracker did not exit cleanly"
  cat "$work/$name-peer.log"
}

run whole "$s/c2/image%04d.png"
grep -q "60 stereo pairs (last seq 59, worst skew [0-9]\{1,4\} us)" "$work/whole-peer.log" || fail "not the 60 pairs in order within 5 ms"
grep -q "source_ended=2" "$work/whole-peer.log" || fail "the recordings' end not in the camera's health"
grep -q "the last status 1$" "$work/whole-peer.log" || fail "no STATUS_LOST from the tracker after the last pair"
grep -q "camera 1 (.*) ended after 60 frames" "$work/whole-camera.log" || fail "the end not in the camera's log"
python3 - "$work/whole-features.csv" "$s/truth.csv" <<'PY' || fail "the tracker's poses against the truth"
import math, sys
truth = {int(r[0]): [float(v) for v in r[2:]] for r in (l.split(",") for l in open(sys.argv[2]).read().splitlines()[1:])}
err = []
for l in open(sys.argv[1]).read().splitlines()[1:]:
    r = l.split(",")
    if r[1] == "0": err.append(math.dist([float(v) for v in r[2:5]], truth[int(r[0])][:3]) * 1e3)
err.sort()
print("tracker through vgrip camera: %d of 60 pairs with a pose, median %.2f mm, worst %.2f mm from the truth" % (len(err), err[len(err) // 2], err[-1]))
sys.exit(0 if len(err) >= 57 and err[len(err) // 2] < 1.0 and err[-1] < 5.0 else 1)
PY

mkdir -p "$work/broken"
cp "$s"/c2/image00[0-3]*.png "$work/broken/"
echo "not a png" > "$work/broken/image0020.png"
run broken "$work/broken/image%04d.png"
grep -q "20 stereo pairs (last seq 19" "$work/broken-peer.log" || fail "not the 20 pairs before the unreadable file"
grep -q "source_failed=1" "$work/broken-peer.log" || fail "the failure not in the camera's health"
grep -q "camera 2 (.*) failed: .*image0020.png" "$work/broken-camera.log" || fail "the failure not in the camera's log"
grep -q "the last status 1$" "$work/broken-peer.log" || fail "no STATUS_LOST from the tracker after the failure"
echo PASS
