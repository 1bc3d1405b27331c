#!/usr/bin/env bash
# vgrip track on a sequence with ground truth (render_sequence: the cell's part moving in front of the
# chapter's stereo pair, 150 frames, no part in frames 90-95): stereo from the part's tags, mono from a
# .pos, a lost track re-started from the tags and not without them, malformed rigs and pairs refused.
# Errors against the truth within stated bounds. Usage: track_truth.sh VGRIP RENDER_SEQUENCE WORKDIR
set -uo pipefail
vgrip=$1
render=$2
work=$3
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
"$render" "$work/seq" --frames 150 --gap-from 90 --gap-to 96 > /dev/null 2>&1 || fail "render_sequence"
s=$work/seq
c1=(--images "$s/c1/image%04d.png" --camera "$s/camera1.yaml" --model "$s/part.cao")
c2=(--images2 "$s/c2/image%04d.png" --camera2 "$s/camera2.yaml" --hand-eye "$s/hand_eye.yaml")

# check.py POSES MAX_MEDIAN_MM MAX_P95_MM MAX_MM MAX_MEDIAN_DEG MAX_P95_DEG MAX_DEG: every frame with the part
# tracked, every frame without it lost, the errors within the bounds.
cat > "$work/check.py" <<'PY'
import math, sys
def rot(tu):
    th = math.sqrt(sum(x * x for x in tu))
    if th < 1e-12: return [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    x, y, z = (v / th for v in tu); c, s = math.cos(th), math.sin(th); v = 1 - c
    return [[c + x*x*v, x*y*v - z*s, x*z*v + y*s], [y*x*v + z*s, c + y*y*v, y*z*v - x*s], [z*x*v - y*s, z*y*v + x*s, c + z*z*v]]
def angle(a, b):
    tr = sum(a[i][j] * b[i][j] for i in range(3) for j in range(3))
    return math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))
poses, truth = sys.argv[1], sys.argv[2]
bounds = [float(x) for x in sys.argv[3:9]]
t = {int(r[0]): (r[1] == "1", [float(v) for v in r[2:]]) for r in (l.split(",") for l in open(truth).read().splitlines()[1:])}
et, er, bad = [], [], []
for l in open(poses).read().splitlines()[1:]:
    r = l.split(","); n = int(r[0]); visible, p_true = t[n]
    if (r[1] == "ok") != visible: bad.append(n); continue
    if r[1] != "ok": continue
    p = [float(v) for v in r[2:]]
    et.append(math.dist(p[:3], p_true[:3]) * 1e3); er.append(angle(rot(p[3:]), rot(p_true[3:])))
q = lambda v, f: sorted(v)[min(len(v) - 1, int(f * len(v)))]
got = [q(et, .5), q(et, .95), max(et), q(er, .5), q(er, .95), max(er)]
print("%s: %d frames right; error median %.2f, p95 %.2f, worst %.2f mm; %.3f, %.3f, %.3f deg" % (poses, len(et), *got))
if bad: print("frames tracked without the part or lost with it:", bad)
sys.exit(0 if not bad and len(et) == 144 and all(g <= b for g, b in zip(got, bounds)) else 1)
PY
chk() { python3 "$work/check.py" "$1" "$s/truth.csv" "${@:2}" || fail "$1 against the truth"; }

# Stereo, started from the tags: measured 0.36 / 1.86 / 2.81 mm, 0.30 / 1.12 / 3.35 deg.
"$vgrip" track "${c1[@]}" "${c2[@]}" --part-tags "$s/part_tags.yaml" --init-tags --out "$work/stereo" 2> "$work/stereo.err"
rc=$?
[ $rc -eq 3 ] || fail "stereo: exit $rc, not 3 (frames lost)"
chk "$work/stereo/poses.csv" 1 3 5 0.6 2 5
grep -q '"reinits": [1-9]' "$work/stereo/report.json" || fail "stereo: no re-initialisation after the gap"
# The same with KLT: measured 0.32 / 1.43 / 2.18 mm, 0.22 / 0.84 / 2.37 deg.
"$vgrip" track "${c1[@]}" "${c2[@]}" --part-tags "$s/part_tags.yaml" --init-pose "$s/init.pos" --model-klt --out "$work/stereo-klt" 2> /dev/null
chk "$work/stereo-klt/poses.csv" 1 3 5 0.6 2 5
# Mono from the .pos, the tags checking and re-starting it: measured 1.25 / 7.7 / 14.7 mm, 0.45 / 3.2 / 6.5 deg
# (one camera's depth, with a 16 mm lens at 0.7 m).
"$vgrip" track "${c1[@]}" --part-tags "$s/part_tags.yaml" --init-pose "$s/init.pos" --out "$work/mono" 2> /dev/null
chk "$work/mono/poses.csv" 3 15 25 1 6 12
# Without tags the track lost in the gap stays lost: no pose invented after it.
"$vgrip" track "${c1[@]}" --init-pose "$s/init.pos" --out "$work/no-tags" 2> "$work/no-tags.err"
rc=$?
[ $rc -eq 3 ] || fail "no tags: exit $rc, not 3"
[ "$(awk -F, 'NR > 1 && $1 >= 90 && $2 == "ok"' "$work/no-tags/poses.csv" | wc -l)" = 0 ] || fail "no tags: a pose after the gap"
grep -q '"reinits": 0' "$work/no-tags/report.json" || fail "no tags: re-initialised"

source "$(dirname "$0")/../support/track_refused.sh"
refused no-camera2 "--images2 and --camera2 go together" "${c1[@]}" --images2 "$s/c2/image%04d.png" --init-pose "$s/init.pos"
refused no-rig "--images2 needs the rig" "${c1[@]}" --images2 "$s/c2/image%04d.png" --camera2 "$s/camera2.yaml" --init-pose "$s/init.pos"
refused init-tags-alone "--init-tags needs --part-tags" "${c1[@]}" --init-tags
mkdir -p "$work/c2-short" && cp "$s"/c2/image00[0-4]*.png "$work/c2-short/"
refused unpaired "camera 2's sequence ends before frame 50" "${c1[@]}" --images2 "$work/c2-short/image%04d.png" --camera2 "$s/camera2.yaml" \
  --hand-eye "$s/hand_eye.yaml" --init-pose "$s/init.pos"
sed '0,/corners: \[\[0.05/s//corners: [[0.07/' "$s/part_tags.yaml" > "$work/bent_tags.yaml"
refused not-square "tag entry 1: tag 0: its sides differ" "${c1[@]}" --part-tags "$work/bent_tags.yaml" --init-tags
echo PASS
