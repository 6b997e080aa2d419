#!/usr/bin/env python3
"""Plots of a teleassist evaluation report (docs/evaluation.md), headless (Agg backend).

Usage: plot_report.py --report OUT/report.json --out OUT [--timeline OUT/timeline.csv
                      [--timeline-name NAME]]

Writes into OUT:
  rates.png             classification rates, classical vs correction vs AGR Table 1 (std bars)
  intentions.png        per-intention recognition rates vs OIR §3 (when a group has segments)
  task_performance.png  TCT, MFH, MFE assisted vs unassisted (when either group is present)
  timeline.png          one trial like AGR Fig. 5 (with --timeline)

Exit status: 0 success, 2 bad input, 3 matplotlib missing.
Both report.json and timeline.csv are written by `teleassist report` / `teleassist eval`.
"""

import argparse
import csv
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as error:  # the one dependency of this script
    sys.stderr.write(
        f"plot_report.py: matplotlib is not available to {sys.executable} ({error}); "
        "install it with: apt-get install python3-matplotlib\n")
    sys.exit(3)

RATES = [("transportation", "CT"), ("positioning", "CP"), ("carrying", "CA"), ("all", "all"),
         ("carrying_during_constrained", "T4 not in\nT2/T3")]
TASKS = ["transportation", "positioning", "carrying"]
COLOURS = {"classical": "#4c72b0", "correction": "#dd8452", "AGR classical": "#9fb3d6",
           "AGR new": "#f0bd98", "OIR": "#b0b0b0", "assisted": "#55a868", "unassisted": "#c44e52"}


def fail(message):
    sys.stderr.write(f"plot_report.py: {message}\n")
    sys.exit(2)


def num(value):
    return float("nan") if value is None else float(value)


def bar_groups(ax, labels, series, ylabel, legend_columns=2):
    """series: list of (name, means, stds); one bar per series in each label group."""
    width = 0.8 / max(1, len(series))
    for k, (name, means, stds) in enumerate(series):
        xs = [i - 0.4 + width * (k + 0.5) for i in range(len(labels))]
        errs = [0.0 if math.isnan(s) else s for s in stds]
        ax.bar(xs, [0.0 if math.isnan(m) else m for m in means], width, yerr=errs, capsize=3,
               label=name, color=COLOURS.get(name))
    ax.set_xticks(range(len(labels)))
    ax.set_xticklabels(labels)
    ax.set_ylabel(ylabel)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize="small", ncol=legend_columns, loc="upper center")


def plot_rates(report, out):
    series = []
    for group in ("classical", "correction"):
        g = report.get(group)
        if g:
            series.append((group, [num(g[k]["mean"]) for k, _ in RATES],
                           [num(g[k]["std"]) for k, _ in RATES]))
    paper = report["paper"]["agr_table1"]
    series.append(("AGR classical", [paper["classical"][k]["mean"] for k, _ in RATES],
                   [paper["classical"][k]["std"] for k, _ in RATES]))
    series.append(("AGR new", [paper["correction"][k]["mean"] for k, _ in RATES],
                   [paper["correction"][k]["std"] for k, _ in RATES]))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    bar_groups(ax, [label for _, label in RATES], series, "classification rate CR [%]",
               legend_columns=len(series))
    ax.set_ylim(0, 125)
    ax.set_title(f"Classification rates, mean ± std over trials ({report['trials']} per group)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "rates.png"), dpi=120)
    plt.close(fig)


def plot_intentions(report, out):
    series = []
    for group in ("classical", "correction"):
        g = report.get(group)
        if g and g["intention"]["overall"]["segments"] > 0:
            series.append((group, [num(g["intention"][t]["rate_pct"]) for t in TASKS] +
                           [num(g["intention"]["overall"]["rate_pct"])], [0.0] * 4))
    if not series:
        return
    oir = report["paper"]["oir_intention_pct"]
    series.append(("OIR", [oir["transportation"], oir["positioning"], float("nan"),
                           oir["overall"]], [0.0] * 4))
    fig, ax = plt.subplots(figsize=(7, 4))
    bar_groups(ax, TASKS + ["overall"], series, "recognised intentions [%]",
               legend_columns=len(series))
    ax.set_ylim(0, 125)
    ax.set_title("Per-intention recognition (majority after the first 0.5 s)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "intentions.png"), dpi=120)
    plt.close(fig)


def plot_task_performance(report, out):
    groups = [g for g in ("assisted", "unassisted") if report.get(g)]
    if not groups:
        return
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.8))
    for ax, (key, title) in zip(axes, [("tct_s", "TCT [s]"), ("mfh_n", "MFH [N]"),
                                       ("mfe_n", "MFE [N]")]):
        series = []
        for g in groups:
            data = report[g]
            stats = [data[key]] + [data["per_task"][t][key] for t in TASKS]
            series.append((g, [num(s["mean"]) for s in stats], [num(s["std"]) for s in stats]))
        bar_groups(ax, ["whole", "CT", "CP", "CA"], series, title)
        ax.set_title(title)
    fig.suptitle("Task performance, mean ± std over trials (THMS §VI)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "task_performance.png"), dpi=120)
    plt.close(fig)


def plot_confusion(report, out):
    """confusion.png: per group, rows ground truth, columns label, shares of each row [%]."""
    recognition = report.get("recognition") or {}
    groups = [g for g in ("classical", "correction") if recognition.get(g)]
    if not groups:
        return
    columns = ["idle"] + TASKS + ["none"]
    fig, axes = plt.subplots(1, len(groups), figsize=(5.2 * len(groups), 4.2), squeeze=False)
    for ax, group in zip(axes[0], groups):
        matrix = recognition[group]["confusion"]
        rows = [t for t in ["idle"] + TASKS if sum(matrix[t].values()) > 0]
        shares = []
        for t in rows:
            total = sum(matrix[t].values())
            shares.append([100.0 * matrix[t][c] / total for c in columns])
        ax.imshow(shares, cmap="Blues", vmin=0, vmax=100)
        for i, row in enumerate(shares):
            for j, v in enumerate(row):
                ax.text(j, i, f"{v:.1f}", ha="center", va="center",
                        color="white" if v > 60 else "black", fontsize="small")
        ax.set_xticks(range(len(columns)))
        ax.set_xticklabels(columns, rotation=30)
        ax.set_yticks(range(len(rows)))
        ax.set_yticklabels(rows)
        ax.set_xlabel("label")
        ax.set_ylabel("ground truth")
        ax.set_title(f"{group} [% of the row]")
    fig.suptitle("Confusion matrix (samples outside the exclusion windows)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "confusion.png"), dpi=120)
    plt.close(fig)


def plot_timeline(path, name, out):
    columns = {k: [] for k in ("time_s", "ground_truth", "raw_label", "corrected_label", "dc",
                               "f_i_z_n", "a_i_norm_m_per_s2")}
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            missing = [k for k in columns if k not in (reader.fieldnames or [])]
            if missing:
                fail(f"{path}: expected the columns {', '.join(columns)}, missing {', '.join(missing)}")
            for line, row in enumerate(reader, start=2):
                for k in columns:
                    try:
                        columns[k].append(float(row[k]))
                    except (TypeError, ValueError):
                        fail(f"{path}:{line}: {k}: expected a number, got {row[k]!r}")
    except OSError as error:
        fail(f"{path}: {error.strerror}")
    if not columns["time_s"]:
        fail(f"{path}: expected at least one sample, got none")
    t = columns["time_s"]
    fig, axes = plt.subplots(4, 1, figsize=(10, 8), sharex=True,
                             gridspec_kw={"height_ratios": [2, 1, 1.5, 1.5]})
    axes[0].step(t, columns["ground_truth"], where="post", color="black", linewidth=2.5,
                 label="ground truth $T_j$")
    axes[0].step(t, columns["raw_label"], where="post", color=COLOURS["classical"],
                 label="raw $T(1)$")
    axes[0].step(t, columns["corrected_label"], where="post", color=COLOURS["correction"],
                 linestyle="--", label="corrected")
    axes[0].set_yticks([1, 2, 3, 4])
    axes[0].set_yticklabels(["T1 idle", "T2 CT", "T3 CP", "T4 CA"])
    axes[0].set_ylim(0.5, 4.5)
    axes[0].legend(fontsize="small", loc="upper right")
    axes[1].step(t, columns["dc"], where="post", color="#8172b2")
    axes[1].set_ylabel("DC")
    axes[1].set_ylim(-0.2, 1.2)
    axes[2].plot(t, columns["f_i_z_n"], color="#55a868", linewidth=0.8)
    axes[2].set_ylabel("$f_{i,z}$ [N]")
    axes[3].plot(t, columns["a_i_norm_m_per_s2"], color="#c44e52", linewidth=0.8)
    axes[3].set_ylabel("$|\\ddot{x}_i|$ [m/s²]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title(f"Timeline {name}" if name else "Timeline")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "timeline.png"), dpi=120)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--report", required=True, help="report.json")
    parser.add_argument("--out", required=True, help="directory for the PNG files")
    parser.add_argument("--timeline", help="timeline.csv of one trial")
    parser.add_argument("--timeline-name", default="", help="trial name for the title")
    args = parser.parse_args()
    try:
        with open(args.report) as f:
            report = json.load(f)
    except OSError as error:
        fail(f"{args.report}: {error.strerror}")
    except json.JSONDecodeError as error:
        fail(f"{args.report}:{error.lineno}:{error.colno}: expected JSON, {error.msg}")
    if not isinstance(report, dict) or report.get("format") != "teleassist-report/1":
        fail(f"{args.report}: expected a teleassist-report/1 document")
    if not os.path.isdir(args.out):
        fail(f"{args.out}: expected an existing directory")
    plot_rates(report, args.out)
    plot_intentions(report, args.out)
    plot_task_performance(report, args.out)
    plot_confusion(report, args.out)
    if args.timeline:
        plot_timeline(args.timeline, args.timeline_name, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
