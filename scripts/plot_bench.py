#!/usr/bin/env python3
"""Figures from handtrack-bench results folders (matplotlib, Debian's
python3-matplotlib).

Usage: plot_bench.py RESULTS_DIR [--out DIR]

For a `handtrack-bench synthetic` folder: the share of frames whose mean
joint error is below eps ("average"), whose largest joint error is below
eps ("worst case") and of all joints below eps, one curve per variant, as
in the paper's Fig. 9: synthetic_average.png, synthetic_worst_case.png,
synthetic_joints.png; for an `--ablate convergence` run also the share of
frames under each threshold per generation (Fig. 9 d):
synthetic_convergence.png. For a `handtrack-bench fingerpaint` folder: per
sequence type, the share of frames whose average label accuracy exceeds
each threshold, one curve per subject, as in the paper's Fig. 10:
fingerpaint_<sequence>.png. For a `handtrack-bench dataset` folder: the
share of frames whose largest joint error is below eps, one curve per
variant (as given, fitted offsets): dataset_max_error.png, and each
joint's mean error: dataset_per_joint.png. Figures go into RESULTS_DIR
unless --out is given.
"""
import csv
import json
import os
import sys


def fail(message):
    sys.exit(f"error: {message}")


def read_rows(path, key, what):
    """Rows of a CSV that must have column `key`, or exits naming the file."""
    try:
        with open(path) as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"{path}: {e}")
    if not rows or key not in rows[0]:
        fail(f"{path}: not a {what}")
    return rows


def line_plot(plt, series, xlabel, ylabel, xlim, title, path):
    """One figure of (x, y, label) series on a [0, 1] proportion axis."""
    fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
    for x, y, label in series:
        ax.plot(x, y, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_xlim(*xlim)
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def read_curves(path):
    rows = read_rows(path, "eps_mm",
                     "curves.csv (eps_mm,average,worst_case,joints)")
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def plot_convergence(results, variant, out, plt):
    path = os.path.join(results, variant, "convergence.csv")
    rows = read_rows(path, "generation",
                     "convergence.csv (generation,under_<t>mm...)")
    generations = [int(r["generation"]) for r in rows]
    series = [(generations, [float(r[key]) for r in rows],
               "ε = " + key.replace("under_", "").replace("mm", " mm"))
              for key in rows[0] if key != "generation"]
    return line_plot(plt, series, "generation",
                     "proportion of frames: mean joint error < ε",
                     (1, max(generations)), "SYNTHETIC, convergence",
                     os.path.join(out, "synthetic_convergence.png"))


def plot_fingerpaint(results, out, plt):
    rows = read_rows(os.path.join(results, "curves.csv"), "frames_above",
                     "fingerpaint curves.csv")
    curves = {}
    for r in rows:
        c = curves.setdefault(r["sequence"], {}).setdefault(r["subject"],
                                                           ([], []))
        c[0].append(float(r["threshold"]))
        c[1].append(float(r["frames_above"]))
    written = []
    for sequence, subjects in curves.items():
        series = [(t, share, subject)
                  for subject, (t, share) in subjects.items()]
        written.append(line_plot(
            plt, series, "average label accuracy threshold",
            "proportion of frames above", (0, 1), f"FINGERPAINT, {sequence}",
            os.path.join(out, f"fingerpaint_{sequence}.png")))
    print("wrote " + ", ".join(written))


def plot_dataset(results, summary, out, plt):
    config = summary.get("config", {})
    scored = config.get('scored_in', config.get('convention', ''))
    name = f"{config.get('dataset', '')} ({scored} joints)"
    rows = read_rows(os.path.join(results, "curves.csv"), "eps_mm",
                     "dataset curves.csv")
    variants = [v["variant"] for v in summary["variants"]]
    eps = [float(r["eps_mm"]) for r in rows]
    series = [(eps, [float(r["max_below_" + v]) for r in rows], v)
              for v in variants]
    written = [line_plot(plt, series, "ε (mm)", "proportion of frames",
                         (0, 80), f"{name}: largest joint error < ε",
                         os.path.join(out, "dataset_max_error.png"))]
    joints = read_rows(os.path.join(results, "per_joint.csv"), "joint",
                       "dataset per_joint.csv")
    fig, ax = plt.subplots(figsize=(max(5, 0.25 * len(joints)), 4), dpi=120)
    width = 0.8 / len(variants)
    for k, v in enumerate(variants):
        ax.bar([i + k * width for i in range(len(joints))],
               [float(r["mean_mm_" + v]) for r in joints], width, label=v)
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(joints))])
    ax.set_xticklabels([r["joint"] for r in joints], rotation=90, fontsize=6)
    ax.set_ylabel("mean error (mm)")
    ax.set_title(f"{name}: per-joint error", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = os.path.join(out, "dataset_per_joint.png")
    fig.savefig(path)
    plt.close(fig)
    written.append(path)
    print("wrote " + ", ".join(written))


def main(argv):
    args = [a for a in argv[1:]]
    out = None
    if "--out" in args:
        i = args.index("--out")
        out = args[i + 1]
        del args[i:i + 2]
    if len(args) != 1:
        sys.exit(__doc__)
    results = args[0]
    summary_path = os.path.join(results, "results.json")
    try:
        with open(summary_path) as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{summary_path}: {e}")
    kind = summary.get("benchmark")
    if kind not in ("synthetic", "fingerpaint", "dataset"):
        fail(f"{summary_path}: not a handtrack-bench synthetic, fingerpaint "
             "or dataset result")
    out = out or results
    os.makedirs(out, exist_ok=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if kind == "fingerpaint":
        plot_fingerpaint(results, out, plt)
        return
    if kind == "dataset":
        plot_dataset(results, summary, out, plt)
        return

    variants = [v["variant"] for v in summary["variants"]]
    curves = {v: read_curves(os.path.join(results, v, "curves.csv"))
              for v in variants}
    titles = {"average": "frames: mean joint error < ε",
              "worst_case": "frames: largest joint error < ε",
              "joints": "joints: error < ε"}
    written = []
    for key, title in titles.items():
        series = [(curves[v]["eps_mm"], curves[v][key], v) for v in variants]
        written.append(line_plot(plt, series, "ε (mm)", "proportion", (0, 100),
                                 f"SYNTHETIC, {title}",
                                 os.path.join(out, f"synthetic_{key}.png")))
    for v in summary["variants"]:
        if "convergence" in v:
            written.append(plot_convergence(results, v["variant"], out, plt))
    print("wrote " + ", ".join(written))


if __name__ == "__main__":
    main(sys.argv)
