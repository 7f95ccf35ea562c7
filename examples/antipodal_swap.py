#!/usr/bin/env python3
"""Antipodal swap: eight agents on a circle fly to the opposite point, all meeting in the
middle. Writes the trajectory figure and an animated GIF.

    .venv/bin/python examples/antipodal_swap.py --out /tmp/swap
"""
import argparse
import math
import os
import tempfile

import turboadmm
from turboadmm import plot
from turboadmm.models import double_integrator_agent


def build_problem(num_agents: int = 8, radius: float = 8.0, horizon: int = 20) -> turboadmm.Problem:
    agents = []
    for k in range(num_agents):
        # A small twist keeps the configuration off exact symmetry (every pair would meet at the centre).
        angle = 2 * math.pi * k / num_agents + 0.02 * k
        start = (radius * math.cos(angle), radius * math.sin(angle))
        agents.append(double_integrator_agent(start, (-start[0], -start[1]), horizon, name=f"agent{k}",
                                              position_bound=10.0))
    return turboadmm.Problem(agents, horizon=horizon, d_safe=2.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default: a new temporary folder)")
    args = ap.parse_args(argv)
    out = args.out or tempfile.mkdtemp(prefix="turboadmm-swap-")
    os.makedirs(out, exist_ok=True)

    result = turboadmm.solve(build_problem(), "turbo")
    print(result.summary(), end="")
    plot.trajectories(result, os.path.join(out, "antipodal_swap.png"))
    plot.animate(result, os.path.join(out, "antipodal_swap.gif"))
    print(f"wrote {out}/antipodal_swap.png and .gif")
    return 0 if result.solved else 1


if __name__ == "__main__":
    raise SystemExit(main())
