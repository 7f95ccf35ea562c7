#!/usr/bin/env python3
"""The paper's trajectory figure from a scenario file and a `turboadmm solve --json` result:
starts as filled circles, goals as hollow squares, final positions as stars, dotted lines from
final position to goal, every agent's disc (its radius: the scenario's, else d_safe / 2) at the
step of minimum separation with the closest pair linked; a legend names the agents (more than
12: index labels at the starts) and gives the closest pair's distance, required distance and
clearance. 3-D scenarios are drawn as x-y and x-z projections side by side.

    .venv/bin/python scripts/plot_trajectories.py scenario.json result.json docs/crossing14_trajectories.png

A thin wrapper around turboadmm.plot, loaded from this source tree (python/turboadmm/plot.py
needs only numpy and matplotlib), so it works whether or not the package is installed.
"""
import argparse
import importlib.util
import pathlib
import sys


def load_plot_module():
    source = pathlib.Path(__file__).resolve().parent.parent / "python" / "turboadmm" / "plot.py"
    spec = importlib.util.spec_from_file_location("turboadmm_plot", source)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("result")
    ap.add_argument("out")
    a = ap.parse_args()
    try:
        load_plot_module().trajectories_from_files(a.scenario, a.result, a.out)
    except ValueError as error:
        raise SystemExit(f"{a.result}: {error}")


if __name__ == "__main__":
    main()
