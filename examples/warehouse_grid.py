#!/usr/bin/env python3
"""Warehouse grid: eight robots on a 3 × 3 grid (centre cell free) exchange places with the
robot in the mirrored cell, so every swap crosses the aisle in the middle. Slower robots
(|v| ≤ 1 m/s) in a 16 m × 16 m hall, d_safe = 1.5 m. Writes the figures of the solve.

    .venv/bin/python examples/warehouse_grid.py --out /tmp/grid
"""
import argparse
import os
import tempfile

import turboadmm
from turboadmm import plot
from turboadmm.models import double_integrator_agent


def build_problem(spacing: float = 5.0, horizon: int = 25) -> turboadmm.Problem:
    cells = [(r, c) for r in range(3) for c in range(3) if (r, c) != (1, 1)]
    agents = []
    for r, c in cells:
        start = (spacing * (c - 1), spacing * (r - 1))
        goal = (-start[0], -start[1])  # the mirrored cell
        agents.append(double_integrator_agent(start, goal, horizon, name=f"robot_{r}{c}", position_bound=8.0,
                                              velocity_bound=1.0, acceleration_bound=0.5))
    return turboadmm.Problem(agents, horizon=horizon, d_safe=1.5)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default: a new temporary folder)")
    args = ap.parse_args(argv)
    out = args.out or tempfile.mkdtemp(prefix="turboadmm-grid-")
    os.makedirs(out, exist_ok=True)

    result = turboadmm.solve(build_problem(), "turbo", admm=turboadmm.AdmmSettings(threads=1, rho=5.0))
    print(result.summary(), end="")
    plot.trajectories(result, os.path.join(out, "warehouse_grid.png"))
    plot.residuals(result, os.path.join(out, "warehouse_grid_residuals.png"))
    plot.timings(result, os.path.join(out, "warehouse_grid_timings.png"))
    print(f"wrote {out}/warehouse_grid*.png")
    return 0 if result.solved else 1


if __name__ == "__main__":
    raise SystemExit(main())
