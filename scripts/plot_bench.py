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
fingerpaint_<sequence>.png. Figures go into RESULTS_DIR unless --out is
given.
"""
import csv
import json
import os
import sys


def fail(message):
    sys.exit(f"error: {message}")


def read_curves(path):
    try:
        with open(path) as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"{path}: {e}")
    if not rows or "eps_mm" not in rows[0]:
        fail(f"{path}: not a curves.csv (eps_mm,average,worst_case,joints)")
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def plot_convergence(results, variant, out, plt):
    path = os.path.join(results, variant, "convergence.csv")
    try:
        with open(path) as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"{path}: {e}")
    if not rows or "generation" not in rows[0]:
        fail(f"{path}: not a convergence.csv (generation,under_<t>mm...)")
    generations = [int(r["generation"]) for r in rows]
    fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
    for key in rows[0]:
        if key == "generation":
            continue
        label = "ε = " + key.replace("under_", "").replace("mm", " mm")
        ax.plot(generations, [float(r[key]) for r in rows], label=label)
    ax.set_xlabel("generation")
    ax.set_ylabel("proportion of frames: mean joint error < ε")
    ax.set_xlim(1, max(generations))
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.set_title("SYNTHETIC, convergence", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    p = os.path.join(out, "synthetic_convergence.png")
    fig.savefig(p)
    plt.close(fig)
    return p


def plot_fingerpaint(results, out, plt):
    path = os.path.join(results, "curves.csv")
    try:
        with open(path) as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"{path}: {e}")
    if not rows or "frames_above" not in rows[0]:
        fail(f"{path}: not a fingerpaint curves.csv")
    curves = {}
    for r in rows:
        c = curves.setdefault(r["sequence"], {}).setdefault(r["subject"],
                                                           ([], []))
        c[0].append(float(r["threshold"]))
        c[1].append(float(r["frames_above"]))
    written = []
    for sequence, subjects in curves.items():
        fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
        for subject, (t, share) in subjects.items():
            ax.plot(t, share, label=subject)
        ax.set_xlabel("average label accuracy threshold")
        ax.set_ylabel("proportion of frames above")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
        ax.set_title(f"FINGERPAINT, {sequence}", fontsize=9)
        ax.legend(fontsize=7)
        fig.tight_layout()
        p = os.path.join(out, f"fingerpaint_{sequence}.png")
        fig.savefig(p)
        plt.close(fig)
        written.append(p)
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
    if kind not in ("synthetic", "fingerpaint"):
        fail(f"{summary_path}: not a handtrack-bench synthetic or fingerpaint "
             "result")
    out = out or results
    os.makedirs(out, exist_ok=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if kind == "fingerpaint":
        plot_fingerpaint(results, out, plt)
        return

    variants = [v["variant"] for v in summary["variants"]]
    curves = {v: read_curves(os.path.join(results, v, "curves.csv"))
              for v in variants}
    titles = {"average": "frames: mean joint error < ε",
              "worst_case": "frames: largest joint error < ε",
              "joints": "joints: error < ε"}
    written = []
    for key, title in titles.items():
        fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
        for v in variants:
            ax.plot(curves[v]["eps_mm"], curves[v][key], label=v)
        ax.set_xlabel("ε (mm)")
        ax.set_ylabel("proportion")
        ax.set_xlim(0, 100)
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
        ax.set_title(f"SYNTHETIC, {title}", fontsize=9)
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = os.path.join(out, f"synthetic_{key}.png")
        fig.savefig(path)
        plt.close(fig)
        written.append(path)
    for v in summary["variants"]:
        if "convergence" in v:
            written.append(plot_convergence(results, v["variant"], out, plt))
    print("wrote " + ", ".join(written))


if __name__ == "__main__":
    main(sys.argv)
