"""cyclictest's histogram output (`cyclictest -q -h N`), read by timing_report.py and soak.py."""
import math
import re


def read_histogram(path):
    """(bins, overflow, max_us, total): bins [(µs, count)] in file order, the count beyond the
    histogram, the maximum latency and the sample count (the bins' sum when the file has no
    total)."""
    bins, overflow, maximum, total = [], 0, math.nan, None
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"^(\d+)\s+(\d+)\s*$", line)
            if m:
                bins.append((int(m.group(1)), int(m.group(2))))
            m = re.match(r"# Histogram Overflows:\s+(\d+)", line)
            if m:
                overflow = int(m.group(1))
            m = re.match(r"# Max Latencies:\s+(\d+)", line)
            if m:
                maximum = float(m.group(1))
            m = re.match(r"# Total:\s+(\d+)", line)
            if m:
                total = int(m.group(1))
    if total is None:
        total = sum(c for _, c in bins) + overflow
    return bins, overflow, maximum, total
