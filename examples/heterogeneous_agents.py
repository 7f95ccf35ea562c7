#!/usr/bin/env python3
"""Agents with their own dynamics, dimensions and weights in one problem: a double
integrator (n = 4), a velocity-controlled robot (n = 2), a cart with drag and costly
inputs (n = 4), and a jerk-controlled vehicle (n = 6, a triple integrator). They cross
a plaza; TurboADMM and the centralized OSQP must agree on the optimum.

    .venv/bin/python examples/heterogeneous_agents.py --out /tmp/hetero
"""
import argparse
import os
import tempfile

import numpy as np

import turboadmm
from turboadmm import plot

T, DT = 20, 1.0
I2, Z2 = np.eye(2), np.zeros((2, 2))


def agent(name, A, B, C, Q, R, start, goal, x_bound, u_bound):
    """Tracks the straight line from start to goal in position; other states' reference is 0."""
    n = A.shape[0]
    reference = np.zeros((n, T + 1))
    reference[:2] = np.asarray(start)[:, None] + np.outer(np.subtract(goal, start), np.linspace(0, 1, T + 1))
    x0 = np.zeros(n)
    x0[:2] = start
    return turboadmm.AgentModel(name=name, A=A, B=B, C=C, Q=Q, R=R, Q_T=10 * Q, x0=x0, reference=reference,
                                x_min=-np.asarray(x_bound, float), x_max=np.asarray(x_bound, float),
                                u_min=-np.full(2, u_bound), u_max=np.full(2, u_bound))


def build_problem() -> turboadmm.Problem:
    double = (np.block([[I2, DT * I2], [Z2, I2]]), np.vstack([0.5 * DT**2 * I2, DT * I2]), np.hstack([I2, Z2]))
    drag = (np.block([[I2, DT * I2], [Z2, 0.8 * I2]]), np.vstack([0.5 * DT**2 * I2, DT * I2]), np.hstack([I2, Z2]))
    single = (I2, DT * I2, I2)
    triple_A = np.block([[I2, DT * I2, 0.5 * DT**2 * I2], [Z2, I2, DT * I2], [Z2, Z2, I2]])
    triple = (triple_A, np.vstack([DT**3 / 6 * I2, 0.5 * DT**2 * I2, DT * I2]), np.hstack([I2, Z2, Z2]))
    agents = [
        agent("drone", *double, np.diag([1, 1, 0.1, 0.1]), 0.1 * I2, (-8, 0.3), (8, -0.3), [10, 10, 2, 2], 1.0),
        agent("robot", *single, np.diag([2.0, 2.0]), 1.0 * I2, (0.2, -8), (-0.2, 8), [10, 10], 1.0),
        agent("cart", *drag, np.diag([1, 1, 0.5, 0.5]), 2.0 * I2, (8, 0), (-8, 0), [10, 10, 2, 2], 1.0),
        agent("jerky", *triple, np.diag([1, 1, 0.1, 0.1, 0.01, 0.01]), 0.5 * I2, (0, 8), (0, -8),
              [10, 10, 2, 2, 1, 1], 0.5),
    ]
    return turboadmm.Problem(agents, horizon=T, d_safe=2.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default: a new temporary folder)")
    args = ap.parse_args(argv)
    out = args.out or tempfile.mkdtemp(prefix="turboadmm-hetero-")
    os.makedirs(out, exist_ok=True)

    problem = build_problem()
    for a in problem.agents:
        print(f"{a.name:6s} n = {a.state_dim}, m = {a.input_dim}")
    turbo = turboadmm.solve(problem, "turbo")
    osqp = turboadmm.solve(problem, "osqp")
    print(turbo.summary(), end="")
    gap = abs(turbo.objective - osqp.objective) / abs(osqp.objective)
    print(f"objective: turbo {turbo.objective:.6f}, osqp {osqp.objective:.6f} (relative gap {gap:.1e})")
    plot.trajectories(turbo, os.path.join(out, "heterogeneous_agents.png"))
    print(f"wrote {out}/heterogeneous_agents.png")
    return 0 if turbo.solved and osqp.solved and gap < 1e-3 else 1


if __name__ == "__main__":
    raise SystemExit(main())
