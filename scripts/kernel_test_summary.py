#!/usr/bin/env python3
"""Checks the results the PREEMPT_RT VM of scripts/kernel_test.sh left in build/kernel/out and
writes build/kernel/summary.json. Prints the summary and one line per failed check; exits 0
when every check holds, else 1. Timing figures (wake-up latencies, overruns) are reported,
never checked: under TCG they are emulated."""
import argparse
import json
import re
import sys
from pathlib import Path


def read(out: Path, name: str, default: str = "") -> str:
    p = out / name
    return p.read_text(errors="replace").strip() if p.exists() else default


def exit_code(out: Path, step: str):
    text = read(out, f"{step}.rc")
    return int(text) if text.lstrip("-").isdigit() else None


def load_json(out: Path, name: str):
    try:
        return json.loads(read(out, name))
    except (json.JSONDecodeError, ValueError):
        return None


def gtest_counts(report):
    """passed/failed/skipped of a GoogleTest JSON report (--gtest_output=json)."""
    counts = {"passed": 0, "failed": 0, "skipped": 0, "tests": []}
    for suite in (report or {}).get("testsuites", []):
        for case in suite.get("testsuite", []):
            name = f"{suite['name']}.{case['name']}"
            if case.get("failures"):
                counts["failed"] += 1
                name += " FAILED"
            elif case.get("result") == "SKIPPED":
                counts["skipped"] += 1
                name += " SKIPPED"
            else:
                counts["passed"] += 1
            counts["tests"].append(name)
    return counts


def cyclictest(text: str):
    """Per thread min/avg/max in µs from `cyclictest -q` lines."""
    threads = []
    for m in re.finditer(r"T:\s*(\d+).*?Min:\s*(\d+).*?Avg:\s*(\d+).*?Max:\s*(\d+)", text):
        threads.append({"thread": int(m[1]), "min": int(m[2]), "avg": int(m[3]), "max": int(m[4])})
    return threads


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--summary", type=Path, required=True)
    ap.add_argument("--accel", default="tcg")
    ap.add_argument("--vm-seconds", type=int, default=0)
    ap.add_argument("--total-seconds", type=int, default=0)
    ap.add_argument("--qemu-exit", type=int, default=0)
    a = ap.parse_args()
    out = a.out
    failures = []

    def check(ok: bool, what: str):
        if not ok:
            failures.append(what)

    check((out / "guest_done.txt").exists(),
          f"the VM did not finish its steps (qemu exit {a.qemu_exit}; see build/kernel/console.log)")

    # Kernel.
    version = read(out, "uname_v.txt")
    realtime = read(out, "realtime.txt")
    check("PREEMPT_RT" in version, f"uname -v has no PREEMPT_RT: '{version}'")
    check(realtime == "1", f"/sys/kernel/realtime is '{realtime}', expected 1")

    # SocketCAN tests.
    check(exit_code(out, "interfaces") == 0,
          "creating vcan0, vcan1 and the short-queue vcantxq failed (interfaces.txt)")
    tests = gtest_counts(load_json(out, "socketcan.json"))
    check(exit_code(out, "socketcan") == 0, "the SocketCAN tests failed (socketcan.txt)")
    check(tests["passed"] > 0 and tests["failed"] == 0 and tests["skipped"] == 0,
          f"SocketCAN tests: {tests['passed']} passed, {tests['failed']} failed, "
          f"{tests['skipped']} skipped (expected 0 failed, 0 skipped)")

    # HIL trial.
    rt = load_json(out, "rt.json") or {}
    classifier = load_json(out, "classifier.json") or {}
    hil_out = read(out, "hil.out")
    rt_err = read(out, "rt.err")
    finished = "FINISHED" in hil_out and "scenario sliding_object_1dof, finished" in hil_out
    check(exit_code(out, "hil") == 0 and finished,
          "the HIL trial did not finish within its time-out (hil.out, hil.err)")
    rt_rc = exit_code(out, "rt")
    refused = "RT set-up failed" in rt_err
    check(rt_rc == 0 and not refused and "warning" not in rt_err,
          f"teleassist-rt --rt-policy enforce exited {rt_rc}: {rt_err.splitlines()[:3]}")
    check(rt.get("allocations_after_start") == 0,
          f"allocations_after_start {rt.get('allocations_after_start')}, expected 0")
    check(rt.get("drives_enabled") == 2, f"drives_enabled {rt.get('drives_enabled')}, expected 2")
    check(rt.get("labels_accepted", 0) > 0, "no labels accepted by teleassist-rt")
    check(rt.get("safe_stop_cause") == "none",
          f"teleassist-rt safe-stopped: {rt.get('safe_stop_cause')}")
    check(exit_code(out, "classifier") == 0 and classifier.get("labels_published", 0) > 0,
          "teleassist-classifier published no labels or failed (classifier.err)")

    # candump capture.
    capture = [l for l in read(out, "candump-vcan0.log").splitlines() if l.strip()]
    decoded = [l for l in read(out, "decode.txt").splitlines() if l.strip()]
    unknown = sum("UNKNOWN" in l for l in decoded)
    malformed = sum("MALFORMED" in l for l in decoded)
    check(exit_code(out, "decode") == 0, f"teleassist can decode failed: {read(out, 'decode.err')}")
    check(len(capture) >= 100, f"candump captured only {len(capture)} frames on vcan0")
    check(len(decoded) == len(capture),
          f"{len(decoded)} decoded lines for {len(capture)} captured frames")
    check(unknown == 0 and malformed == 0, f"{unknown} unknown and {malformed} malformed frames")

    # Wake-up latency (reported).
    threads = cyclictest(read(out, "cyclictest.txt"))
    check(exit_code(out, "cyclictest") == 0 and threads, "cyclictest did not run (cyclictest.txt)")

    summary = {
        "kernel": {"release": read(out, "uname_r.txt"), "version": version,
                   "preempt_rt": "PREEMPT_RT" in version and realtime == "1",
                   "cpus": read(out, "nproc.txt"), "accel": a.accel},
        "socketcan_tests": {k: tests[k] for k in ("passed", "failed", "skipped")},
        "socketcan_test_names": tests["tests"],
        "hil": {
            "trial_finished": finished,
            "cycles": rt.get("cycles"),
            "overruns": rt.get("overruns"),
            "max_consecutive_overruns": rt.get("max_consecutive_overruns"),
            "overrun_limit_events": rt.get("overrun_limit_events"),
            "labels_received": rt.get("labels_received"),
            "labels_accepted": rt.get("labels_accepted"),
            "labels_rejected": rt.get("labels_rejected"),
            "labels_published": classifier.get("labels_published"),
            "events_sent": rt.get("events_sent"),
            "event_to_label_us": rt.get("event_to_label_us"),
            "allocations_after_start": rt.get("allocations_after_start"),
            "drives_enabled": rt.get("drives_enabled"),
            "safe_stop_cause": rt.get("safe_stop_cause"),
        },
        "rt_policy": "enforce ok" if rt_rc == 0 and not refused else f"enforce failed ({rt_rc})",
        "candump": {"frames": len(capture), "decoded": len(decoded), "unknown": unknown,
                    "malformed": malformed},
        "wakeup_us": {"note": f"{a.accel}: emulated timing, reported only",
                      "cyclictest": threads,
                      "teleassist_rt": rt.get("wake_latency_us")},
        "run_seconds": {"vm": a.vm_seconds, "total": a.total_seconds},
        "failures": failures,
        "ok": not failures,
    }
    a.summary.write_text(json.dumps(summary, indent=2) + "\n")

    k, t, h, c, w = (summary["kernel"], summary["socketcan_tests"], summary["hil"],
                     summary["candump"], summary["wakeup_us"])
    print(f"kernel:          {k['release']} {k['version']} (realtime={realtime}, {a.accel})")
    print(f"socketcan tests: {t['passed']} passed, {t['failed']} failed, {t['skipped']} skipped")
    print(f"hil trial:       {'finished' if finished else 'NOT finished'}, {h['cycles']} cycles, "
          f"{h['overruns']} overruns (max {h['max_consecutive_overruns']} in a row), "
          f"labels {h['labels_received']} received / {h['labels_accepted']} accepted, "
          f"allocations after start {h['allocations_after_start']}, "
          f"safe stop {h['safe_stop_cause']}")
    print(f"rt_policy:       {summary['rt_policy']}")
    print(f"candump:         {c['frames']} frames, {c['decoded']} decoded, {c['unknown']} unknown, "
          f"{c['malformed']} malformed")
    cyc = ", ".join(f"T{x['thread']} avg {x['avg']} max {x['max']}" for x in threads) or "none"
    wl = w["teleassist_rt"] or {}
    print(f"wake-up (µs):    cyclictest {cyc}; teleassist-rt p50 {wl.get('p50')} "
          f"p99 {wl.get('p99')} max {wl.get('max')} ({w['note']})")
    print(f"run time:        VM {a.vm_seconds} s, total {a.total_seconds} s; "
          f"summary in {a.summary}")
    for f in failures:
        print(f"FAIL: {f}")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
