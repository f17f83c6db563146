#!/usr/bin/python3
"""Plots of Ariadne's results, from the files the tools write (docs/results.md and
docs/operations.md show them).

  scripts/plots.py table1   OUT.png RESULTS.json [RESULTS.json ...]
  scripts/plots.py rtt      OUT.png LINKTEST.json [LINKTEST.json ...]
  scripts/plots.py capacity OUT.png CAPACITY_DIR
  scripts/plots.py lateness OUT.png LOOP_DIR

table1: one panel per experiment JSON (ariadne-experiment --json): each method's mean time
with its standard deviation as error bars, and its collisions per trial (mean and sd), beside
the paper's Table 1 figures for the maze when the scene is maze2d.
rtt: the round trips' distribution (ariadne-linktest --json, rtt_us.bins) of each run as the
share slower than each time (log-log, so the tail shows), labelled by transport, sessions and rate.
capacity: scripts/bench_capacity.sh's folder (build/capacity): round-trip p99 and the server's
CPU per pose against sessions at 1 kHz, UDP and DDS, with the 2 ms bound and the ceiling the
kernel's own cost per datagram allows.
lateness: scripts/bench_loop.sh's folder (build/loop): the 1 kHz loop's wake-up lateness beside
cyclictest's, measured at the same time, as the share later than each time (log-log).
Exit 2 for bad input (a file that is not what the plot needs names the file and what is
missing), 1 when matplotlib is missing.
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


def pyplot():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plots.py: matplotlib is missing (scripts/setup.sh installs Debian's python3-matplotlib;"
              " run this with /usr/bin/python3)", file=sys.stderr)
        sys.exit(1)
    return plt


def read_json(path, keys):
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{path}: {e}")
    if not isinstance(data, dict):
        fail(f"{path}: not a JSON object")
    for key in keys:
        if key not in data:
            fail(f"{path}: no '{key}'")
    return data


def cumulative(bins, path, field):
    """[(upper edge us, count)] as (edges, share of samples above each edge): the tail shows."""
    if not isinstance(bins, list) or not bins:
        fail(f"{path}: '{field}' is empty or not a list of [upper edge, count]")
    total, edges, shares = 0, [], []
    for b in bins:
        if not (isinstance(b, list) and len(b) == 2 and all(isinstance(v, (int, float)) for v in b)):
            fail(f"{path}: '{field}' holds {b!r}, not [upper edge, count]")
        total += b[1]
    seen = 0
    for edge, n in bins[:-1]:  # the last bin holds the maximum: nothing lies above it
        seen += n
        edges.append(edge)
        shares.append((total - seen) / total)
    return edges, shares


def tails(out, curves, xlabel, ylabel):
    """[(label, (edges, shares))] as step curves on log-log axes, into OUT."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, (edges, shares) in curves:
        ax.step(edges, shares, where="post", label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plots.py: wrote {out} ({len(curves)} curves)")


def rtt(out, paths):
    runs = [read_json(p, ("transport", "clients", "rate_hz", "rtt_us")) for p in paths]
    curves = []
    for path, r in zip(paths, runs):
        if "bins" not in r["rtt_us"]:
            fail(f"{path}: rtt_us has no 'bins' (a linktest from before they were reported)")
        label = f"{r['transport']}, {r['clients']} sessions at {r['rate_hz']:g} Hz"
        applied = r.get("impairment", {}).get("applied") if isinstance(r.get("impairment"), dict) else None
        if applied:
            label += f" ({applied})"
        curves.append((label,
                       cumulative(r["rtt_us"]["bins"], path, "rtt_us.bins")))
    tails(out, curves, "round trip, µs (pose sent → answer received)", "share of answered poses slower than that")


def capacity(out, folder):
    import glob
    import os
    floor = read_json(os.path.join(folder, "floor.json"), ("ceiling_sessions_1khz",))
    series = {}
    for t in ("udp", "dds"):
        runs = [read_json(p, ("clients", "rtt_us", "loss", "passed")) for p in glob.glob(os.path.join(folder, f"{t}-*.json"))]
        for j in runs:
            if not isinstance(j["rtt_us"], dict) or "p99" not in j["rtt_us"]:
                fail(f"{folder}: a {t} run's rtt_us has no 'p99'")
        series[t] = sorted(runs, key=lambda j: j["clients"])
    if not series["udp"] and not series["dds"]:
        fail(f"{folder}: no udp-N.json or dds-N.json runs (scripts/bench_capacity.sh writes them)")
    plt = pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True)
    for t, runs in series.items():
        if not runs:
            continue
        n = [j["clients"] for j in runs]
        top.plot(n, [j["rtt_us"]["p99"] for j in runs], marker="o", label=f"{t} p99")
        for j in runs:
            if not j["passed"]:
                top.scatter([j["clients"]], [j["rtt_us"]["p99"]], marker="x", color="red", zorder=3)
        per = [(j["clients"], j.get("server_cpu_us_per_pose")) for j in runs if j.get("server_cpu_us_per_pose")]
        if per:
            bottom.plot([a for a, _ in per], [b for _, b in per], marker="o", label=f"{t} server")
    ceiling = floor["ceiling_sessions_1khz"].get("server_batched")
    for ax in (top, bottom):
        if ceiling:
            ax.axvline(ceiling, color="gray", linestyle="--", label="kernel floor's ceiling")
        ax.grid(alpha=0.3)
    top.axhline(2000, color="black", linestyle=":", label="2 ms")
    top.set_yscale("log")
    top.set_ylabel("round trip p99, µs")
    top.set_title("one planning server, sessions at 1 kHz (x: a requirement missed)")
    bottom.set_ylabel("server CPU per pose, µs")
    bottom.set_xlabel("sessions")
    top.legend(fontsize=8)
    bottom.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plots.py: wrote {out}")


def lateness(out, folder):
    import os
    loop_path, cyclic_path = os.path.join(folder, "loop.json"), os.path.join(folder, "cyclic.txt")
    loop = read_json(loop_path, ("lateness_bins_us", "ticks"))
    loop_curve = cumulative(loop["lateness_bins_us"], loop_path, "lateness_bins_us")
    bins = []
    try:
        with open(cyclic_path, encoding="utf-8") as f:
            for line in f:
                parts = line.split()
                if len(parts) == 2 and parts[0].isdigit() and parts[1].isdigit() and int(parts[1]):
                    bins.append([int(parts[0]) + 1, int(parts[1])])  # 1 us bins, upper edge as the loop's
    except OSError as e:
        fail(f"{cyclic_path}: {e}")
    cyclic_curve = cumulative(bins, cyclic_path, "histogram (cyclictest -h)")
    tails(out, [("cyclictest (the operating system's floor)", cyclic_curve),
                (f"Ariadne's 1 kHz loop ({loop['ticks']} ticks)", loop_curve)],
          "wake-up lateness, µs", "share of wake-ups later than that")


def table1(out, paths):
    reports = [load(p) for p in paths]  # bad input first: exit 2 whether or not matplotlib is there
    plt = pyplot()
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


USAGE = ("usage: plots.py table1 OUT.png RESULTS.json...| rtt OUT.png LINKTEST.json... | "
         "capacity OUT.png CAPACITY_DIR | lateness OUT.png LOOP_DIR")


def main(argv):
    if len(argv) < 4:
        fail(USAGE)
    kind, out, inputs = argv[1], argv[2], argv[3:]
    if kind == "table1":
        table1(out, inputs)
    elif kind == "rtt":
        rtt(out, inputs)
    elif kind in ("capacity", "lateness") and len(inputs) == 1:
        (capacity if kind == "capacity" else lateness)(out, inputs[0])
    else:
        fail(USAGE)


if __name__ == "__main__":
    main(sys.argv)
