#!/usr/bin/env python3
"""The endurance run of scripts/soak.sh (docs/timing.md "Endurance").

Runs teleassist-hil (the scenario plant of the 1-DOF configuration, looping), teleassist-rt and
teleassist-classifier on shm buses and a shm event stream of this run only, with cyclictest
beside them for the machine's own late share, and injects faults on a schedule, one per
window, in turn:

  classifier  SIGKILL of teleassist-classifier, restarted 2 s later
  drive       drive fault (EMCY 0x2310) on every drive; the recovery resets it
  jr3         the JR3s go silent, talk again 1.5 s later; then recovery
  bus-off     the first shm bus goes bus-off, error-active again 1.5 s later; then recovery

It checks (each a line of the report; any failure exits 1):

  rss.*             resident set size of every process flat after warm-up: the median of the
                    last 5 samples at most 1 MiB above the median of the first 5 after warm-up
  telemetry_dropped teleassist-rt's telemetry ring never overflowed
  event_gaps        no event dropped by teleassist-rt (ring full) and no sequence gap seen by
                    a classifier that ran to its end (a SIGKILLed one leaves no statistics:
                    its gaps are inside the kills)
  allocations       teleassist-rt's allocations after start 0
  overruns          teleassist-rt's late cycles at most twice cyclictest's late share of the
                    same run (samples at least one period late) times teleassist-rt's cycles,
                    plus three standard deviations of that count, plus one; cyclictest runs on
                    the CPU that teleassist-rt's RT thread is pinned to (the last one allowed)
  fault.N           every drive/jr3/bus-off fault: its cause (drive_fault/drive_emcy,
                    stale_sensor, bus_off) shows within 3 s with the robot stopped, and an
                    accepted recovery follows before any later stop; every classifier kill:
                    labels accepted again after the restart
  every_stop_recovered  each safe stop, whatever its cause, recovered before the next one
Stops not caused by an injection (a stall of the loaded machine tripping a limit) are listed in
the report, not counted as failures: what the run asserts is the schedule's faults.
Recovery requests (teleassist-hil --inject recover@T) come every 2.5 s, as from an operator who
asks again while the robot is stopped.

Writes OUT/report.md, OUT/report.json, OUT/samples.csv and every process's log.
"""
import argparse
import json
import math
import os
import re
import signal
import statistics
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib"))
import cyclictest as cyclictest_histogram  # noqa: E402

MIB = 1024 * 1024
RSS_GROWTH_LIMIT = 1 * MIB
PERIOD_US = 1000.0
FAULT_KINDS = ("classifier", "drive", "jr3", "bus-off")
STOP_KINDS = ("drive", "jr3", "bus-off")


def fail(msg):
    print(f"soak: {msg}", file=sys.stderr)
    sys.exit(2)


# ---- the schedule ------------------------------------------------------------------------------


def window_s(seconds):
    return 12.0 if seconds <= 120 else 30.0


def warmup_s(seconds):
    return 8.0 if seconds <= 120 else 60.0


def schedule(seconds):
    """[(t, kind)] of the faults: windows of window_s after the warm-up, the last one ending at
    least one window before the end of teleassist-rt's run."""
    w = window_s(seconds)
    t = warmup_s(seconds)
    faults = []
    i = 0
    while t + w <= seconds:
        faults.append((t, FAULT_KINDS[i % len(FAULT_KINDS)]))
        t += w
        i += 1
    return faults


RECOVERY_EVERY_S = 2.5
DETECT_S = 3.0  # a fault's cause must show within this long of its injection
END_GRACE_S = 2 * RECOVERY_EVERY_S


def hil_injections(faults, bus, seconds):
    """teleassist-hil --inject arguments for the node/bus faults and the operator's recovery
    requests: one every RECOVERY_EVERY_S for the whole run, like an operator who asks again
    while the robot is stopped (a request while running is `not_stopped`, a no-op)."""
    args = []
    for t, kind in faults:
        if kind == "drive":
            args += [f"drive-fault@{t:.3f}"]
        elif kind == "jr3":
            args += [f"jr3-silence@{t:.3f}", f"jr3-resume@{t + 1.5:.3f}"]
        elif kind == "bus-off":
            # Longer than the drives' heartbeat timeout (1 s here): the controller also sees a
            # heartbeat loss, which the recovery's fault reset clears.
            args += [f"bus-off:{bus}@{t:.3f}", f"bus-restart:{bus}@{t + 1.5:.3f}"]
    # Offset by half a period, so that no request coincides with an injection (whole seconds).
    t = RECOVERY_EVERY_S / 2
    while t < seconds + 10:
        args.append(f"recover@{t:.3f}")
        t += RECOVERY_EVERY_S
    return [x for a in args for x in ("--inject", a)]


# ---- the checks (pure functions of what was measured; soak.py --self-test runs them) ----------


def rss_check(samples, warmup):
    """samples: [(t_s, rss_bytes)] of one process instance. (ok, growth, detail)."""
    after = [r for t, r in samples if t >= warmup]
    if len(after) < 10:
        return True, None, f"{len(after)} samples after warm-up: too short to judge (not counted)"
    first = statistics.median(after[:5])
    last = statistics.median(after[-5:])
    growth = last - first
    return (growth <= RSS_GROWTH_LIMIT, growth,
            f"{first / MIB:.2f} MiB → {last / MIB:.2f} MiB ({growth / 1024:+.0f} KiB, limit "
            f"{RSS_GROWTH_LIMIT // 1024} KiB)")


def cyclictest_late(histogram, overflow, samples, period_us=PERIOD_US):
    """Share of cyclictest samples at least one period late (bins: {µs: count})."""
    late = overflow + sum(c for us, c in histogram.items() if us >= period_us)
    return late / samples if samples else math.nan


def overrun_check(rt_overruns, rt_cycles, machine_late_share):
    expected = 2.0 * machine_late_share * rt_cycles
    allowed = expected + 3.0 * math.sqrt(expected) + 1.0
    return (rt_overruns <= allowed, allowed,
            f"{rt_overruns} late cycles of {rt_cycles} ({100.0 * rt_overruns / max(rt_cycles, 1):.4f} %); "
            f"cyclictest late share {100.0 * machine_late_share:.4f} % → allowed {allowed:.1f}")


def fault_windows(faults, end_s):
    out = []
    for i, (t, kind) in enumerate(faults):
        out.append((t, faults[i + 1][0] if i + 1 < len(faults) else end_s, kind))
    return out


EXPECTED_CAUSES = {"drive": {"drive_fault", "drive_emcy"}, "jr3": {"stale_sensor"},
                   "bus-off": {"bus_off"}}


def order(entry):
    """Stops and recoveries in the order teleassist-rt decided them: by time, then by cycle
    (entries may carry it third). Lines read in one go share a time, and teleassist-rt may
    print a stop before the recovery of an earlier cycle."""
    return (entry[0], entry[2] if len(entry) > 2 else 0)


def stop_fault_check(t0, kind, stops, causes, recoveries):
    """stops: [(t, first cause[, cycle])] latched; causes: [(t, {cause})] from the latch, the
    "causes seen since" and the "refused (still present: …)" lines; recoveries: [(t, result[,
    cycle])]. The fault's cause shows within DETECT_S of t0 with the robot stopped (a new
    latch, or one already in force — a refusal naming the cause shows it too), and an
    `accepted` recovery follows before any later stop."""
    want = EXPECTED_CAUSES[kind]
    seen = [t for t, cs in causes if t0 <= t < t0 + DETECT_S and cs & want]
    if not seen:
        return False, f"no stop with {'/'.join(sorted(want))} within {DETECT_S:.0f} s"
    latched = [s[0] for s in stops if s[0] <= seen[0]]
    stop_t = latched[-1] if latched else seen[0]
    later = [s[0] for s in stops if s[0] > seen[0]]
    horizon = later[0] if later else math.inf
    ok = [r[0] for r in recoveries if seen[0] <= r[0] < horizon and r[1] == "accepted"]
    if not ok:
        return False, (f"{'/'.join(sorted(want))} seen at +{seen[0] - t0:.2f} s, never recovered")
    return True, (f"{'/'.join(sorted(want))} at +{seen[0] - t0:.2f} s (stop latched at "
                  f"{'+' if stop_t >= t0 else ''}{stop_t - t0:.2f} s), recovered at "
                  f"+{ok[0] - t0:.2f} s")


def every_stop_recovered(stops, recoveries, end_s):
    """Stops with no `accepted` recovery before the next stop (or the end). A stop in the last
    END_GRACE_S of the run has no request left to answer it and is not judged."""
    out = []
    stops = sorted(stops, key=order)
    for i, stop in enumerate(stops):
        if stop[0] >= end_s - END_GRACE_S:
            continue
        nxt = order(stops[i + 1]) if i + 1 < len(stops) else (math.inf, 0)
        if not any(order(stop) <= order(r) < nxt and r[1] == "accepted" for r in recoveries):
            out.append(stop[:2])
    return out


def classifier_fault_check(t0, t1, restart_t, accepted_series):
    """accepted_series: [(t, labels_accepted)]; labels accepted again after the restart."""
    before = [a for t, a in accepted_series if t <= restart_t]
    later = [(t, a) for t, a in accepted_series if restart_t < t < t1]
    if not before or not later:
        return False, "no statistics around the restart"
    base = before[-1]
    for t, a in later:
        if a > base:
            return True, f"killed, restarted at +{restart_t - t0:.1f} s, labels again at +{t - t0:.1f} s"
    return False, "no label accepted after the restart"


def unexplained_stops(stops, windows):
    """Stops not latched within DETECT_S of a drive/jr3/bus-off injection (reported)."""
    return [s[:2] for s in stops
            if not any(t0 <= s[0] < t0 + DETECT_S and k in STOP_KINDS for t0, _, k in windows)]


def parse_rt_log(lines):
    """teleassist-rt's stop and recovery lines [(t, text)] → stops [(t, first cause, cycle)],
    causes [(t, {cause})] (at the latch, seen since, and still present at a refused recovery)
    and recoveries [(t, result, cycle)]."""
    stops, causes, recoveries = [], [], []
    for t, line in lines:
        m = re.search(r"safe stop latched at cycle (\d+): first cause (\S+) .*causes at the latch (\S+)", line)
        if m:
            stops.append((t, m.group(2), int(m.group(1))))
            causes.append((t, set(m.group(3).split("|"))))
        m = re.search(r"causes seen since the stop at cycle \d+: (\S+)", line)
        if m:
            causes.append((t, set(m.group(1).split("|"))))
        m = re.search(r"recovery request at cycle (\d+): (\w+)", line)
        if m:
            recoveries.append((t, m.group(2), int(m.group(1))))
        m = re.search(r"refused \(still present: (\S+)\)", line)
        if m:
            causes.append((t, set(m.group(1).split("|"))))
    return stops, causes, recoveries


def self_test():
    """The checks must be able to fail: a leaking run, a late RT process, a fault that never
    stopped or never recovered."""
    flat = [(float(t), 50 * MIB + (t % 3) * 4096) for t in range(100)]
    leak = [(float(t), 50 * MIB + t * 20 * 1024) for t in range(100)]  # 20 KiB/s: 2 MiB
    assert rss_check(flat, 10)[0], "flat RSS flagged"
    assert not rss_check(leak, 10)[0], "leaking RSS not flagged"
    share = cyclictest_late({5: 9990, 1500: 10}, 0, 10000)
    assert abs(share - 0.001) < 1e-12
    assert overrun_check(20, 10000, share)[0], "RT at the machine's share flagged"
    assert not overrun_check(200, 10000, share)[0], "RT at 10x the machine's share passed"
    assert not overrun_check(5, 10000, 0.0)[0], "overruns on a machine without any passed"
    stops = [(12.0, "drive_fault")]
    causes = [(12.0, {"drive_fault", "drive_emcy"})]
    ok = [(13.0, "pending"), (13.1, "accepted"), (15.0, "not_stopped")]
    assert stop_fault_check(10, "drive", stops, causes, ok)[0]
    assert not stop_fault_check(10, "drive", stops, causes, [(13.0, "refused")])[0], "refused passed"
    assert not stop_fault_check(10, "drive", [], [], [])[0], "a fault without a stop passed"
    assert not stop_fault_check(10, "jr3", stops, causes, ok)[0], "the wrong cause passed"
    assert not stop_fault_check(10, "drive", [(9.0, "velocity")], causes, [(8.0, "accepted")])[0]
    # Already stopped (another cause) when the fault came: its cause seen, then recovered.
    assert stop_fault_check(10, "drive", [(9.0, "velocity")], [(9.0, {"velocity"})] + causes,
                            [(9.5, "refused"), (13.1, "accepted")])[0]
    assert every_stop_recovered(stops + [(20.0, "velocity")], ok, 60) == [(20.0, "velocity")]
    assert every_stop_recovered(stops + [(58.0, "velocity")], ok, 60) == []
    # Read in one go (one time): the stop of cycle 900 printed before the recovery of cycle 850.
    assert every_stop_recovered([(20.0, "x", 100), (21.0, "y", 900)],
                                [(21.0, "accepted", 850), (22.0, "accepted", 950)], 60) == []
    assert every_stop_recovered([(20.0, "x", 100), (21.0, "y", 900)],
                                [(21.0, "accepted", 950)], 60) == [(20.0, "x")]
    # Stopped with the fault's own cause just before it came (a stall): the refusal naming it
    # within the window shows it, then the recovery.
    log = [(9.8, "teleassist-rt: safe stop latched at cycle 9800: first cause stale_sensor "
                 "(index 0), causes at the latch stale_sensor"),
           (11.5, "teleassist-rt: recovery request at cycle 11500: refused (still present: "
                  "stale_sensor)"),
           (13.8, "teleassist-rt: recovery request at cycle 13800: accepted")]
    assert stop_fault_check(10, "jr3", *parse_rt_log(log))[0], "a refusal naming it not seen"
    assert not stop_fault_check(10, "jr3", *parse_rt_log([log[0], log[2]]))[0], \
        "an unseen fault passed"
    assert classifier_fault_check(0, 10, 3, [(2, 5), (3, 5), (6, 9)])[0]
    assert not classifier_fault_check(0, 10, 3, [(2, 5), (3, 5), (6, 5)])[0]
    assert unexplained_stops([(5.0, "x"), (12.0, "y"), (15.0, "z")],
                             [(10, 20, "drive")]) == [(5.0, "x"), (15.0, "z")]
    assert unexplained_stops([(12.0, "y")], [(10, 20, "classifier")]) == [(12.0, "y")]
    print("soak self-test: every check passes good data and flags bad data")


# ---- running it --------------------------------------------------------------------------------


def write_config(root, out, tag, domain, rt_cpu):
    with open(os.path.join(root, "config/sliding_object_1dof.yaml"), encoding="utf-8") as f:
        text = f.read()
    edits = [
        ("shm:teleassist-can0", f"shm:{tag}-0"), ("shm:teleassist-can1", f"shm:{tag}-1"),
        ("profile: dds/", f"profile: {root}/config/dds/"),
        ("models: models/", f"models: {root}/config/models/"),
        ("name: /teleassist-events", f"name: /{tag}-events"),
        ("domain_id: 0", f"domain_id: {domain}"),
        # A shared non-RT machine: a scheduling hiccup of teleassist-hil must not read as a dead
        # sensor or drive, nor a preempted RT thread as an overrun stop. The sensor's 0.2 s: the
        # second hour run had about 340 stale_sensor stops from stalls at 50 cycles, and three
        # JR3 silences came while one was in force. (The first hour run's reason for 50 — a
        # silent sensor let the admittance integrate the last force out of the workspace — is
        # gone: the admittance now holds on stale feedback.)
        ("stale_sensor_cycles: 10", "stale_sensor_cycles: 200"),
        ("stale_drive_cycles: 10", "stale_drive_cycles: 500"),
        ("max_consecutive_overruns: 10", "max_consecutive_overruns: 1000"),
        ("timeout_s: 0.5", "timeout_s: 1.0"),
        # The deadman travels over DDS, whose threads are ordinary ones: on a loaded machine a
        # delivery stalls beyond 0.1 s and reads as a released deadman.
        ("operator_input_lease_s: 0.1", "operator_input_lease_s: 1.0"),
        # The RT thread on the CPU that cyclictest measures (see rt_cpu in main).
        ("  cpu_affinity: []\n  lock_memory", f"  cpu_affinity: [{rt_cpu}]\n  lock_memory"),
    ]
    # Both drives: a stall of teleassist-hil or teleassist-rt shorter than 1 s is no heartbeat
    # loss (the bus-off, 1 s long, is caught by the controller's bus-state check).
    text = text.replace("heartbeat_timeout_s: 0.25", "heartbeat_timeout_s: 1.0")
    # And the start-up's SDO and JR3 command exchanges: a 100 ms stall of teleassist-hil (this
    # VM's scheduling slice when it is busy) timed out the first PDO-mapping SDO, and the drive
    # stayed unconfigured for the whole run. The netns and kernel tests relax them the same way.
    for old, new in (("sdo_timeout_s: 0.1", "sdo_timeout_s: 1.0"),
                     ("ack_timeout_s: 0.1", "ack_timeout_s: 1.0")):
        if old not in text:
            fail(f"config/sliding_object_1dof.yaml: expected '{old}' to edit")
        text = text.replace(old, new)
    for old, new in edits:
        if old not in text:
            fail(f"config/sliding_object_1dof.yaml: expected '{old}' to edit")
        text = text.replace(old, new, 1)
    path = os.path.join(out, "soak.yaml")
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    return path, text


def first_shm_bus(config_text):
    m = re.search(r"buses:\s*\n\s*-\s*\{?\s*name:\s*([A-Za-z0-9_]+)", config_text)
    if not m:
        m = re.search(r"buses:.*?name:\s*([A-Za-z0-9_]+)", config_text, re.S)
    if not m:
        fail("soak.yaml: no bus name under can.buses")
    return m.group(1)


def rss_bytes(pid):
    try:
        with open(f"/proc/{pid}/status", encoding="utf-8") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


class LineLog:
    """Copies a pipe to a file, stamping each line with the soak clock."""

    def __init__(self, stream, path, t0):
        self.lines = []
        self._t0 = t0
        self._file = open(path, "w", encoding="utf-8")
        self._thread = threading.Thread(target=self._run, args=(stream,), daemon=True)
        self._thread.start()

    def _run(self, stream):
        for raw in iter(stream.readline, b""):
            t = time.monotonic() - self._t0
            line = raw.decode("utf-8", "replace").rstrip("\n")
            self.lines.append((t, line))
            self._file.write(f"{t:9.3f} {line}\n")
            self._file.flush()

    def join(self):
        self._thread.join(timeout=5)
        self._file.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=int, default=3600)
    ap.add_argument("--out", default="build/soak")
    ap.add_argument("--build", default="build/default")
    ap.add_argument("--self-test", action="store_true")
    a = ap.parse_args()
    if a.self_test:
        self_test()
        return 0
    if a.seconds < 60:
        fail(f"--seconds: expected at least 60 (warm-up and one window of each fault), got {a.seconds}")
    root = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
    out = os.path.abspath(a.out)
    build = os.path.abspath(a.build)
    os.makedirs(out, exist_ok=True)
    tag = f"ta-soak-{os.getpid()}"
    domain = 1 + os.getpid() % 200
    # teleassist-rt's RT thread and cyclictest share one CPU, so that the machine's late share
    # is measured where the RT thread runs. Unpinned, each went where the scheduler put it, and
    # a VM's vCPUs are stalled by the host one at a time: a CI run at idle had teleassist-rt
    # late 2.8 times as often as cyclictest on the other vCPU (160 late cycles, allowed 147),
    # while their wake-up tails on one machine are alike (1.2 times at 1 ms, a run at load 8).
    rt_cpu = max(os.sched_getaffinity(0))
    config, config_text = write_config(root, out, tag, domain, rt_cpu)
    bus = first_shm_bus(config_text)
    models = os.path.join(root, "config/models/sliding_object_1dof.yaml")
    hil_bin = os.path.join(build, "hil_mocks/teleassist-hil")
    rt_bin = os.path.join(build, "rt_core/teleassist-rt")
    cls_bin = os.path.join(build, "classifier_service/teleassist-classifier")
    for b in (hil_bin, rt_bin, cls_bin):
        if not os.access(b, os.X_OK):
            fail(f"{b}: missing (soak.sh builds it)")
    seconds = a.seconds
    faults = schedule(seconds)
    rt_start = 1.0
    end_s = rt_start + seconds
    privileged = os.geteuid() == 0
    t0 = time.monotonic()

    def log(name):
        return open(os.path.join(out, name), "w", encoding="utf-8")

    procs = []
    cyclic = ["cyclictest", "-q", "-t", "1", "-a", str(rt_cpu), "-i", "1000", "-D", f"{seconds}s",
              "-h", "20000"]
    if privileged:
        cyclic += ["-m", "-p", "80"]
    ct = subprocess.Popen(cyclic, stdout=log("cyclictest.txt"), stderr=subprocess.STDOUT)
    procs.append(ct)
    # teleassist-hil is the robot's stand-in: with root it runs SCHED_FIFO below teleassist-rt
    # (runtime.priority) and above the classifier (ipc.classifier.priority), as on a HIL bench;
    # an ordinary process on a loaded machine misses its heartbeats.
    chrt = ["chrt", "-f", "60"] if privileged else []
    hil = subprocess.Popen([*chrt, hil_bin, "--config", config, "--loop", "--verbose", "--duration",
                            str(seconds + 15), *hil_injections(faults, bus, seconds)],
                           stdout=log("hil.log"), stderr=subprocess.STDOUT)
    procs.append(hil)
    classifiers = []  # [(pid, start_t, end_t or None, stats path, Popen)]

    def start_classifier():
        n = len(classifiers)
        stats = os.path.join(out, f"classifier{n}.json")
        p = subprocess.Popen([cls_bin, "--config", config, "--models", models, "--stats-json", stats],
                             stdout=log(f"classifier{n}.log"), stderr=subprocess.STDOUT)
        procs.append(p)
        classifiers.append({"proc": p, "start": time.monotonic() - t0, "end": None,
                            "stats": stats, "killed": False})

    start_classifier()
    time.sleep(max(0.0, rt_start - (time.monotonic() - t0)))
    rt_stats = os.path.join(out, "rt.json")
    rt = subprocess.Popen([rt_bin, "--config", config, "--rt-policy", "warn", "--duration",
                           str(seconds), "--stats-json", rt_stats],
                          stdout=log("rt.out"), stderr=subprocess.PIPE)
    procs.append(rt)
    rt_log = LineLog(rt.stderr, os.path.join(out, "rt.log"), t0)

    pending = [(t, k) for t, k in faults if k == "classifier"]
    restarts = {}
    rss = {"teleassist-hil": [], "teleassist-rt": []}
    accepted = []
    samples = open(os.path.join(out, "samples.csv"), "w", encoding="utf-8")
    samples.write("t_s,process,pid,rss_bytes,labels_accepted\n")
    next_sample = 1.0
    next_progress = 60.0
    try:
        while rt.poll() is None:
            now = time.monotonic() - t0
            if pending and now >= pending[0][0]:
                t, _ = pending.pop(0)
                c = classifiers[-1]
                c["proc"].send_signal(signal.SIGKILL)
                c["proc"].wait()
                c["end"] = now
                c["killed"] = True
                time.sleep(2.0)
                start_classifier()
                restarts[t] = time.monotonic() - t0
                continue
            if now >= next_sample:
                next_sample += 1.0
                s = read_json(rt_stats)
                la = s.get("labels_accepted") if s else None
                if la is not None:
                    accepted.append((now, la))
                for name, p in (("teleassist-hil", hil), ("teleassist-rt", rt)):
                    r = rss_bytes(p.pid)
                    if r is not None:
                        rss[name].append((now, r))
                        samples.write(f"{now:.3f},{name},{p.pid},{r},{la if la is not None else ''}\n")
                c = classifiers[-1]
                r = rss_bytes(c["proc"].pid)
                if r is not None:
                    c.setdefault("rss", []).append((now - c["start"], r))
                    samples.write(f"{now:.3f},teleassist-classifier,{c['proc'].pid},{r},\n")
                samples.flush()
            if now >= next_progress:
                next_progress += 60.0
                print(f"soak: {now:.0f} s of {end_s:.0f}", file=sys.stderr, flush=True)
            time.sleep(0.05)
    finally:
        rt.wait()
        rt_log.join()
        last = classifiers[-1]
        last["proc"].send_signal(signal.SIGTERM)
        try:
            last["proc"].wait(timeout=10)
        except subprocess.TimeoutExpired:
            last["proc"].kill()
        last["end"] = time.monotonic() - t0
        hil.send_signal(signal.SIGTERM)
        try:
            hil.wait(timeout=10)
        except subprocess.TimeoutExpired:
            hil.kill()
        ct.wait()
        samples.close()
        for p in procs:
            if p.poll() is None:
                p.kill()

    # ---- evaluate ------------------------------------------------------------------------------
    checks = []

    def check(name, ok, detail, value=None):
        checks.append({"name": name, "ok": bool(ok), "detail": detail, "value": value})

    rt_json = read_json(rt_stats) or {}
    check("rt_exit", rt.returncode == 0, f"teleassist-rt exit {rt.returncode}")
    check("rt_final_stats", rt_json.get("final") is True, "final statistics written" if rt_json.get("final") else "no final statistics")
    warm = warmup_s(seconds)
    for name, series in rss.items():
        ok, growth, detail = rss_check(series, warm)
        check(f"rss.{name}", ok, detail, growth)
    for i, c in enumerate(classifiers):
        ok, growth, detail = rss_check(c.get("rss", []), warm)
        check(f"rss.teleassist-classifier#{i}", ok, detail, growth)
    dropped = rt_json.get("telemetry_dropped")
    check("telemetry_dropped", dropped == 0, f"telemetry_dropped {dropped}", dropped)
    ev_dropped = rt_json.get("events_dropped")
    missed = {}
    for i, c in enumerate(classifiers):
        if not c["killed"]:
            cs = read_json(c["stats"])
            missed[i] = cs.get("events_missed") if cs else None
    gaps_ok = ev_dropped == 0 and all(m == 0 for m in missed.values()) and missed
    check("event_gaps", gaps_ok,
          f"events_sent {rt_json.get('events_sent')}, events_dropped {ev_dropped}; events_missed of "
          f"the classifiers that ran to their end: {missed} ({sum(c['killed'] for c in classifiers)} "
          "SIGKILLed)")
    alloc = rt_json.get("allocations_after_start")
    check("allocations", alloc == 0, f"allocations_after_start {alloc}", alloc)

    bins, overflow, ct_max, ct_samples = cyclictest_histogram.read_histogram(
        os.path.join(out, "cyclictest.txt"))
    histogram = dict(bins)
    share = cyclictest_late(histogram, overflow, ct_samples)
    if ct_samples == 0 or "cycles" not in rt_json:
        check("overruns", False, "no cyclictest histogram or no teleassist-rt cycles")
    else:
        ok, allowed, detail = overrun_check(rt_json["overruns"], rt_json["cycles"], share)
        check("overruns", ok, detail + f"; skipped periods {rt_json.get('skipped_periods')}, "
              f"longest run {rt_json.get('max_consecutive_overruns')}", rt_json["overruns"])

    stops, causes, recoveries = parse_rt_log(rt_log.lines)
    windows = fault_windows(faults, end_s)
    fault_rows = []
    for i, (w0, w1, kind) in enumerate(windows):
        if kind == "classifier":
            restart = restarts.get(w0)
            ok, detail = (classifier_fault_check(w0, w1, restart, accepted) if restart is not None
                          else (False, "never killed (the run ended early)"))
        else:
            ok, detail = stop_fault_check(w0, kind, stops, causes, recoveries)
        check(f"fault.{i}.{kind}", ok, f"at {w0:.0f} s: {detail}")
        fault_rows.append({"t_s": w0, "kind": kind, "ok": ok, "detail": detail})
    stuck = every_stop_recovered(stops, recoveries, end_s)
    check("every_stop_recovered", not stuck,
          f"{len(stops)} stops" + ("" if not stuck else "; not recovered: " +
                                   " ".join(f"{c}@{t:.1f}s" for t, c in stuck)))
    # Reported, not a failure: on a loaded non-RT machine a stall can trip a limit (the
    # schedule's faults are what the run asserts); each such stop must still recover (above).
    odd = unexplained_stops(stops, windows)

    load = os.getloadavg()
    result = {
        "seconds": seconds, "privileged": privileged, "load_average_at_end": load,
        "faults_injected": len(faults), "stops": len(stops),
        "other_stops": [{"t_s": t, "first_cause": c} for t, c in odd],
        "recoveries_accepted": sum(r[1] == "accepted" for r in recoveries),
        "classifier_instances": len(classifiers),
        "cyclictest": {"samples": ct_samples, "late_share": share, "max_us": ct_max, "cpu": rt_cpu},
        "rt": {k: rt_json.get(k) for k in (
            "cycles", "overruns", "skipped_periods", "max_consecutive_overruns",
            "allocations_after_start", "events_sent", "events_dropped", "labels_accepted",
            "labels_rejected", "telemetry_dropped", "event_to_label_us", "safe_stop_cycles")},
        "rt_wake_latency_us": {k: (rt_json.get("wake_latency_us") or {}).get(k) for k in ("p50", "p99", "max")},
        "checks": checks, "faults": fault_rows,
        "passed": all(c["ok"] for c in checks),
    }
    with open(os.path.join(out, "report.json"), "w", encoding="utf-8") as f:
        json.dump(result, f, indent=2)
    md = [f"# Soak: {seconds} s", "",
          f"{len(faults)} faults injected, {len(stops)} safe stops, "
          f"{result['recoveries_accepted']} recoveries accepted, {len(odd)} stops not caused by an "
          f"injection ({' '.join(f'{c}@{t:.0f}s' for t, c in odd) or 'none'}), {len(classifiers)} classifier "
          f"instances; {'SCHED_FIFO (root)' if privileged else 'ordinary processes (not root)'}; "
          f"load average at the end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}.", "",
          f"cyclictest: {ct_samples} samples, max {ct_max:.0f} µs, late share {100 * share:.4f} %. "
          f"teleassist-rt: {rt_json.get('cycles')} cycles, {rt_json.get('overruns')} late, wake-up "
          f"p50/p99/max {result['rt_wake_latency_us']['p50']}/{result['rt_wake_latency_us']['p99']}/"
          f"{result['rt_wake_latency_us']['max']} µs; event → label {rt_json.get('event_to_label_us')}.",
          "", "| check | result | detail |", "|---|---|---|"]
    md += [f"| {c['name']} | {'ok' if c['ok'] else '**FAILED**'} | {c['detail']} |" for c in checks]
    md += ["", f"**{'PASSED' if result['passed'] else 'FAILED'}**", ""]
    with open(os.path.join(out, "report.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(md))
    for c in checks:
        print(f"{'ok    ' if c['ok'] else 'FAILED'} {c['name']}: {c['detail']}")
    print(f"soak: {'PASSED' if result['passed'] else 'FAILED'} — {os.path.join(out, 'report.md')}")
    return 0 if result["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
