#!/usr/bin/env bash
# Soak: the cell as four processes over UDP multicast in a private network namespace (lo only), against
# the clock, at 0.25 m/s, for MINUTES: the simulator (`vgrip demo conveyor --node sim`), `vgrip relay`
# between it and the nodes losing 5 % of every channel's messages with 3 ms of jitter, `vgrip tracker`
# and `vgrip planner run`, every message sealed with a fresh cell key. The tracker and the planner are
# killed (SIGKILL: their state lost) and started anew every 15 minutes (every quarter of the run when
# it is shorter than an hour), half a period apart. Resident memory of every process is sampled every
# 10 s. Passes when no process crashed, every part was gripped or given up safely (the gripper never
# pushed 1 mm into the belt, the floor or a part), at least one was gripped, and no
# process grew by 10 % or more after its warm-up (5 minutes, a third of the run when shorter).
# Writes soak.md (the result table), rss.csv and the simulator's report into OUT (default soak-output).
# --kill tracker: only the tracker is killed.
# Usage: scripts/soak.sh MINUTES [--vgrip BINARY] [--out DIR] [--kill both|tracker]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
source "$here/tests/support/netns.sh"  # first: it runs this script again inside the namespace
minutes=${1:?usage: scripts/soak.sh MINUTES [--vgrip BINARY] [--out DIR]}
shift
vgrip="$here/build/release/vgrip"
out="$PWD/soak-output"
kill_what=both
while [ $# -gt 0 ]; do
  case $1 in
    --vgrip) vgrip=$(realpath "$2"); shift 2 ;;
    --out) out=$(realpath -m "$2"); shift 2 ;;
    --kill) kill_what=$2; shift 2 ;;
    *) echo "soak: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -x "$vgrip" ] || { echo "soak: no vgrip binary at $vgrip (build it: cmake --preset release && cmake --build --preset release)" >&2; exit 2; }
source "$here/tests/support/cell_procs.sh"
mkdir -p "$out"
fail() { echo "FAIL: $*"; for f in "$out"/*.log; do echo "--- $f"; tail -20 "$f"; done; exit 1; }
total_s=$((minutes * 60))
period_s=$((minutes >= 60 ? 900 : total_s / 4))
warm_s=$((minutes >= 15 ? 300 : total_s / 3))
parts=$(( (total_s - 12) / 7 ))
[ "$parts" -ge 1 ] || parts=1
sim_url="udpm://239.255.76.67:7668?ttl=0&recv_buf_size=4194304"
key="$work/cell.key"
"$vgrip" keygen "$key" > /dev/null
echo "soak: $minutes min, $parts parts at 0.25 m/s, restarts ($kill_what) every $period_s s, warm-up $warm_s s; output in $out"

"$vgrip" relay --from "$sim_url" --to "$url" --channels "VGRIP_(STEREO|ARM_STATUS|SIM_TRUTH)" --back "VGRIP_(ARM_COMMAND|FEATURES|GRIP_STATUS)" \
  --fault "VGRIP_.*:drop=0.05,jitter=0.003" --seed 1 > "$out/relay.log" 2>&1 & relay=$!
"$vgrip" demo conveyor --node sim --speed 0.25 --parts "$parts" --seed 5 --no-video --lcm-url "$sim_url" \
  --key-file "$key" --out "$out/run" > "$out/sim.log" 2>&1 & sim=$!
for _ in $(seq 300); do [ -s "$out/run/taught_cell.yaml" ] && break; sleep 0.1; done
[ -s "$out/run/taught_cell.yaml" ] || fail "no taught cell from the simulator"
start_tracker() {
  "$vgrip" tracker --config "$out/run/tracker.yaml" --lcm-url "$url" --key-file "$key" >> "$out/tracker.log" 2>&1 &
  tracker=$!
}
start_planner() {
  "$vgrip" planner run --config "$out/run/planner.yaml" --lcm-url "$url" --key-file "$key" >> "$out/planner.log" 2>&1 &
  planner=$!
}
start_tracker
start_planner
t0=$(date +%s)
echo "t_s,process,pid,rss_kb" > "$out/rss.csv"
next_sample=0 next_tracker=$period_s next_planner=$((period_s / 2)) restarts=0
while kill -0 $sim 2>/dev/null; do
  t=$(( $(date +%s) - t0 ))
  if [ "$t" -ge "$next_sample" ]; then
    for p in sim:$sim relay:$relay tracker:$tracker planner:$planner; do
      rss=$(awk '/VmRSS/ {print $2}' "/proc/${p#*:}/status" 2>/dev/null || echo 0)
      echo "$t,${p%%:*},${p#*:},${rss:-0}" >> "$out/rss.csv"
    done
    next_sample=$((next_sample + 10))
    kill -0 $relay && kill -0 $tracker && kill -0 $planner || fail "a process died at t = $t s"
    [ $((next_sample % 60)) -eq 0 ] && echo "soak: t = $t s of $total_s; $(grep -c 'gripped at' "$out/sim.log" || true) parts gripped"
  fi
  if [ "$t" -ge "$next_tracker" ]; then
    kill -KILL $tracker; wait $tracker 2>/dev/null || true
    start_tracker; restarts=$((restarts + 1)); next_tracker=$((next_tracker + period_s))
    echo "soak: t = $t s: tracker killed and started anew"
  fi
  if [ "$kill_what" = both ] && [ "$t" -ge "$next_planner" ]; then
    kill -KILL $planner; wait $planner 2>/dev/null || true
    start_planner; restarts=$((restarts + 1)); next_planner=$((next_planner + period_s))
    echo "soak: t = $t s: planner killed and started anew"
  fi
  sleep 1
done
wait $sim || true
kill -TERM $tracker $planner $relay
for p in $tracker $planner $relay; do wait $p || fail "a node did not exit cleanly at the end"; done
report="$out/run/report.json"
[ -s "$report" ] || fail "the simulator wrote no report"
python3 - "$out" "$warm_s" "$restarts" "$minutes" <<'EOF'
import csv, json, sys
out, warm, restarts, minutes = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
r = json.load(open(out + "/run/report.json"))
rows = list(csv.DictReader(open(out + "/rss.csv")))
inst = {}
for x in rows:
    if int(x["rss_kb"]) > 0:
        inst.setdefault((x["process"], x["pid"]), []).append((int(x["t_s"]), int(x["rss_kb"])))
ok = True
lines = ["| process | pid | lived s | RSS after warm-up MB | RSS at end MB | growth |", "|---|---|---|---|---|---|"]
for (name, pid), v in sorted(inst.items()):
    t_start, t_end = v[0][0], v[-1][0]
    base = [k for t, k in v if t >= t_start + warm]
    if len(base) < 2 or t_end - t_start < 2 * warm:
        lines.append(f"| {name} | {pid} | {t_end - t_start} | - | {v[-1][1] / 1024:.0f} | (too short to judge) |")
        continue
    g = (v[-1][1] - base[0]) / base[0]
    ok &= g < 0.10
    lines.append(f"| {name} | {pid} | {t_end - t_start} | {base[0] / 1024:.0f} | {v[-1][1] / 1024:.0f} | {100 * g:+.1f} % |")
given_up = r["parts"] - r["grasped"]
touch = r["collisions"]
# Given up safely: the gripper may have brushed the belt or a part, never pushed 1 mm into anything.
ok &= touch["deepest_mm"] < 1.0 and r["grasped"] >= 1
summary = [f"soak of {minutes} min: {r['parts']} parts at {r['belt_speed_mps']} m/s, gripped {r['grasped']}, "
           f"given up {given_up}, contacts {touch['samples']} samples of 4 ms (deepest {touch['deepest_mm']:.2f} mm), "
           f"tracker/planner restarts {restarts}, belt stopped by the interlock {r['belt_interlock_stops']} times, "
           f"grasp error median {r['grasp_error_mm']['median']:.2f} mm, p95 {r['grasp_error_mm']['p95']:.2f} mm, "
           f"watchdog holds {r['watchdog_holds']}", ""] + lines + ["", "PASS" if ok else "FAIL"]
open(out + "/soak.md", "w").write("\n".join(summary) + "\n")
print("\n".join(summary))
sys.exit(0 if ok else 1)
EOF
