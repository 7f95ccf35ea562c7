#!/usr/bin/env python3
"""Turns bench_compare's CSV into docs/benchmarks.md tables and the solve-time and
tracking-error figures (docs/design.md §7). Failed runs are counted, never timed.

    .venv/bin/python scripts/bench_report.py docs/benchmarks.csv --out docs
"""
import argparse
import csv
import math
import os
import statistics
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# The paper's solve times (ms, mean ± std over 20 runs, 16-core laptop), section
# "Comparison with SOTA Solvers"; None where the paper gives no number.
PAPER_MS = {
    "turbo": {2: (4.9, 0.3), 4: (7.3, 0.5), 6: (16.2, 1.1), 10: (39.5, 2.8), 14: (96.1, 8.3)},
    "osqp": {2: (3.3, 0.2), 4: (6.1, 0.4), 6: (81.5, 5.7), 10: (391, 34), 14: (1421, 142)},
    "mosek": {2: (56, 4), 4: (95, 7), 6: (320, 23), 10: (756, 67), 14: (2118, 189)},
}
PAPER_NOTE = "HPIPM: solved 2 agents in 3.7–5.2 ms, failed from 4 agents on."


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def key(row):
    return row["solver"], int(row["threads"])


def size(row):
    return int(row["scenario"].split("-")[1])


def reference_objectives(rows, reference):
    """(N, seed) -> objective of the reference solver's solved run (the gap column's base)."""
    return {(size(r), r["seed"]): float(r["objective"]) for r in rows
            if r["solver"] == reference and r["ok"] == "1"}


def summarize(rows, reference="piqp"):
    """(solver, threads) -> N -> dict of run counts and, of the solved runs, times, terminal
    errors, objective gaps to `reference`, SQP / QP iterations and constraint violations."""
    refs = reference_objectives(rows, reference)
    table = defaultdict(lambda: defaultdict(lambda: {"runs": 0, "failed": 0, "skipped": 0, "times": [],
                                                       "terminal": [], "gaps": [], "sqp": [], "qp": [],
                                                       "violation": [], "statuses": defaultdict(int)}))
    for r in rows:
        cell = table[key(r)][size(r)]
        if r["status"].startswith("skipped"):
            cell["skipped"] += 1
            continue
        cell["runs"] += 1
        if r["ok"] == "1":
            cell["times"].append(float(r["time_ms"]))
            cell["terminal"].append(float(r["mean_terminal_error"]))
            cell["sqp"].append(int(r["sqp_iterations"]))
            cell["qp"].append(int(r["qp_iterations"]))
            cell["violation"].append(float(r["max_violation"]))
            ref = refs.get((size(r), r["seed"]))
            if ref is not None:
                cell["gaps"].append((float(r["objective"]) - ref) / abs(ref))
        else:
            cell["failed"] += 1
            cell["statuses"][r["status"]] += 1
    return table


def fmt_ms(v):
    return "–" if v is None or math.isnan(v) else (f"{v:,.1f}" if v < 1e4 else f"{v:,.0f}")


def mean_std(values):
    if not values:
        return None, None
    return statistics.fmean(values), (statistics.stdev(values) if len(values) > 1 else 0.0)


def scaling_exponent(cells):
    """Least-squares slope of log(median time) against log(N) over sizes with successes."""
    pts = [(math.log(n), math.log(statistics.median(c["times"]))) for n, c in cells.items() if c["times"]]
    if len(pts) < 3:
        return None
    mx = statistics.fmean(p[0] for p in pts)
    my = statistics.fmean(p[1] for p in pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx


def markdown(table):
    sizes = sorted({n for cells in table.values() for n in cells})
    lines = ["| solver | threads | N | runs | failed | median ms | mean ± std ms | × turbo (1 thread) | "
             "median gap to piqp | mean terminal error m | failures |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    turbo = table.get(("turbo", 1), {})
    for (solver, threads), cells in sorted(table.items()):
        for n in sizes:
            c = cells.get(n)
            if c is None:
                continue
            med = statistics.median(c["times"]) if c["times"] else None
            m, s = mean_std(c["times"])
            ref = turbo.get(n)
            ratio = (med / statistics.median(ref["times"])) if (med and ref and ref["times"]) else None
            gap = statistics.median(c["gaps"]) if c["gaps"] else None
            term = statistics.fmean(c["terminal"]) if c["terminal"] else None
            fails = ", ".join(f"{k} ×{v}" for k, v in sorted(c["statuses"].items()))
            if c["skipped"]:
                fails = (fails + ", " if fails else "") + f"skipped ×{c['skipped']}"
            lines.append(
                f"| {solver} | {threads} | {n} | {c['runs']} | {c['failed']} | {fmt_ms(med)} | "
                + (f"{fmt_ms(m)} ± {fmt_ms(s)}" if m is not None else "–")
                + f" | {'–' if ratio is None else f'{ratio:.2f}'} | {'–' if gap is None else f'{gap:.1e}'} | "
                f"{'–' if term is None else f'{term:.3f}'} | {fails} |")
    lines += ["", "| solver | threads | fitted exponent of median time vs N |", "|---|---:|---:|"]
    for (solver, threads), cells in sorted(table.items()):
        e = scaling_exponent(cells)
        lines.append(f"| {solver} | {threads} | {'–' if e is None else f'{e:.2f}'} |")
    lines += ["", "Paper (16-core laptop, mean ± std ms): " + "; ".join(
        f"{s}: " + ", ".join(f"N={n} {m}±{d}" for n, (m, d) in v.items()) for s, v in PAPER_MS.items())
        + ". " + PAPER_NOTE]
    return "\n".join(lines) + "\n"


def plot_times(table, path):
    """Mean ± std of solved runs vs N (log-log); × marks sizes with failed runs, drawn at the top
    of the plot for a solver none of whose runs there succeeded."""
    fig, ax = plt.subplots(figsize=(8, 5))
    colors = plt.get_cmap("tab20").colors
    sizes = sorted({n for cells in table.values() for n in cells})
    top = max((statistics.fmean(c["times"]) for cells in table.values() for c in cells.values() if c["times"]),
              default=1.0) * 2.0
    for k, ((solver, threads), cells) in enumerate(sorted(table.items())):
        color = colors[(2 * k) % 20 if k < 10 else (2 * k + 1) % 20]
        ns = sorted(n for n, c in cells.items() if c["times"])
        failed = sorted(n for n, c in cells.items() if c["failed"])
        if not ns and not failed:
            continue
        label = f"{solver} ({threads}t)" + ("" if ns else ": every run failed")
        style = "--" if threads > 1 else "-"
        if ns:
            means = [statistics.fmean(cells[n]["times"]) for n in ns]
            stds = [statistics.stdev(cells[n]["times"]) if len(cells[n]["times"]) > 1 else 0 for n in ns]
            ax.errorbar(ns, means, yerr=stds, marker="o", linestyle=style, capsize=3, color=color, label=label)
            label = None
        heights = [statistics.fmean(cells[n]["times"]) if cells[n]["times"] else top for n in failed]
        if failed:
            ax.plot(failed, heights, "x", color=color, markersize=10, markeredgewidth=2, label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(sizes)
    ax.set_xticklabels([str(n) for n in sizes])
    ax.minorticks_off()
    ax.set_xlabel("agents N")
    ax.set_ylabel("wall time per solve, ms (mean ± std)")
    ax.set_title("crossing-N: SQP solve time (× = sizes with failed runs)")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def plot_terminal(table, path):
    fig, ax = plt.subplots(figsize=(7, 4))
    for (solver, threads), cells in sorted(table.items()):
        if threads != 1:
            continue
        ns = sorted(n for n, c in cells.items() if c["terminal"])
        if ns:
            ax.plot(ns, [statistics.fmean(cells[n]["terminal"]) for n in ns], marker="s", label=solver)
    ax.set_xlabel("agents N")
    ax.set_ylabel("mean terminal position error, m")
    ax.set_title("crossing-N: final position tracking error (solved runs)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def ablation_cells(path_csv):
    """variant -> N -> QP iterations and the times of solved runs; failed runs counted apart."""
    its, times = defaultdict(dict), defaultdict(lambda: defaultdict(list))
    failed = defaultdict(int)
    for r in read_rows(path_csv):
        n, v = size(r), r["variant"]
        if r["status"] != "solved":
            failed[(v, n)] += 1
            continue
        its[v][n] = int(r["qp_iterations"])
        times[v][n].append(float(r["solve_time_ms"]))
    return its, times, failed


def ablation_markdown(path_csv):
    """Median wall time and qpOASES iterations per variant and N, the numbers behind ablation.png."""
    its, times, failed = ablation_cells(path_csv)
    variants = [v for v in ("base", "hotstart", "turbo-paper", "turbo") if v in its] + \
        sorted(v for v in its if v not in ("base", "hotstart", "turbo-paper", "turbo"))
    sizes = sorted({n for v in its for n in its[v]})
    head = "| N | " + " | ".join(f"{v}: QP its | {v}: median ms" for v in variants) + " | failed |"
    lines = [head, "|" + "---:|" * (1 + 2 * len(variants)) + "---:|"]
    for n in sizes:
        cells = []
        for v in variants:
            t = times[v].get(n)
            cells += [f"{its[v].get(n, 0):,}", f"{statistics.median(t):,.1f}" if t else "–"]
        lines.append(f"| {n} | " + " | ".join(cells) + f" | {sum(failed[(v, n)] for v in variants)} |")
    return "\n".join(lines) + "\n"


def plot_ablation(path_csv, path_png):
    """QP (working-set) iterations and median time per ablation variant vs N."""
    its, times, _ = ablation_cells(path_csv)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for v in sorted(its):
        ns = sorted(its[v])
        a1.plot(ns, [max(its[v][n], 1) for n in ns], marker="o", label=v)
        a2.plot(ns, [statistics.median(times[v][n]) for n in ns], marker="o", label=v)
    for ax, title in ((a1, "qpOASES working-set iterations (all SQP iterations)"), (a2, "median wall time, ms")):
        ax.set_yscale("log")
        ax.set_xlabel("agents N")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path_png, dpi=130)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("csv")
    ap.add_argument("--out", default="docs")
    ap.add_argument("--prefix", default="benchmarks")
    ap.add_argument("--ablation", help="bench_ablation CSV: also plot the ablation")
    a = ap.parse_args()
    table = summarize(read_rows(a.csv))
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, f"{a.prefix}_tables.md"), "w") as f:
        f.write(markdown(table))
    plot_times(table, os.path.join(a.out, f"{a.prefix}_time.png"))
    plot_terminal(table, os.path.join(a.out, f"{a.prefix}_terminal_error.png"))
    if a.ablation:
        plot_ablation(a.ablation, os.path.join(a.out, "ablation.png"))
        with open(os.path.join(a.out, "ablation_table.md"), "w") as f:
            f.write(ablation_markdown(a.ablation))
    print(markdown(table))


if __name__ == "__main__":
    main()
