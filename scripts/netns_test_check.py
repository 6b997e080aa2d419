#!/usr/bin/env python3
"""Checks the results of scripts/netns_test.sh in build/netns and writes build/netns/summary.json.

The recording (teleassist-rt --record, one row per cycle, time_s since the first cycle) is
placed on the script's clock by its end: the last row is the end of the RT loop, which the
script sees as the process exit (teardown of a few ms, quick stop 20 ms, comes after it).
Timing figures are reported; the checks are the label gate's logic (labels before the cut,
none fresh and assistance none once the timeout passed during the cut, labels after it) and
that nothing stopped."""
import argparse
import csv
import json
import sys
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", type=Path, required=True)
    ap.add_argument("--rt-exit", type=int, required=True)
    ap.add_argument("--classifier-exit", type=int, required=True)
    ap.add_argument("--hil-alive", type=int, required=True)
    ap.add_argument("--classifier-alive", type=int, required=True)
    ap.add_argument("--cut-start", type=float, required=True)
    ap.add_argument("--cut-end", type=float, required=True)
    ap.add_argument("--rt-exit-time", type=float, required=True)
    ap.add_argument("--label-timeout", type=float, required=True)
    ap.add_argument("--total-seconds", type=int, default=0)
    a = ap.parse_args()
    d = a.dir
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)

    def load(name):
        try:
            return json.loads((d / name).read_text())
        except (OSError, ValueError):
            return {}

    rt = load("rt.json")
    classifier = load("classifier.json")
    check(a.rt_exit == 0, f"teleassist-rt exited {a.rt_exit} (build/netns/rt.err)")
    check(a.hil_alive == 1, "teleassist-hil stopped during the run (build/netns/hil.err)")
    check(a.classifier_alive == 1, "teleassist-classifier stopped during the run (classifier.err)")
    check(a.classifier_exit == 0, f"teleassist-classifier exited {a.classifier_exit} on SIGTERM")
    check(rt.get("event_stream_transport") == "dds", "the event stream did not go over DDS")
    check(rt.get("safe_stop_cause") == "none", f"safe stop: {rt.get('safe_stop_cause')}")
    check(rt.get("overrun_limit_events", 1) == 0,
          f"the overrun limit was reached ({rt.get('overrun_limit_events')} times): the RT "
          "loop did not keep its period")
    check(rt.get("allocations_after_start") == 0,
          f"allocations_after_start {rt.get('allocations_after_start')}")

    rows = []
    try:
        with open(d / "rt.csv", newline="") as f:
            lines = [l for l in f if not l.startswith("#")]
        rows = list(csv.DictReader(lines))
    except OSError:
        check(False, "no recording build/netns/rt.csv")
    fresh_before = fresh_after = 0
    fell_s = resumed_s = None
    none_while_stale = True
    stale_rows = 0
    if rows:
        end = float(rows[-1]["time_s"])
        offset = a.rt_exit_time - end  # script clock of time_s = 0
        cut0 = a.cut_start - offset
        cut1 = a.cut_end - offset
        for r in rows:
            t = float(r["time_s"])
            fresh = r["label_status"] == "fresh"
            if t < cut0:
                fresh_before += fresh
            elif t <= cut1:
                if not fresh:
                    if fell_s is None:
                        fell_s = t - cut0
                    stale_rows += 1
                    none_while_stale &= r["assistance"] == "none"
            else:
                if fresh and resumed_s is None:
                    resumed_s = t - cut1
                fresh_after += fresh
        check(fresh_before > 0, "no fresh label before the cut")
        check(fell_s is not None, "the labels stayed fresh through the 2 s cut")
        if fell_s is not None:
            # The gate's timeout after the last label, which left before the cut; 1 s margin
            # for the anchoring of the recording and labels already on the wire.
            check(fell_s <= a.label_timeout + 1.0,
                  f"labels went stale {fell_s:.3f} s into the cut (timeout {a.label_timeout} s)")
        check(none_while_stale, "the assistance was not none while no fresh label was there")
        check(fresh_after > 0, "no fresh label after the link returned")

    summary = {
        "labels_accepted": rt.get("labels_accepted"),
        "labels_received": rt.get("labels_received"),
        "labels_rejected_by_reason": rt.get("labels_rejected_by_reason"),
        "labels_published": classifier.get("labels_published"),
        "event_to_label_us": rt.get("event_to_label_us"),
        "events_sent": rt.get("events_sent"),
        "events_received": classifier.get("events_received"),
        "cycles": rt.get("cycles"),
        "overruns": rt.get("overruns"),
        "max_consecutive_overruns": rt.get("max_consecutive_overruns"),
        "wake_latency_us": rt.get("wake_latency_us"),
        "cut": {"seconds": round(a.cut_end - a.cut_start, 3),
                "fresh_label_cycles_before": fresh_before,
                "assistance_none_after_s": None if fell_s is None else round(fell_s, 3),
                "stale_cycles_during": stale_rows,
                "labels_resumed_after_s": None if resumed_s is None else round(resumed_s, 3),
                "fresh_label_cycles_after": fresh_after},
        "safe_stop_cause": rt.get("safe_stop_cause"),
        "run_seconds": a.total_seconds,
        "failures": failures,
        "ok": not failures,
    }
    (d / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    e2l = summary["event_to_label_us"] or {}
    c = summary["cut"]
    print(f"labels:        {summary['labels_accepted']} accepted of {summary['labels_received']} "
          f"received over the veth; event-to-label p50 {e2l.get('p50')} p99 {e2l.get('p99')} "
          f"max {e2l.get('max')} µs")
    print(f"link cut:      {c['seconds']} s; fresh-label cycles before {c['fresh_label_cycles_before']}, "
          f"assistance none {c['assistance_none_after_s']} s into the cut "
          f"(timeout {a.label_timeout} s), labels resumed {c['labels_resumed_after_s']} s after "
          f"it, fresh-label cycles after {c['fresh_label_cycles_after']}")
    print(f"rt loop:       {summary['cycles']} cycles, {summary['overruns']} overruns (max "
          f"{summary['max_consecutive_overruns']} in a row), safe stop {summary['safe_stop_cause']}")
    print(f"run time:      {a.total_seconds} s; summary in {d / 'summary.json'}")
    for f in failures:
        print(f"FAIL: {f}")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
