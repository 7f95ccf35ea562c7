#!/usr/bin/env bash
# End-to-end checks of the turboadmm CLI: exit codes, JSON contents, files it writes,
# and clear errors for bad input.
set -uo pipefail
cli=$1 work=$2
rm -rf "$work" && mkdir -p "$work"
py=${PYTHON:-python3}
fail() { echo "FAIL: $*"; exit 1; }

"$cli" solve --agents 3 --seed 2 --json "$work/r.json" --export-qp "$work/q.qps" >"$work/out.txt" || fail "solve exit $?"
grep -q "status: *solved" "$work/out.txt" || fail "summary lacks status"
grep -q "collision-free" "$work/out.txt" || fail "summary lacks collision-free"
"$py" - "$work/r.json" <<'PY' || fail "JSON content"
import json, sys, math
r = json.load(open(sys.argv[1]))
assert r["status"] == "solved", r["status"]
assert r["num_agents"] == 3 and r["sqp_iterations"] >= 2
assert r["min_separation"]["distance"] >= r["d_safe"] - 1e-6
assert len(r["trajectories"]) == 3 and len(r["trajectories"][0]["states"]) == r["horizon"] + 1
# The trajectories in the file reproduce the reported min separation.
xs = [a["states"] for a in r["trajectories"]]
d = min(math.dist(xs[i][t][:2], xs[j][t][:2]) for i in range(3) for j in range(i + 1, 3) for t in range(len(xs[0])))
assert abs(d - r["min_separation"]["distance"]) < 1e-12, (d, r["min_separation"])
for key in ("solve_time_s", "objective", "mean_terminal_error", "history"):
    assert key in r, key
PY
grep -q "^QUADOBJ" "$work/q.qps" && grep -q "^ENDATA" "$work/q.qps" || fail "QPS file incomplete"

"$cli" solve --agents 2 --history >"$work/hist.txt" || fail "history exit"
grep -q "rel.change" "$work/hist.txt" && grep -q "^   2 " "$work/hist.txt" || fail "history table missing"

# A scenario file written by the CLI solves to the same objective as the built-in scenario.
"$cli" scenario --agents 3 --seed 2 --out "$work/s.json" || fail "scenario exit"
"$cli" solve --scenario "$work/s.json" --json "$work/r2.json" -q --no-trajectories || fail "solve scenario"
"$py" -c "import json,sys; a=json.load(open('$work/r.json')); b=json.load(open('$work/r2.json')); assert a['objective']==b['objective'] and 'trajectories' not in b" || fail "scenario file differs"

# Bad input: exit 2 and a message naming the file, line and field.
printf '{\n "format": "turboadmm-scenario",\n "version": 1,\n "horizon": "twenty"\n}\n' >"$work/bad.json"
"$cli" solve --scenario "$work/bad.json" 2>"$work/err.txt"; code=$?
[ $code -eq 2 ] || fail "bad scenario exit $code"
grep -q "bad.json:4 (horizon)" "$work/err.txt" || fail "error lacks location: $(cat "$work/err.txt")"
"$cli" solve --scenario "$work/missing.json" 2>"$work/err.txt"; [ $? -eq 2 ] || fail "missing file"
"$cli" solve --solver nope 2>/dev/null; [ $? -ne 0 ] || fail "unknown solver accepted"
# Not a regular file: refused before reading (reading /dev/zero never ended), exit 2 at once.
timeout 10 "$cli" solve --scenario /dev/zero 2>"$work/err.txt"; code=$?
[ $code -eq 2 ] || fail "/dev/zero exit $code"
grep -q "/dev/zero: not a regular file" "$work/err.txt" || fail "/dev/zero message: $(cat "$work/err.txt")"
# A number overflowing double during parsing: exit 2 naming line and field (was an abort).
printf '{\n "format": "turboadmm-scenario",\n "version": 1,\n "horizon": 1e400\n}\n' >"$work/overflow.json"
"$cli" solve --scenario "$work/overflow.json" 2>"$work/err.txt"; code=$?
[ $code -eq 2 ] || fail "overflow exit $code"
grep -q "overflow.json:4 (horizon): number overflow" "$work/err.txt" || fail "overflow message: $(cat "$work/err.txt")"
# Ill-conditioned data: a warning on stderr, the solve goes on.
"$py" - "$work/s.json" "$work/rank.json" <<'PY' || fail "rank-deficient scenario"
import json, sys
s = json.load(open(sys.argv[1]))
for a in s["agents"]:
    a["C"][1] = a["C"][0]
    a["x0"][1] = a["reference"][0][1] = 0.0
s["agents"][0]["x0"][0] = s["agents"][0]["reference"][0][0] = -9.0
s["agents"][1]["x0"][0] = s["agents"][1]["reference"][0][0] = 0.0
s["agents"][2]["x0"][0] = s["agents"][2]["reference"][0][0] = 9.0
json.dump(s, open(sys.argv[2], "w"))
PY
"$cli" solve --scenario "$work/rank.json" --max-sqp-iterations 1 -q 2>"$work/err.txt"
grep -q "^warning: agents\[0\].C: rank 1 < 2 rows" "$work/err.txt" || fail "no rank warning: $(cat "$work/err.txt")"
echo "cli_test: all checks passed"
