#!/usr/bin/env python3
"""Closed-loop MPC figures from a `turboadmm mpc --json` file: the executed paths
(mpc_trajectories.png: starts as filled circles, goals as hollow squares, final positions as
stars, each agent's disc at the closest approach; 3-D as x-y and x-z projections), the step times (mpc_step_times.png: histogram of the warm steps with the cold step,
median and p99 marked; time and ADMM iterations per step) and, with --animate, a GIF of the
closed loop (mpc_animation.gif, one frame per sample).

    build/apps/turboadmm mpc --agents 6 --steps 20 --json run.json
    .venv/bin/python scripts/plot_mpc.py run.json out/ --animate

The JSON holds no goals and no radii: without --scenario no goals are drawn, the discs have
radius d_safe / 2 and the positions are the first two state entries. A thin wrapper around turboadmm.plot, loaded from
this source tree, so it works whether or not the package is installed.
"""
import argparse
import json
import pathlib

from plot_trajectories import load_plot_module


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("result", help="`turboadmm mpc --json` output")
    ap.add_argument("out", help="folder for the figures (created)")
    ap.add_argument("--scenario", help="the run's scenario file: goals and position selectors")
    ap.add_argument("--animate", action="store_true", help="also write mpc_animation.gif")
    ap.add_argument("--fps", type=int, default=5)
    ap.add_argument("--dpi", type=int, default=80, help="of the animation")
    a = ap.parse_args()
    plot = load_plot_module()
    try:
        result = json.loads(pathlib.Path(a.result).read_text())
        scenario = json.loads(pathlib.Path(a.scenario).read_text()) if a.scenario else None
        out = pathlib.Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        plot.mpc_trajectories(result, scenario, out / "mpc_trajectories.png")
        plot.mpc_step_times(result, out / "mpc_step_times.png")
        if a.animate:
            plot.mpc_animation(result, scenario, out / "mpc_animation.gif", fps=a.fps, dpi=a.dpi)
    except OSError as error:  # names its file
        raise SystemExit(str(error))
    except KeyError as error:
        raise SystemExit(f"{a.result}: no field {error}: not a `turboadmm mpc --json` file?")
    except ValueError as error:  # json.JSONDecodeError among them
        raise SystemExit(f"{a.result}: {error}")


if __name__ == "__main__":
    main()
