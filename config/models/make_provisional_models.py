#!/usr/bin/env python3
"""Writes the PROVISIONAL model files config/models/hard_drive.yaml and
config/models/sliding_object_1dof.yaml (deterministic: same files every time).

Synthetic, not from recordings: hand-designed generating HMMs over the shipped feature
extraction (4 signals x 2 bits = 256 CFN symbols, THMS eq. 3; each state prefers one pattern of
quantisation levels of |f_h|, |f_e|, |x_m|, |x_m'| and spreads the rest of its mass by level
distance) are sampled with `teleassist hmm sample` (200 sequences per task, length 40 +- 8) and
the classifiers are trained from those sequences with `teleassist hmm train` (states 3 4,
3 restarts, 50 iterations, seed 1). The feature thresholds are those of the shipped configs'
comments. They let the shipped configs run end to end until `teleassist train` produces real
models from recordings.
Usage: python3 config/models/make_provisional_models.py build/classifier_service/teleassist
"""
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SIGNALS = ["human_force_norm", "environment_force_norm", "master_position_norm",
           "master_velocity_norm"]
G, BITS, D = 4, 2, 4
M = 1 << (BITS * D)


def emission(pattern, sharpness=1.6):
    row = []
    for s in range(M):
        levels = [(s >> (BITS * d)) & 3 for d in range(D)]
        dist = sum(abs(a - b) for a, b in zip(levels, pattern))
        row.append(math.exp(-sharpness * dist))
    total = sum(row)
    return [v / total for v in row]


def fmt(v):
    return "[" + ", ".join(f"{x:.17g}" for x in v) + "]"


# Per task: three states, each a preferred level pattern (f_h, f_e, x_m, x_m').
PATTERNS = {
    # pull / push against the rack guide: large f_h and f_e, moving
    "transportation": [(2, 2, 1, 2), (3, 3, 2, 2), (2, 2, 2, 1)],
    # align precisely: small forces, hardly moving
    "positioning": [(1, 1, 1, 0), (1, 2, 1, 0), (0, 1, 1, 1)],
    # carry in free space: moderate f_h, no contact force, fast
    "carrying": [(1, 0, 2, 3), (2, 0, 3, 3), (1, 0, 2, 2)],
}
TRANSITION = [[0.8, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.1, 0.8]]


def classifier(assistance, tasks, shift=0):
    out = [f"  - assistance: {assistance}", "    models:"]
    for task in tasks:
        out += [f"      - task: {task}", "        states: 3", f"        symbols: {M}",
                "        initial: [0.5, 0.25, 0.25]", "        transition:"]
        out += [f"          - {fmt(r)}" for r in TRANSITION]
        out.append("        emission:")
        for p in PATTERNS[task]:
            # Under an assistance the operator needs less force: shift f_h one level down.
            q = (max(p[0] - shift, 0),) + tuple(p[1:])
            out.append(f"          - {fmt(emission(q))}")
        out.append("        window: {median: 40, stddev: 8}")
    return out


def train(tool, work, name, assistance, tasks, shift):
    """Samples the generating models and trains one classifier; returns its YAML lines."""
    gen = os.path.join(work, f"{name}-{assistance}-generator.yaml")
    with open(gen, "w", encoding="utf-8") as f:
        f.write("format: teleassist-models/1\nclassifiers:\n")
        f.write("\n".join(classifier("any", tasks, shift)) + "\n")
    args = []
    for seed, task in enumerate(tasks, start=1):
        seq = os.path.join(work, f"{name}-{assistance}-{task}.txt")
        with open(seq, "w", encoding="utf-8") as out:
            subprocess.run([tool, "hmm", "sample", "--models", gen, "--task", task, "--count",
                            "200", "--length-median", "40", "--length-stddev", "8", "--seed",
                            str(seed)], stdout=out, check=True)
        args.append(f"{task}={seq}")
    trained = os.path.join(work, f"{name}-{assistance}-trained.yaml")
    subprocess.run([tool, "hmm", "train", "--sequences", *args, "--symbols", str(M), "--states",
                    "3", "4", "--restarts", "3", "--iterations", "50", "--seed", "1",
                    "--assistance", assistance, "--out", trained],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    with open(trained, encoding="utf-8") as f:
        text = f.read()
    return text[text.index("classifiers:\n") + len("classifiers:\n"):].rstrip("\n").split("\n")


def write(name, thresholds, hysteresis, classifiers, purpose):
    lines = [
        f"# PROVISIONAL model file for config/{name}: {purpose}.",
        "# Synthetic, NOT from recordings: trained by `teleassist hmm train` on sequences drawn by",
        "# `teleassist hmm sample` from hand-designed generating HMMs. Regenerate with",
        "#   python3 config/models/make_provisional_models.py build/classifier_service/teleassist",
        "# (docs/classifier_service.md). Replace with `teleassist train` output from recordings.",
        "format: teleassist-models/1",
        "features:",
        f"  signals: [{', '.join(SIGNALS)}]",
        f"  subranges: {G}",
        "  thresholds:",
    ]
    lines += [f"    - {fmt(t)}" for t in thresholds]
    lines.append(f"  hysteresis: {fmt(hysteresis)}")
    lines.append("classifiers:")
    for c in classifiers:
        lines += c
    with open(os.path.join(HERE, name), "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: make_provisional_models.py PATH/TO/teleassist")
    tool = sys.argv[1]
    with tempfile.TemporaryDirectory() as work:
        hd_tasks = ["transportation", "positioning", "carrying"]
        write("hard_drive.yaml",
              [[2.0, 6.0, 12.0], [1.0, 5.0, 15.0], [0.05, 0.15, 0.3], [0.02, 0.08, 0.2]],
              [0.1, 0.1, 0.001, 0.001],
              [train(tool, work, "hard_drive", "any", hd_tasks, 0)],
              "pooled classifier, tasks transportation, positioning, carrying (idle from the "
              "grasp state)")
        # OIR §3: one axis, static friction 0.5 * 3 kg * g = 14.7 N; thresholds scaled to it.
        # Under static friction compensation (the positioning assistance) the operator needs
        # less force: the generating patterns have |f_h| one level lower.
        so_tasks = ["transportation", "positioning"]
        write("sliding_object_1dof.yaml",
              [[3.0, 10.0, 20.0], [2.0, 8.0, 16.0], [0.02, 0.06, 0.12], [0.01, 0.05, 0.15]],
              [0.1, 0.1, 0.001, 0.001],
              [train(tool, work, "sliding_object", "none", so_tasks, 0),
               train(tool, work, "sliding_object", "positioning", so_tasks, 1)],
              "per_assistance classifiers for none and positioning (static friction "
              "compensation, OIR §3)")


if __name__ == "__main__":
    main()
