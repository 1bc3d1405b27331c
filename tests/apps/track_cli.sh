#!/usr/bin/env bash
# vgrip track on ViSP's own recordings (Debian's visp-images-data): the real cube sequence tracked from
# its .pos with its tracker settings and camera XML, every frame; the real AprilTag photo's 12 tags; and
# malformed inputs, each a clear message, exit 2 and nothing written. Usage: track_cli.sh VGRIP WORKDIR
set -uo pipefail
vgrip=$1
work=$2
data=/usr/share/visp-images-data/ViSP-images
[ -d "$data/mbt/cube" ] || { echo "SKIPPED: ViSP's dataset is not installed (apt-get install visp-images-data): $data"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
m=$data/mbt

"$vgrip" track --images "$m/cube/image%04d.pgm" --camera "$m/cube.xml" --model "$m/cube.cao" --tracker-config "$m/cube.xml" \
  --init-pose "$m/cube.0.pos" --out "$work/cube" 2> "$work/cube.err" || fail "the cube: exit $?"
[ "$(head -1 "$work/cube/poses.csv")" = "frame,status,tx,ty,tz,tux,tuy,tuz" ] || fail "poses.csv header"
[ "$(grep -c ',ok,' "$work/cube/poses.csv")" = 218 ] || fail "not every cube frame tracked"
grep -q '"tracked": 218' "$work/cube/report.json" && grep -q '"lost": 0' "$work/cube/report.json" || fail "the cube's report"
[ -s "$work/cube/overlay.mp4" ] && [ -s "$work/cube/frame0.png" ] && [ -s "$work/cube/frame200.png" ] || fail "the cube's pictures"
# Frame 0's pose is where cube.0.pos started it, within the first track step (ViSP's own run: 0.5 mm).
python3 - "$work/cube/poses.csv" "$m/cube.0.pos" <<'PY' || fail "frame 0 far from cube.0.pos"
import sys
row = open(sys.argv[1]).read().splitlines()[1].split(",")
pos = [float(x) for x in open(sys.argv[2]).read().split()]
d = max(abs(float(a) - b) for a, b in zip(row[2:5], pos[:3]))
print("cube frame 0: %.2f mm from cube.0.pos" % (d * 1e3))
sys.exit(0 if row[1] == "ok" and d < 0.005 else 1)
PY

cat > "$work/apriltag.xml" <<'XML'
<?xml version="1.0"?>
<root><camera><name>Camera</name><image_width>640</image_width><image_height>480</image_height><model>
<type>perspectiveProjWithoutDistortion</type><px>615.1674805</px><py>615.1675415</py><u0>312.1889954</u0><v0>243.4373779</v0>
</model></camera></root>
XML
"$vgrip" track --images "$data/AprilTag/AprilTag.pgm" --camera "$work/apriltag.xml" --tags 36h11 --tag-size 0.053 --out "$work/tags" \
  2> "$work/tags.err" || fail "the AprilTag photo: exit $?"
[ "$(grep -c '^0,' "$work/tags/tags.csv")" = 12 ] || fail "not the photo's 12 tags"
# Tag 8's first corner: ViSP's ground truth (v u) 51.611 245.347.
grep -q '^0,8,245.3[0-9]*,51.6[0-9]*,' "$work/tags/tags.csv" || fail "tag 8's corner in ViSP's convention"

source "$(dirname "$0")/../support/track_refused.sh"
refused missing-model "model $work/none.cao: no such file" --images "$m/cube/image%04d.pgm" --camera "$m/cube.xml" --model "$work/none.cao" --init-pose "$m/cube.0.pos"
refused missing-images "no frame" --images "$work/nothing%04d.pgm" --camera "$m/cube.xml" --model "$m/cube.cao" --init-pose "$m/cube.0.pos"
printf 'V1\n4\n0 0 0\n0.1 0 0\n0.1 0.1 0\n0 0.1 0\n0\n0\n1\n4 0 1 2 9\n0\n0\n' > "$work/bad.cao"
refused bad-face "model $work/bad.cao" --images "$m/cube/image%04d.pgm" --camera "$m/cube.xml" --model "$work/bad.cao" --init-pose "$m/cube.0.pos"
printf '<root><camera><name>c</name></camera></root>\n' > "$work/no-intrinsics.xml"
refused no-intrinsics "has no <px>" --images "$m/cube/image%04d.pgm" --camera "$work/no-intrinsics.xml" --model "$m/cube.cao" --init-pose "$m/cube.0.pos"
mkdir -p "$work/mixed" && cp "$m/cube/image0000.pgm" "$m/cube/image0001.pgm" "$work/mixed/" \
  && cp "$data/AprilTag/benchmark/1920x1080/tag36_11_1920x1080.png" "$work/mixed/image0002.png"
refused wrong-size "frame 2 (.*image0002.png) is 1920x1080, the sequence 640x480" --images "$work/mixed" --camera "$m/cube.xml" --model "$m/cube.cao" --init-pose "$m/cube.0.pos"
echo "1 2 3" > "$work/short.pos"
refused bad-pose "3 numbers" --images "$m/cube/image%04d.pgm" --camera "$m/cube.xml" --model "$m/cube.cao" --init-pose "$work/short.pos"
echo PASS
