#!/usr/bin/env python3
"""The timing report of scripts/timing_report.sh (docs/timing.md), headless (Agg backend).

Usage: timing_report.py --dir OUT [--seconds S] [--privileged true|false]

Reads from OUT what timing_report.sh measured (cyclictest.txt, rt.json, classifier.json,
bench_ipc.txt, samples/*.txt) and writes into OUT:
  report.json          every figure (µs unless named otherwise), its reference and the ratios
  report.md            the same as tables
  histograms.png       log-scale latency histograms
  cdf_wakeup.png       teleassist-rt wake-up beside cyclictest
  cdf_event_label.png  event → label beside the plain DDS round trip, with the classifier's time
  cdf_rings.png        the shm ring beside a minimal SPSC ring and iceoryx; the wake-up modes
  ratios.png           every ratio with its target

Exit status: 0 success, 2 bad or missing input, 3 matplotlib missing.
"""

import argparse
import json
import math
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib"))
import cyclictest as cyclictest_histogram  # noqa: E402

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as error:
    sys.stderr.write(
        f"timing_report.py: matplotlib is not available to {sys.executable} ({error}); "
        "install it with: apt-get install python3-matplotlib\n")
    sys.exit(3)

COLOURS = {"reference": "#9a9a9a", "teleassist": "#4c72b0", "third": "#dd8452",
           "fourth": "#55a868"}


def fail(message):
    sys.stderr.write(f"timing_report.py: {message}\n")
    sys.exit(2)


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as error:
        fail(f"{path}: {error}")


class Distribution:
    """Latency samples as (upper edge µs, count) bins, or exact values (count 1 each)."""

    def __init__(self, name, bins):
        self.name = name
        self.bins = sorted((float(u), int(c)) for u, c in bins if c > 0)
        self.count = sum(c for _, c in self.bins)

    @staticmethod
    def from_values_ns(name, path):
        if not os.path.exists(path):
            return None
        with open(path, encoding="utf-8") as f:
            values = [int(line) / 1000.0 for line in f if line.strip()]
        return Distribution(name, [(v, 1) for v in values])

    def quantile(self, q):
        if self.count == 0:
            return math.nan
        rank = max(1, math.ceil(q * self.count))
        seen = 0
        for upper, c in self.bins:
            seen += c
            if seen >= rank:
                return upper
        return self.bins[-1][0]

    def summary(self):
        return {"samples": self.count, "p50": self.quantile(0.5), "p99": self.quantile(0.99),
                "max": self.bins[-1][0] if self.bins else math.nan}

    def cdf(self):
        xs, ys, seen = [], [], 0
        for upper, c in self.bins:
            seen += c
            xs.append(max(upper, 1e-3))
            ys.append(seen / self.count)
        return xs, ys

    def values(self):
        """Representative values for a histogram (each bin's upper edge, count times)."""
        return [max(u, 1e-3) for u, _ in self.bins], [c for _, c in self.bins]


def cyclictest(path):
    bins, overflow, maximum, _ = cyclictest_histogram.read_histogram(path)
    if not bins:
        fail(f"{path}: no cyclictest histogram (was cyclictest run with -h?)")
    if overflow:
        bins.append((maximum, overflow))
    # cyclictest's bin k holds latencies in [k, k+1) µs: its upper edge is k + 1 (at most max).
    return Distribution("cyclictest", [(min(k + 1, maximum), c) for k, c in bins])


def from_rt_bins(name, histogram):
    if not histogram or "bins" not in histogram:
        return Distribution(name, [])
    return Distribution(name, [(upper, count) for _, upper, count in histogram["bins"]])


def bench_ipc(path):
    rows = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"^(teleassist shm ring|minimal SPSC ring|iceoryx \(C binding\))\s+"
                         r"([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+(\d+)", line)
            if m:
                rows[m.group(1)] = {"p50": float(m.group(2)), "p99": float(m.group(3)),
                                    "max": float(m.group(4)), "mrecords_per_s": float(m.group(5)),
                                    "lost": int(m.group(6))}
            m = re.match(r"^(ring, reader sleeps 500 us|ring, reader futex wake|"
                         r"ring, spin 50 us \+ futex)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+"
                         r"([\d.]+)\s+([\d.]+)\s+(\d+)", line)
            if m:
                rows[m.group(1).strip()] = {
                    "p50": float(m.group(2)), "p99": float(m.group(3)), "max": float(m.group(4)),
                    "push_ns_mean": float(m.group(5)), "push_ns_p99": float(m.group(6)),
                    "wakeups": int(m.group(7))}
            m = re.match(r"^Cyclone DDS ping-pong RTT\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)", line)
            if m:
                rows["dds_rtt"] = {"p50": float(m.group(1)), "p99": float(m.group(2)),
                                   "max": float(m.group(3))}
    if "dds_rtt" not in rows or "teleassist shm ring" not in rows:
        fail(f"{path}: bench_ipc's table is incomplete")
    return rows


def ratio(a, b):
    return a / b if b and not math.isnan(a) and not math.isnan(b) else math.nan


def fmt(v, digits=1):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if isinstance(v, int):
        return str(v)
    return f"{v:.{digits}f}"


def plot_cdfs(path, title, series, xlabel="latency (µs, log scale)"):
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for dist, colour, style in series:
        if dist is None or dist.count == 0:
            continue
        xs, ys = dist.cdf()
        ax.step(xs, ys, where="post", color=colour, linestyle=style,
                label=f"{dist.name} (n={dist.count})")
    ax.set_xscale("log")
    ax.set_ylim(0, 1.01)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("fraction ≤ x")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_histograms(path, dists):
    shown = [d for d in dists if d is not None and d.count > 0]
    fig, axes = plt.subplots(len(shown), 1, figsize=(7, 1.9 * len(shown)), sharex=True)
    if len(shown) == 1:
        axes = [axes]
    lo = min(min(v for v, _ in d.bins) for d in shown)
    hi = max(max(v for v, _ in d.bins) for d in shown)
    edges = [max(lo, 1e-2) * 0.9]
    while edges[-1] < hi * 1.1:
        edges.append(edges[-1] * 1.12)
    for ax, d in zip(axes, shown):
        xs, ws = d.values()
        ax.hist(xs, bins=edges, weights=ws, color=COLOURS["teleassist"], log=True)
        ax.set_xscale("log")
        ax.set_ylabel("count")
        ax.set_title(f"{d.name}: p50 {fmt(d.quantile(0.5))}, p99 {fmt(d.quantile(0.99))}, "
                     f"max {fmt(d.bins[-1][0])} µs", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[-1].set_xlabel("latency (µs, log scale)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_ratios(path, ratios):
    fig, ax = plt.subplots(figsize=(7.5, 0.5 * len(ratios) + 1.2))
    names = [r["name"] for r in ratios]
    values = [0.0 if math.isnan(r["value"]) else r["value"] for r in ratios]
    colours = [COLOURS["fourth"] if r.get("met") else COLOURS["third"] for r in ratios]
    ax.barh(range(len(ratios)), values, color=colours)
    for i, r in enumerate(ratios):
        if r.get("target") is not None:
            ax.plot([r["target"]] * 2, [i - 0.4, i + 0.4], color="black", linewidth=2)
        ax.text(values[i], i, f" {fmt(r['value'], 2)}", va="center", fontsize=8)
    ax.set_yticks(range(len(ratios)))
    ax.set_yticklabels(names, fontsize=8)
    ax.set_xscale("log")
    ax.set_xlabel("ratio (log scale); black bar = target; green = met")
    ax.invert_yaxis()
    ax.grid(True, axis="x", which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dir", required=True)
    parser.add_argument("--seconds", type=float, default=float("nan"))
    parser.add_argument("--privileged", default="true")
    args = parser.parse_args()
    d = args.dir
    for name in ("cyclictest.txt", "rt.json", "classifier.json", "bench_ipc.txt"):
        if not os.path.exists(os.path.join(d, name)):
            fail(f"{os.path.join(d, name)} missing (run scripts/timing_report.sh)")

    ct = cyclictest(os.path.join(d, "cyclictest.txt"))
    rt = read_json(os.path.join(d, "rt.json"))
    cls = read_json(os.path.join(d, "classifier.json"))
    ipc = bench_ipc(os.path.join(d, "bench_ipc.txt"))
    samples = os.path.join(d, "samples")
    wake = from_rt_bins("teleassist-rt wake-up", rt.get("wake_latency_us"))
    compute = from_rt_bins("teleassist-rt compute", rt.get("compute_us"))
    e2l = from_rt_bins("event → label arrival", rt.get("event_to_label_us"))
    e2l_applied = from_rt_bins("event → label applied", rt.get("event_to_label_applied_us"))
    transit = from_rt_bins("label DDS write → arrival", rt.get("label_write_to_arrival_us"))
    dds = Distribution.from_values_ns("plain DDS round trip", os.path.join(samples, "dds_rtt.txt"))
    ring = Distribution.from_values_ns("teleassist shm ring", os.path.join(samples, "shm_ring.txt"))
    minimal = Distribution.from_values_ns("minimal SPSC ring",
                                          os.path.join(samples, "minimal_ring.txt"))
    iceoryx = Distribution.from_values_ns("iceoryx", os.path.join(samples, "iceoryx.txt"))
    wake_modes = [Distribution.from_values_ns(label, os.path.join(samples, f"wake_{key}.txt"))
                  for key, label in (("sleep_500us", "reader sleeps 500 µs (before)"),
                                     ("futex", "futex wake-up (now)"),
                                     ("spin_50us_futex", "spin 50 µs, then futex"))]

    ct_s, wake_s, e2l_s = ct.summary(), wake.summary(), e2l.summary()
    dds_s = dds.summary() if dds else ipc["dds_rtt"]
    ring_row = ipc["teleassist shm ring"]
    minimal_row = ipc.get("minimal SPSC ring")
    ratios = [
        {"name": "rt wake-up p99 / cyclictest p99", "value": ratio(wake_s["p99"], ct_s["p99"]),
         "target": 1.05, "lower_is_better": True},
        {"name": "event→label p50 / DDS RTT p50", "value": ratio(e2l_s["p50"], dds_s["p50"]),
         "target": None, "lower_is_better": True},
        {"name": "event→label p50 / 150 µs", "value": ratio(e2l_s["p50"], 150.0),
         "target": 1.0, "lower_is_better": True},
        {"name": "event→label p99 / 1 ms", "value": ratio(e2l_s["p99"], 1000.0), "target": 1.0,
         "lower_is_better": True},
        {"name": "shm ring p50 / minimal ring p50",
         "value": ratio(ring_row["p50"], minimal_row["p50"]) if minimal_row else math.nan,
         "target": None, "lower_is_better": True},
        {"name": "shm ring throughput / iceoryx",
         "value": ratio(ring_row["mrecords_per_s"], ipc["iceoryx (C binding)"]["mrecords_per_s"])
         if "iceoryx (C binding)" in ipc else math.nan, "target": None,
         "lower_is_better": False},
    ]
    for r in ratios:
        if r["target"] is not None and not math.isnan(r["value"]):
            r["met"] = r["value"] <= r["target"] if r["lower_is_better"] else \
                r["value"] >= r["target"]

    classifier = {k: cls.get(k) for k in ("classify_us", "score_us", "publish_us",
                                          "event_age_at_pop_us")}
    report = {
        "seconds": args.seconds,
        "privileged": args.privileged == "true",
        "cyclictest_us": ct_s,
        "rt_wake_up_us": wake_s,
        "rt_compute_us": compute.summary(),
        "rt_overruns": rt.get("overruns"),
        "rt_cycles": rt.get("cycles"),
        "rt_allocations_after_start": rt.get("allocations_after_start"),
        "event_to_label_arrival_us": e2l_s,
        "event_to_label_applied_us": e2l_applied.summary(),
        "label_write_to_arrival_us": transit.summary(),
        "labels_accepted": rt.get("labels_accepted"),
        "classifier_us": classifier,
        "dds_round_trip_us": dds_s,
        "rings": {k: v for k, v in ipc.items() if k != "dds_rtt"},
        "ratios": ratios,
    }
    with open(os.path.join(d, "report.json"), "w", encoding="utf-8") as f:
        json.dump(report, f, indent=2, allow_nan=True)
        f.write("\n")

    lines = [f"# teleassist timing report ({fmt(args.seconds, 0)} s runs)", ""]
    if not report["privileged"]:
        lines += ["**Not root: cyclictest and teleassist-rt ran without SCHED_FIFO/mlockall; "
                  "these are the figures of ordinary processes.**", ""]
    lines += ["## Latency beside its reference (µs)", "",
              "| figure | samples | p50 | p99 | max |", "|---|---|---|---|---|"]

    def row(name, s):
        lines.append(f"| {name} | {s.get('samples', '—')} | {fmt(s['p50'])} | {fmt(s['p99'])} | "
                     f"{fmt(s['max'])} |")

    row("cyclictest wake-up (reference)", ct_s)
    row("teleassist-rt wake-up", wake_s)
    row("teleassist-rt compute", report["rt_compute_us"])
    row("plain DDS round trip (reference)", dds_s)
    row("event → label arrival", e2l_s)
    row("event → label applied in the cycle", report["event_to_label_applied_us"])
    row("label DDS write (classifier) → arrival (teleassist-rt)",
        report["label_write_to_arrival_us"])
    for key, name in (("event_age_at_pop_us", "classifier: event sample time → popped"),
                      ("score_us", "classifier: popped → label computed"),
                      ("publish_us", "classifier: label DDS write"),
                      ("classify_us", "classifier: popped → published")):
        if classifier.get(key):
            row(name, dict(classifier[key], samples="—"))
    lines += ["", f"teleassist-rt: {rt.get('cycles')} cycles, {rt.get('overruns')} overruns, "
              f"allocations after start {rt.get('allocations_after_start')}, labels accepted "
              f"{rt.get('labels_accepted')}.", "",
              "## Rings between two processes (µs, one way; receiver busy-polls)", "",
              "| transport | p50 | p99 | max | M records/s | lost |", "|---|---|---|---|---|---|"]
    for key in ("teleassist shm ring", "minimal SPSC ring", "iceoryx (C binding)"):
        if key in ipc:
            r = ipc[key]
            lines.append(f"| {key} | {fmt(r['p50'], 2)} | {fmt(r['p99'], 2)} | {fmt(r['max'], 2)} "
                         f"| {fmt(r['mrecords_per_s'], 2)} | {r['lost']} |")
    lines += ["", "## The classifier's wait for the next event (µs, one way; sender SCHED_FIFO)",
              "", "| reader wait | p50 | p99 | max | push ns mean | push ns p99 | wake-ups |",
              "|---|---|---|---|---|---|---|"]
    for key, r in ipc.items():
        if key.startswith("ring, "):
            lines.append(f"| {key[6:]} | {fmt(r['p50'], 2)} | {fmt(r['p99'], 2)} | "
                         f"{fmt(r['max'], 2)} | {fmt(r['push_ns_mean'])} | "
                         f"{fmt(r['push_ns_p99'])} | {r['wakeups']} |")
    lines += ["", "## Ratios", "", "| ratio | value | target |", "|---|---|---|"]
    for r in ratios:
        target = "—" if r["target"] is None else \
            (f"≤ {r['target']}" if r["lower_is_better"] else f"≥ {r['target']}")
        met = "" if "met" not in r else (" (met)" if r["met"] else " (not met)")
        lines.append(f"| {r['name']} | {fmt(r['value'], 2)} | {target}{met} |")
    lines += ["", "Plots: histograms.png, cdf_wakeup.png, cdf_event_label.png, cdf_rings.png, "
              "ratios.png.", ""]
    with open(os.path.join(d, "report.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(lines))

    plot_histograms(os.path.join(d, "histograms.png"), [ct, wake, compute, e2l, dds])
    plot_cdfs(os.path.join(d, "cdf_wakeup.png"), "Wake-up latency: teleassist-rt vs cyclictest",
              [(ct, COLOURS["reference"], "-"), (wake, COLOURS["teleassist"], "-")])
    plot_cdfs(os.path.join(d, "cdf_event_label.png"),
              "Event → label vs a plain DDS round trip",
              [(dds, COLOURS["reference"], "-"), (e2l, COLOURS["teleassist"], "-"),
               (e2l_applied, COLOURS["teleassist"], ":")])
    plot_cdfs(os.path.join(d, "cdf_rings.png"), "Rings and the classifier's wake-up (one way)",
              [(minimal, COLOURS["reference"], "-"), (ring, COLOURS["teleassist"], "-"),
               (iceoryx, COLOURS["third"], "-"), (wake_modes[0], COLOURS["third"], ":"),
               (wake_modes[1], COLOURS["teleassist"], ":"),
               (wake_modes[2], COLOURS["fourth"], ":")])
    plot_ratios(os.path.join(d, "ratios.png"), ratios)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
