"""Checks a `vgrip sim --truth-out` CSV: RATE rows a second per body, and part0 riding the belt at the
speed given (m/s, along the demo belt's +y) over its last 0.5 s. Prints PASS or what is wrong.
Usage: check_truth.py FILE SPEED RATE"""
import csv
import sys

rows = list(csv.DictReader(open(sys.argv[1])))
want = float(sys.argv[2])
rate = float(sys.argv[3])
flange = [r for r in rows if r["body"] == "flange"]
part = [r for r in rows if r["body"] == "part0"]
t_end = float(flange[-1]["t_s"])
problems = []
if abs(len(flange) - rate * t_end) > 2:
    problems.append("%d flange rows over %.3f s, not %g a second" % (len(flange), t_end, rate))
if len(part) != len(flange):
    problems.append("%d part rows for %d flange rows" % (len(part), len(flange)))
late = [r for r in part if float(r["t_s"]) >= t_end - 0.5]
v = (float(late[-1]["y_m"]) - float(late[0]["y_m"])) / (float(late[-1]["t_s"]) - float(late[0]["t_s"]))
if abs(v - want) > 0.01 * want:
    problems.append("part0 moves at %.4f m/s, not %.3f" % (v, want))
print("FAIL: " + "; ".join(problems) if problems else "PASS (part0 at %.4f m/s, %d rows)" % (v, len(rows)))
