#!/usr/bin/env bash
# vgrip view in a real browser (Debian's chromium, headless, WebGL through SwiftShader), on a recorded demo:
# the page at a time where the arm holds a part is screenshot and checked by view_probe (not blank; the upper
# arm, the forearm and the held part where the overview preset projects them, in their colours); the scene
# frames per second counted while the log plays; the server killed and started again on its port, and the
# page, still open, reconnects by itself. The first viewer draws the cell from the planner's cell_t alone (no
# --cell), the second from the cell's files as well. Then a live one-process demo with --view: its frames
# and its cell_t. Exit 77 (ctest: skipped, never passed) where chromium is missing.
# Usage: view_browser.sh VGRIP VIEW_PROBE
set -euo pipefail
vgrip=$1
probe=$2
browser=$(command -v chromium || true)
if [ -z "$browser" ]; then
  echo "SKIP: chromium is not installed (scripts/install-deps.sh installs it): vgrip view was not tested in a browser"
  exit 77
fi
work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$work"/*.txt; do echo "== $f"; tail -25 "$f"; done
  exit 1
}
chrome=("$browser" --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader --hide-scrollbars
  --user-data-dir="$work/profile" --window-size=1280,720)

"$vgrip" keygen "$work/cell.key" > /dev/null
"$vgrip" demo conveyor --parts 1 --speed 0.25 --seed 3 --no-video --out "$work/out" --record "$work/run.lcm" \
  --key-file "$work/cell.key" > "$work/demo.txt" 2>&1 || fail "the recorded run"

# start_view LOGNAME PORT [FLAGS...]: the viewer on the log, in the background; waits until it serves.
start_view() {
  local name=$1 port=$2
  shift 2
  "$vgrip" view --log "$work/run.lcm" --key-file "$work/cell.key" --bind "127.0.0.1:$port" "$@" \
    > "$work/$name.txt" 2>&1 &
  view_pid=$!
  pids+=("$view_pid")
  for _ in $(seq 100); do
    grep -q "view: open http" "$work/$name.txt" && return 0
    kill -0 "$view_pid" 2> /dev/null || fail "$name did not start"
    sleep 0.1
  done
  fail "$name does not serve"
}
http_get() {  # http_get PORT PATH
  exec 3<> "/dev/tcp/127.0.0.1/$1"
  printf 'GET %s HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n' "$2" >&3
  cat <&3
  exec 3<&-
}

# The first viewer knows the cell only from the planner's cell_t in the log; the second reads its files too.
start_view view1 0 --paused
port=$(sed -n 's|.*open http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$work/view1.txt")
[ -n "$port" ] || fail "no port in the viewer's output"
info=$(http_get "$port" /info.json)
hold=$(echo "$info" | grep -o '"holding":\[\[[0-9.]*,[0-9.]*' | sed 's/.*\[\[//')
[ -n "$hold" ] || fail "the log has no time where the arm holds a part: $info"
t=$(awk -F, '{printf "%.3f", ($1 + $2) / 2}' <<< "$hold")
echo "the arm holds a part from ${hold/,/ s to } s: the screenshot at $t s"

timeout 60 "${chrome[@]}" --virtual-time-budget=8000 --screenshot="$work/shot.png" \
  "http://127.0.0.1:$port/?t=$t&view=overview" > "$work/chromium-shot.txt" 2>&1 || fail "chromium's screenshot"
"$probe" --port "$port" --bus-cell --seek "$t" --shot "$work/shot.png" --width 940 --height 676 --report "$work/out/report.json" \
  | tee "$work/probe-shot.txt"
[ "${PIPESTATUS[0]}" -eq 0 ] || fail "the screenshot's checks"
# Half a second before the closing the planner follows the part blind (GRIP): its predicted path is drawn.
tp=$(awk -F, '{printf "%.3f", $1 - 0.5}' <<< "$hold")
timeout 60 "${chrome[@]}" --virtual-time-budget=8000 --screenshot="$work/shot-path.png" \
  "http://127.0.0.1:$port/?t=$tp&view=overview" > "$work/chromium-path.txt" 2>&1 || fail "chromium's screenshot of the path"
"$probe" --port "$port" --seek "$tp" --shot "$work/shot-path.png" --expect path | tee "$work/probe-path.txt"
[ "${PIPESTATUS[0]}" -eq 0 ] || fail "the predicted path's checks"
"$probe" --port "$port" --frames 3 | tee "$work/probe-frames.txt"
[ "${PIPESTATUS[0]}" -eq 0 ] || fail "the frame rate"

# A page left open (headless chromium with the page loaded), the server killed and started again.
"${chrome[@]}" --remote-debugging-port=0 "http://127.0.0.1:$port/" > "$work/chromium-page.txt" 2>&1 &
pids+=("$!")
sleep 4
kill -TERM "$view_pid"
wait "$view_pid" || fail "the first viewer's exit"
grep -q "view: stopped" "$work/view1.txt" || fail "the first viewer did not stop cleanly"
sleep 1.5
start_view view2 "$port" --seconds 6 --cell "$work/out"
clk=$(getconf CLK_TCK)
sleep 1
c0=$(awk '{print $14 + $15}' "/proc/$view_pid/stat")
sleep 4
c1=$(awk '{print $14 + $15}' "/proc/$view_pid/stat")
wait "$view_pid" || fail "the second viewer's exit"
cpu=$(awk -v a="$c0" -v b="$c1" -v k="$clk" 'BEGIN {printf "%.1f", 100 * (b - a) / k / 4}')
echo "the restarted viewer used $cpu % of one core while it sent 30 frames/s to the page"
accepted=$(sed -n 's/.*pages accepted \([0-9]*\).*/\1/p' "$work/view2.txt")
echo "the restarted viewer: $(grep 'view: stopped' "$work/view2.txt")"
[ "${accepted:-0}" -ge 1 ] || fail "the open page did not reconnect to the restarted server"
grep -q "refused 0 kinds" "$work/view2.txt" || fail "the viewer refused messages of the cell's own log"

# The live demo served as it runs (vgrip demo conveyor --view): frames at 30 Hz with the simulated time
# going on, and the cell from the planner's cell_t.
"$vgrip" demo conveyor --parts 1 --speed 0.25 --seed 3 --no-video --out "$work/live" --view 0 > "$work/live.txt" 2>&1 &
demo_pid=$!
pids+=("$demo_pid")
for _ in $(seq 300); do
  grep -q "demo: view at http" "$work/live.txt" && break
  kill -0 "$demo_pid" 2> /dev/null || fail "the live demo did not start"
  sleep 0.1
done
live_port=$(sed -n 's|.*view at http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$work/live.txt")
[ -n "$live_port" ] || fail "the live demo serves no view"
sleep 1
"$probe" --port "$live_port" --bus-cell --frames 2 --min-fps 25 | tee "$work/probe-live.txt"
[ "${PIPESTATUS[0]}" -eq 0 ] || fail "the live demo's frames"
wait "$demo_pid" || fail "the live demo did not grip its part"
grep -q "gripped 1 of 1" "$work/live.txt" || fail "the live demo's report"
echo "PASS: screenshot checked, frames counted, the page reconnected, the live demo served"
