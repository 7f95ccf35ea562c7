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

# The version-2 example (presets, goals, radii) solves.
examples=$(cd "$(dirname "$0")/../examples/scenarios" && pwd)
"$cli" solve --scenario "$examples/three_robots_v2.json" >"$work/v2.txt" || fail "solve three_robots_v2 exit $?"
grep -q "status: *solved" "$work/v2.txt" || fail "three_robots_v2 not solved"

# The warehouse example (box shelves) loads; the summary and the JSON report the obstacles and the
# least obstacle clearance (the solvers do not keep obstacles yet: exit 0 or 1, never an error).
"$cli" solve --scenario "$examples/warehouse.json" --solver osqp --max-sqp-iterations 1 --json "$work/wh.json" \
  >"$work/wh.txt" 2>"$work/err.txt"; code=$?
[ $code -le 1 ] || fail "warehouse exit $code: $(cat "$work/err.txt")"
grep -q "^10 agents, horizon 40, d_safe 0.8 m, 45 pairs, 6 obstacles, solver osqp" "$work/wh.txt" \
  || fail "warehouse headline: $(cat "$work/wh.txt")"
grep -qE "^obstacle clear\.: +-?[0-9.e+-]+ m \(agent [0-9] to obstacle [0-5] 'shelf [ABC][12]' at t=[0-9]+, distance" \
  "$work/wh.txt" || fail "warehouse obstacle line: $(cat "$work/wh.txt")"
"$py" - "$work/wh.json" "$examples/warehouse.json" <<'PY' || fail "warehouse JSON"
import json, sys, math
r, s = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert [o["name"] for o in r["obstacles"]] == [o["name"] for o in s["obstacles"]]
for got, written in zip(r["obstacles"], s["obstacles"]):
    assert got["shape"] == "box" and got["lower"] == written["box"]["lower"] and got["upper"] == written["box"]["upper"]
    assert sorted(map(tuple, got["vertices"])) == sorted((x, y) for x in (got["lower"][0], got["upper"][0])
                                                         for y in (got["lower"][1], got["upper"][1]))
# The reported least clearance, recomputed from the trajectories: signed box distance − radius 0.4.
def box_distance(p, lo, hi):
    q = [min(max(v, a), b) for v, a, b in zip(p, lo, hi)]
    outside = math.dist(p, q)
    return outside if outside > 0 else -min(min(v - a, b - v) for v, a, b in zip(p, lo, hi))
least = min((box_distance(x[:2], o["lower"], o["upper"]) - 0.4, k, t, i)
            for i, a in enumerate(r["trajectories"]) for t, x in enumerate(a["states"]) for k, o in enumerate(r["obstacles"]))
c = r["min_obstacle_clearance"]
assert abs(c["clearance"] - least[0]) < 1e-12 and (c["obstacle"], c["step"], c["agent"]) == least[1:], (c, least)
assert c["required"] == 0.4
PY
# Without obstacles the JSON says so: an empty list and no clearance.
"$py" -c "import json; r=json.load(open('$work/r.json')); assert r['obstacles']==[] and r['min_obstacle_clearance'] is None" \
  || fail "obstacle-free JSON"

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

# Usage errors: exit 2 with one line on stderr, naming the option; never CLI11's own codes.
usage_error() {  # expected-text, args...
  local want=$1; shift
  timeout 60 "$cli" "$@" >"$work/out.txt" 2>"$work/err.txt"; local code=$?  # 124: a hang
  [ $code -eq 2 ] || fail "'$*' exit $code, expected 2: $(cat "$work/err.txt")"
  [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "'$*' printed more than one line: $(cat "$work/err.txt")"
  grep -qF -- "$want" "$work/err.txt" || fail "'$*' message lacks '$want': $(cat "$work/err.txt")"
}
usage_error "--agents: must be an integer in [1, " solve -n 0
usage_error "--agents: must be an integer" solve --agents 1.5
usage_error "--agents excludes --scenario" solve -n 3 -s "$work/s.json"
usage_error "--out is required" scenario -n 4
usage_error "--seed: must be an integer in [0, 18446744073709551615], got '-1'" solve --seed -1 -n 2
usage_error "--seed: must be an integer" solve --seed 99999999999999999999999 -n 2
usage_error "--seed excludes --scenario" solve -s "$work/s.json" --seed 3
usage_error "'inf' is not a finite number" solve -n 2 --solver osqp:eps_abs=inf
usage_error "--threads applies to the ADMM solvers" solve -n 2 --solver osqp --threads 2
usage_error "--rho applies to the ADMM solvers" solve -n 2 --solver piqp --rho 3
usage_error "--threads 1 conflicts with threads=2" solve -n 2 --solver turbo:threads=2 --threads 1
usage_error "unknown option 'eps'" solve -n 2 --solver proxqp:eps=1
usage_error "folder '$work/nowhere' does not exist" solve -n 2 --json "$work/nowhere/r.json"
usage_error "A subcommand is required"
usage_error "argument 4 is empty" solve -n 2 ''
usage_error "argument 2 is empty" solve '' -n 2   # CLI11 alone loops for ever on this one
# --polish reaches the ADMM loop: crossing-6 ends at the polished point.
"$cli" solve -n 6 --polish >"$work/out.txt" 2>&1 || fail "--polish exit $?"
grep -q "status: *solved (converged: active-set polish" "$work/out.txt" || fail "--polish did not end polished: $(cat "$work/out.txt")"
# A shorthand that agrees with the spec is fine; more threads than cores run capped, with a warning.
"$cli" solve -n 2 --solver turbo:threads=2 --threads 2 -q || fail "agreeing --threads refused"
"$cli" solve -n 2 --threads 1000 >"$work/out.txt" 2>"$work/err.txt" || fail "--threads 1000 exit $?"
grep -q "^warning: 1000 threads requested, running" "$work/err.txt" || fail "no thread warning: $(cat "$work/err.txt")"
# The command line's default is threads=0 (the cores free at setup), and the summary says what ran.
"$cli" solve -n 2 >"$work/out.txt" || fail "default threads exit $?"
grep -q "^threads: *[1-9][0-9]* (threads=0" "$work/out.txt" || fail "default is not threads=0: $(cat "$work/out.txt")"
# Scenario families: each writes a valid file that reads back; bad family or density is a usage error.
for family in crossing swap corridor grid random3d hetero swaps swaps3d warehouse; do
  "$cli" scenario --family $family -n 5 --seed 3 --out "$work/$family.json" || fail "scenario --family $family"
  grep -q "\"name\": \"$family-5-seed3\"" "$work/$family.json" || fail "$family file lacks its name"
done
grep -q '"name": "shelf-0-1"' "$work/warehouse.json" || fail "the warehouse file lacks its shelves"
"$cli" solve -s "$work/warehouse.json" --solver osqp --max-sqp-iterations 1 >"$work/out.txt" 2>&1; code=$?
[ $code -le 1 ] && grep -q "5 agents, .* obstacles" "$work/out.txt" || fail "written warehouse: exit $code $(cat "$work/out.txt")"
"$cli" solve --family grid -n 4 --seed 1 -q || fail "solve --family grid"
usage_error "--family: " scenario --family spiral -n 4 --out "$work/x.json"
usage_error "--family excludes --scenario" solve -s "$work/s.json" --family swap
usage_error "cannot place 30 agents" scenario --family swap -n 30 --density 1000 --out "$work/x.json"
# Every listed solver shows its options with defaults; --version prints the one version.
"$cli" solvers >"$work/solvers.txt" || fail "solvers exit"
for key in "turbo (admm)" "rho=5" "proxqp (centralized)" "eps_abs=1e-08" "qpoases (centralized)" "max_variables=1000" "mosek (centralized"; do
  grep -qF "$key" "$work/solvers.txt" || fail "solvers lacks '$key'"
done
"$cli" --version | grep -qE '^[0-9]+\.[0-9]+\.[0-9]+$' || fail "--version"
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
"$cli" solve --scenario "$work/rank.json" --max-sqp-iterations 1 >/dev/null 2>"$work/err.txt"
grep -q "^warning: agents\[0\].C: rank 1 < 2 rows" "$work/err.txt" || fail "no rank warning: $(cat "$work/err.txt")"
# Closed-loop MPC: every goal reached, no collision at the samples, the JSON log per step.
"$cli" mpc --agents 4 --steps 25 --json "$work/mpc.json" >"$work/mpc.txt" || fail "mpc exit $?"
grep -q "^goals reached:    4 / 4" "$work/mpc.txt" && grep -q "^collisions:       0" "$work/mpc.txt" || fail "mpc summary: $(cat "$work/mpc.txt")"
"$py" -c "import json; r=json.load(open('$work/mpc.json')); assert len(r['steps'])==25 and r['summary']['fallbacks']==0 and len(r['executed'][0]['states'])==26" || fail "mpc JSON"
usage_error "--steps: must be an integer in [1, " mpc -n 2 --steps 0
# --progress: one line per control step on stderr as it ends (mpc), per outer iteration (solve).
"$cli" mpc -n 3 --steps 5 --disturbance 0.01 --safety-margin 0.2 --admm-budget 20 --progress -q 2>"$work/progress.txt" \
  || fail "mpc --progress exit $?"
[ "$(grep -c '^step [0-4]: ' "$work/progress.txt")" -eq 5 ] || fail "mpc progress: $(cat "$work/progress.txt")"
"$cli" solve -n 4 --progress -q 2>"$work/progress.txt" || fail "solve --progress exit $?"
grep -q '^outer    1  ADMM its' "$work/progress.txt" || fail "solve progress: $(cat "$work/progress.txt")"
"$cli" mpc -n 3 --steps 2 --solver hpipm --safety-margin 0.1 2>"$work/err.txt"; code=$?
[ $code -eq 2 ] && grep -q "mpc.safety_margin: needs a solver whose spec has collision_margin" "$work/err.txt" \
  || fail "margin with hpipm: exit $code $(cat "$work/err.txt")"
echo "cli_test: all checks passed"
