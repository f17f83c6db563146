#!/usr/bin/python3
"""Plots of Ariadne's results, from the JSON the tools write (docs/results.md shows them).

  scripts/plots.py table1 OUT.png RESULTS.json [RESULTS.json ...]

table1: one panel per experiment JSON (ariadne-experiment --json): each method's mean time
with its standard deviation as error bars, and its collisions per trial (mean and sd), beside
the paper's Table 1 figures for the maze when the scene is maze2d. Exit 2 for bad input (a
file that is not an experiment report names the file and what is missing).
"""

import json
import sys

NAMES = {"none": "Without\nguidance", "path": "Solution\npath", "balls": "Attracting\nballs",
         "channels": "Local\nchannels"}
# The paper's Table 1 (one user, Phantom Omni, the maze): collisions and time in seconds.
PAPER_MAZE = {"none": (3, 11.85), "path": (0, 9.01), "balls": (0, 6.3), "channels": (0, 6.17)}


def fail(message):
    print("plots.py: " + message, file=sys.stderr)
    sys.exit(2)


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            report = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{path}: {e}")
    for key in ("scene", "results", "contact"):
        if key not in report:
            fail(f"{path}: not an experiment report (no '{key}')")
    for row in report["results"]:
        for key in ("method", "time_mean_s", "time_sd_s", "collisions_mean", "collisions_sd"):
            if key not in row:
                fail(f"{path}: a result has no '{key}'")
    return report


def table1(out, paths):
    reports = [load(p) for p in paths]  # bad input first: exit 2 whether or not matplotlib is there
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plots.py: matplotlib is missing (scripts/setup.sh installs Debian's python3-matplotlib;"
              " run this with /usr/bin/python3)", file=sys.stderr)
        sys.exit(1)
    fig, axes = plt.subplots(2, len(reports), figsize=(4.2 * len(reports), 6.5), squeeze=False)
    for col, report in enumerate(reports):
        rows = report["results"]
        labels = [NAMES.get(r["method"], r["method"]) for r in rows]
        x = range(len(rows))
        title = f"{report['scene']}, contact {'on' if report['contact'] else 'off'}"
        top, bottom = axes[0][col], axes[1][col]
        top.bar(x, [r["time_mean_s"] for r in rows], yerr=[r["time_sd_s"] for r in rows], capsize=4,
                color="#4c72b0", label="Ariadne (simulated operator)")
        bottom.bar(x, [r["collisions_mean"] for r in rows], yerr=[r["collisions_sd"] for r in rows], capsize=4,
                   color="#dd8452", label="Ariadne")
        if report["scene"] == "maze2d":
            paper = [PAPER_MAZE.get(r["method"]) for r in rows]
            top.scatter([i for i, p in zip(x, paper) if p], [p[1] for p in paper if p], color="black", marker="_",
                        s=400, zorder=3, label="the paper's Table 1")
            bottom.scatter([i for i, p in zip(x, paper) if p], [p[0] for p in paper if p], color="black",
                           marker="_", s=400, zorder=3, label="the paper's Table 1")
        top.set_title(title)
        top.set_ylabel("time to the goal, s")
        bottom.set_ylabel("collisions per trial")
        bottom.set_ylim(bottom=0)
        for ax in (top, bottom):
            ax.set_xticks(list(x))
            ax.set_xticklabels(labels, fontsize=8)
            ax.grid(axis="y", alpha=0.3)
        top.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plots.py: wrote {out} ({len(reports)} panels)")


def main(argv):
    if len(argv) < 4 or argv[1] != "table1":
        fail("usage: plots.py table1 OUT.png RESULTS.json [RESULTS.json ...]")
    table1(argv[2], argv[3:])


if __name__ == "__main__":
    main(sys.argv)
