#!/usr/bin/env python3
"""The paper's trajectory figure from a scenario file and a `turboadmm solve --json` result:
starts as circles, goals as squares, final positions as stars, dotted lines from final
position to goal, and the collision discs of every agent at the step of minimum separation
with the closest pair linked and its distance written.

    .venv/bin/python scripts/plot_trajectories.py scenario.json result.json docs/crossing14_trajectories.png
"""
import argparse
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("scenario")
    ap.add_argument("result")
    ap.add_argument("out")
    a = ap.parse_args()
    scenario = json.load(open(a.scenario))
    result = json.load(open(a.result))
    if "trajectories" not in result:
        raise SystemExit(f"{a.result}: no trajectories (status {result.get('status')})")
    d_safe = result["d_safe"]
    closest = result["min_separation"]
    step = closest["step"]
    fig, ax = plt.subplots(figsize=(7, 7))
    colors = plt.cm.tab20.colors
    for k, (agent, traj) in enumerate(zip(scenario["agents"], result["trajectories"])):
        c = colors[k % len(colors)]
        xs = [s[0] for s in traj["states"]]
        ys = [s[1] for s in traj["states"]]
        goal = agent["reference"][-1]
        ax.plot(xs, ys, "-", color=c, lw=1.5)
        ax.plot(xs[0], ys[0], "o", color=c, ms=7, mfc="none", mew=2)
        ax.plot(goal[0], goal[1], "s", color=c, ms=7, mfc="none", mew=2)
        ax.plot(xs[-1], ys[-1], "*", color=c, ms=11)
        ax.plot([xs[-1], goal[0]], [ys[-1], goal[1]], ":", color=c, lw=1)
        ax.add_patch(plt.Circle((xs[step], ys[step]), d_safe / 2, color=c, alpha=0.25))
    i, j = closest["agents"]
    pi = result["trajectories"][i]["states"][step]
    pj = result["trajectories"][j]["states"][step]
    ax.plot([pi[0], pj[0]], [pi[1], pj[1]], "r-", lw=2.5)
    ax.annotate(f"{closest['distance']:.3f} m (agents {i}-{j}, t={step})", ((pi[0] + pj[0]) / 2, (pi[1] + pj[1]) / 2),
                xytext=(10, 10), textcoords="offset points", color="red", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(-11, 11)
    ax.set_ylim(-11, 11)
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{len(scenario['agents'])} agents, solver {result['solver']}: o start, □ goal, ★ final position\n"
                 f"discs of radius d_safe/2 at t = {step}, the step of closest approach", fontsize=10)
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    fig.tight_layout()
    fig.savefig(a.out, dpi=130)


if __name__ == "__main__":
    main()
