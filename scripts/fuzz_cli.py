#!/usr/bin/env python3
"""Fuzzes the turboadmm command line with random, mostly malformed argument lists.

Every run must end with an exit code of the README's table (0 solved, 1 solve failed,
2 invalid input or usage, 3 unavailable) — never a signal, a hang or 4 (internal error):
  * exit 2 ends stderr with one line "error: …";
  * exit 0 from `solve --json F` writes a result whose trajectories, recomputed here, keep
    d_safe (the status is checked against the problem, not taken from the solver's word).
Usage: fuzz_cli.py CLI --runs N [--seed S] [--work DIR] [--timeout-s T]
Prints a tally of exit codes and the failures; exits 1 on any failure.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile
from collections import Counter

NUMBERS = ["0", "1", "2", "3", "-1", "1.5", "1e400", "-1e400", "inf", "-inf", "nan", "1e-300", "", "x", "0x10",
           "99999999999999999999999", "18446744073709551616", "2147483648", "-0", "+3", " 2", "2 ", "1e3"]
SOLVERS = ["turbo", "hotstart", "base", "osqp", "proxqp", "piqp", "hpipm", "qpoases", "mosek", "gurobi", "", ":"]
KEYS = ["rho", "threads", "eps_abs", "eps_rel", "max_iterations", "time_limit_s", "projection", "mode", "polish",
        "qp.preset", "qp.form", "collision_margin", "warm_start", "library", "nope", "", "=", "mu0"]
VALUES = NUMBERS + ["true", "false", "maybe", "exact", "half-space", "robust", "speed_abs", "mpc", "sparse", "=", ":"]


def random_spec(rng: random.Random) -> str:
    spec = rng.choice(SOLVERS)
    for _ in range(rng.randint(0, 3)):
        spec += ":" + rng.choice(KEYS) + ("=" if rng.random() < 0.9 else "") + rng.choice(VALUES)
    return spec


class Fuzzer:
    def __init__(self, cli: str, work: str, rng: random.Random):
        self.cli, self.work, self.rng = cli, work, rng
        self.valid_scenario = os.path.join(work, "valid.json")
        subprocess.run([cli, "scenario", "-n", "3", "--seed", "1", "--out", self.valid_scenario], check=True)
        with open(self.valid_scenario) as f:
            text = f.read()
        self.broken = []
        for k in range(8):  # truncations and byte flips of a valid file
            cut = rng.randrange(len(text))
            mutated = text[:cut] if k % 2 else text[:cut] + rng.choice(["9e999", "\"", "{", "-", "1e23", "]"]) + text[cut + 1:]
            path = os.path.join(work, f"broken{k}.json")
            with open(path, "w") as f:
                f.write(mutated)
            self.broken.append(path)

    def value_for(self, option: str) -> str:
        r = self.rng
        if option in ("--agents", "-n"):
            return r.choice(NUMBERS + ["2", "3", "4"])
        if option == "--seed":
            return r.choice(NUMBERS + ["7", "18446744073709551615"])
        if option in ("--scenario", "-s"):
            return r.choice(["/dev/zero", "/dev/null", self.work, os.path.join(self.work, "missing.json"),
                             self.valid_scenario] + self.broken)
        if option == "--solver":
            return random_spec(r)
        if option in ("--json", "--export-qp", "--out", "-o"):  # one file per option: --json's stays JSON
            name = {"--json": "out.json", "--export-qp": "out.qps"}.get(option, "scenario_out.json")
            return r.choice([os.path.join(self.work, name), "/nonexistent/out.json", self.work, ""])
        if option == "--family":
            return r.choice(["crossing", "swap", "corridor", "grid", "random3d", "hetero", "spiral", ""])
        if option == "--projection":
            return r.choice(["half-space", "exact", "round", ""])
        if option == "--admm-max-iterations":
            return r.choice(NUMBERS[:6] + ["50"])
        if option == "--outer":
            return r.choice(["admm", "sqp", "auto", "newton", ""])
        if option in ("--relinearize-every", "--anderson-memory", "--max-admm-total"):
            return r.choice(NUMBERS[:6] + ["10", "0"])
        if option == "--elastic-weight":
            return r.choice(NUMBERS + ["inf", "100"])
        return r.choice(NUMBERS)

    def arguments(self) -> list[str]:
        r = self.rng
        sub = r.choice(["solve"] * 6 + ["scenario", "solvers", "bogus", "--help", "--version", ""])
        args = [sub] if sub else []
        options = ["--agents", "-n", "--seed", "--scenario", "--family", "--density", "--solver", "--threads", "--rho", "--over-relaxation",
                   "--admm-eps", "--admm-max-iterations", "--projection", "--max-sqp-iterations", "--json",
                   "--outer", "--relinearize-every", "--anderson-memory", "--max-admm-total", "--elastic-weight",
                   "--export-qp", "--out", "--history", "--quiet", "--no-trajectories", "--polish", "--bogus", "--help"]
        for _ in range(r.randint(0, 5)):
            option = r.choice(options)
            args.append(option)
            if option not in ("--history", "--quiet", "--no-trajectories", "--polish", "--help") and r.random() < 0.93:
                args.append(self.value_for(option))
        if sub == "solve" and not {"-n", "--agents", "-s", "--scenario"} & set(args):
            args += ["-n", "3"]  # the default crossing-14 is tested elsewhere; keep runs short
        if sub == "solve" and "--max-sqp-iterations" not in args:
            args += ["--max-sqp-iterations", "8"]  # keeps accidental big valid solves short
        if sub == "solve" and "--max-admm-total" not in args:
            args += ["--max-admm-total", "400"]  # … in the ADMM loop too
        return args


def check_solved_json(path: str) -> str:
    """Empty when the written result keeps d_safe, recomputed from its trajectories (crossing
    scenarios: the positions are the first two state entries)."""
    with open(path) as f:
        r = json.load(f)
    if r.get("status") != "solved" or "trajectories" not in r:
        return ""
    xs = [a["states"] for a in r["trajectories"]]
    pos_dim = 2
    worst = math.inf
    for i in range(len(xs)):
        for j in range(i + 1, len(xs)):
            for t in range(len(xs[i])):
                worst = min(worst, math.dist(xs[i][t][:pos_dim], xs[j][t][:pos_dim]))
    return "" if worst >= r["d_safe"] - 1e-6 else f"solved but min separation {worst} < d_safe {r['d_safe']}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cli")
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--work", default=None)
    ap.add_argument("--timeout-s", type=float, default=30.0)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    cli = os.path.abspath(a.cli)  # the runs start in the work folder
    work = os.path.abspath(a.work or tempfile.mkdtemp(prefix="fuzz_cli_"))
    os.makedirs(work, exist_ok=True)
    fuzzer = Fuzzer(cli, work, rng)
    codes: Counter[str] = Counter()
    failures = []
    out_json = os.path.join(work, "out.json")
    for _ in range(a.runs):
        args = fuzzer.arguments()
        if os.path.exists(out_json):
            os.remove(out_json)
        try:
            # In the work folder: a run may write a file named by any argument ("--json --quiet").
            p = subprocess.run([cli] + args, capture_output=True, text=True, timeout=a.timeout_s,
                               stdin=subprocess.DEVNULL, cwd=work)
        except subprocess.TimeoutExpired:
            codes["timeout"] += 1
            failures.append((args, f"no answer within {a.timeout_s} s"))
            continue
        codes[str(p.returncode)] += 1
        err_lines = p.stderr.strip().splitlines()
        problem = ""
        if p.returncode < 0:
            problem = f"killed by signal {-p.returncode}"
        elif p.returncode not in (0, 1, 2, 3):
            problem = f"exit {p.returncode}: {p.stderr.strip()[:300]}"
        elif p.returncode == 2 and (not err_lines or not err_lines[-1].startswith("error: ")):
            problem = f"exit 2 without a one-line error: {p.stderr[:300]!r}"
        elif (p.returncode == 0 and args and args[0] == "solve" and os.path.exists(out_json)
              and not {"--scenario", "-s", "--family"} & set(args)):
            problem = check_solved_json(out_json)
        if problem:
            failures.append((args, problem))
    print(f"fuzz_cli: {a.runs} runs, exit codes " + ", ".join(f"{k}: {v}" for k, v in sorted(codes.items())))
    for args, problem in failures[:20]:
        print(f"FAIL: {problem}\n  turboadmm {' '.join(repr(x) if not x or ' ' in x else x for x in args)}")
    print(f"fuzz_cli: {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
