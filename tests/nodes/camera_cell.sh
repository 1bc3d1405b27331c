#!/usr/bin/env bash
# vgrip camera in a cell, as processes over UDP multicast in a private network namespace, on a recorded
# run: a two-part conveyor demo is recorded, 100 stereo pairs around the first tracked part written as image files
# with the part's truth in camera 1 (log_frames), and played at 30 Hz through `vgrip camera` into
# `vgrip tracker`, while camera_peer plays the run's arm statuses re-stamped onto the cell's clock and
# records what both nodes publish. Every pair published in order, paired within the skew, given the flange
# pose the recorded arm had at its exposure; the tracker's poses against the truth; at the recording's end
# the node says so in its health and the tracker publishes STATUS_LOST. Then the same with camera 2's file
# 20 unreadable: the source fails there, said in health, no pair after.
# Usage: camera_cell.sh VGRIP LOG_FRAMES CAMERA_PEER
set -euo pipefail
vgrip=$1
frames=$2
peer=$3
source "$(dirname "$0")/../support/netns.sh"
source "$(dirname "$0")/../support/cell_procs.sh"
"$vgrip" keygen "$work/cell.key" > /dev/null
"$vgrip" demo conveyor --parts 2 --speed 0.25 --seed 3 --no-video --out "$work/out" --record "$work/run.lcm" \
  --key-file "$work/cell.key" > "$work/demo.log" 2>&1 || fail "the recorded run"
s=$work/seq
"$frames" --log "$work/run.lcm" --key-file "$work/cell.key" --hand-eye "$work/out/hand_eye.yaml" --out "$s" --margin 5 --max-frames 100 > "$work/frames.log" 2>&1 \
  || fail "log_frames"
cat "$work/frames.log"
n=$(($(wc -l < "$s/pairs.csv") - 1))
# The arm played from 0.2 s before the first pair: the camera node, started about 0.4 s after the peer,
# exposes its frames 0.2 s and more into the recorded arm's time, which goes on with the second part.
from=$(($(sed -n 2p "$s/pairs.csv" | cut -d, -f3) - 200000))
seconds=$((n / 30 + 2))

# run NAME SOURCE2 PAIRS: tracker and peer up, the camera node through the recording, then both down.
run() {
  local name=$1 source2=$2
  "$vgrip" tracker --config "$work/out/tracker.yaml" --lcm-url "$url" --key-file "$work/cell.key" > "$work/$name-tracker.log" 2>&1 &
  local tracker=$!
  for _ in $(seq 100); do grep -q "tracker running" "$work/$name-tracker.log" && break; sleep 0.1; done
  "$peer" --url "$url" --key-file "$work/cell.key" --seconds "$seconds" --arm-log "$work/run.lcm" --arm-from-us "$from" \
    --features-out "$work/$name-features.csv" > "$work/$name-peer.log" 2>&1 &
  local p=$!
  sleep 0.3
  "$vgrip" camera --source1 "$s/c1/image%04d.png" --source2 "$source2" --fps 30 --lcm-url "$url" --key-file "$work/cell.key" \
    --exit-at-end > "$work/$name-camera.log" 2>&1 || fail "$name: the camera node did not exit cleanly"
  wait $p || fail "$name: camera_peer"
  kill -TERM $tracker
  wait $tracker || fail "$name: the tracker did not exit cleanly"
  cat "$work/$name-peer.log"
}

run whole "$s/c2/image%04d.png"
grep -q "$n stereo pairs (last seq $((n - 1)), worst skew [0-9]\{1,4\} us)" "$work/whole-peer.log" || fail "not the $n pairs in order within 5 ms"
grep -q "camera health: source_ended=2$" "$work/whole-peer.log" || fail "not the recordings' end alone in the camera's health"
grep -q "the last status 1$" "$work/whole-peer.log" || fail "no STATUS_LOST from the tracker after the last pair"
grep -q "camera 1 (.*) ended after $n frames" "$work/whole-camera.log" || fail "the end not in the camera's log"
python3 - "$work/whole-peer.log" "$n" <<'PY' || fail "the pairs' X_RF against the recorded arm"
import re, sys
m = re.search(r"worst ([0-9.]+) mm / ([0-9.]+) deg over (\d+) pairs \((\d+) outside the recording\); the flange moved ([0-9.]+) mm", open(sys.argv[1]).read())
dp, dr, checked, outside, moved = float(m[1]), float(m[2]), int(m[3]), int(m[4]), float(m[5])
sys.exit(0 if checked == int(sys.argv[2]) and outside == 0 and dp < 0.01 and dr < 0.01 and moved > 50 else 1)
PY
python3 - "$work/whole-features.csv" "$s/truth.csv" <<'PY' || fail "the tracker's poses against the truth"
import math, sys
truth = {int(r[0]): (r[1] == "1", [float(v) for v in r[2:]]) for r in (l.split(",") for l in open(sys.argv[2]).read().splitlines()[1:])}
err = []
for l in open(sys.argv[1]).read().splitlines()[1:]:
    r = l.split(",")
    if r[1] == "0": err.append(math.dist([float(v) for v in r[2:5]], truth[int(r[0])][1][:3]) * 1e3)
err.sort()
seen = sum(1 for v, _ in truth.values() if v)
print("tracker through vgrip camera: %d pairs with a pose (%d in the recording), median %.2f mm, worst %.2f mm from the truth" % (len(err), seen, err[len(err) // 2], err[-1]))
sys.exit(0 if len(err) >= seen - 3 and err[len(err) // 2] < 1.0 and err[-1] < 5.0 else 1)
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
