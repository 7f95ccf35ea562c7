"""python -m turboadmm (or turboadmm-demo): the built-in demo, as `make demo` does it.

Solves crossing-14 (seed 0) with TurboADMM and prints the summary; --plot DIR also writes
the trajectory, residual and timing figures there. Exit code 0 only when solved.
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import List, Optional

import turboadmm


def _parse(argv: Optional[List[str]]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="python -m turboadmm", description=__doc__.splitlines()[0])
    ap.add_argument("--agents", "-n", type=int, default=14, help="crossing-N scenario (default 14)")
    ap.add_argument("--seed", type=int, default=0, help="perturbation seed (default 0)")
    ap.add_argument("--solver", default="turbo", choices=turboadmm.backend_names(), help="QP backend (default turbo)")
    ap.add_argument("--threads", type=int, default=None, help="OpenMP threads of the ADMM backends (default 1)")
    ap.add_argument("--history", action="store_true", help="print one line per SQP iteration")
    ap.add_argument("--plot", metavar="DIR", help="write trajectories.png, residuals.png, timings.png there")
    return ap.parse_args(argv)


def _write_figures(result: turboadmm.Result, folder: str) -> None:
    from turboadmm import plot

    os.makedirs(folder, exist_ok=True)
    plot.trajectories(result, os.path.join(folder, "trajectories.png"))
    plot.timings(result, os.path.join(folder, "timings.png"))
    if result.admm:
        plot.residuals(result, os.path.join(folder, "residuals.png"))
    print(f"figures written to {folder}")


def main(argv: Optional[List[str]] = None) -> int:
    args = _parse(argv)
    spec = args.solver
    if args.threads is not None:  # a shorthand for the spec's key, as in the C++ CLI
        if turboadmm.backend_info(args.solver).kind != turboadmm.BackendKind.Admm:
            print(f"error: --threads applies to the ADMM solvers, not to {args.solver}", file=sys.stderr)
            return 2
        spec += f":threads={args.threads}"
    try:
        problem = turboadmm.make_crossing(args.agents, args.seed)
        result = turboadmm.solve(problem, spec)
    except turboadmm.InvalidInputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.history:
        print(result.history_table(), end="")
    print(result.summary(), end="")
    if args.plot:
        _write_figures(result, args.plot)
    return 0 if result.solved else 1


if __name__ == "__main__":
    sys.exit(main())
