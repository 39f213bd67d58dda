"""A note when `--threads` asks for cores that other work holds.

torch's OpenMP threads spin while they wait for each other, so a run with more threads than
the machine has free cores is slower than one with fewer: on 2 cores beside one busy process,
2 threads ran SAC-sized updates at 189/s against 549/s with 1 (benchmarks/thread_wait.py,
benchmarks/README.md). What else runs is read from /proc/stat over a quarter of a second, just
before training starts (the load average would still count a `pip install` that just ended).
It only advises; it never changes the setting.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

PROC_STAT = Path("/proc/stat")
SAMPLE_SECONDS = 0.25


def _cpu_times() -> tuple[int, int] | None:
    """(idle + iowait, total) jiffies over all cores, or None off Linux."""
    try:
        fields = PROC_STAT.read_text().splitlines()[0].split()[1:]
    except (OSError, IndexError):
        return None
    values = [int(value) for value in fields]
    return values[3] + values[4], sum(values)


def busy_cores(sample_seconds: float = SAMPLE_SECONDS) -> float | None:
    """How many cores' worth of work ran during the sample, or None where it cannot be read."""
    before = _cpu_times()
    time.sleep(sample_seconds)
    after = _cpu_times()
    if before is None or after is None or after[1] <= before[1]:
        return None
    idle = (after[0] - before[0]) / (after[1] - before[1])
    return (1.0 - idle) * (os.cpu_count() or 1)


def busy_machine_note(threads: int, busy: float | None, cores: int | None = None) -> str | None:
    """A one-line note if `threads` exceeds the cores that `busy` cores of other work leave."""
    if threads <= 1 or busy is None:
        return None
    cores = (os.cpu_count() or 1) if cores is None else cores
    free = max(1, round(cores - busy))
    if threads <= free:
        return None
    return (
        f"note: other work holds ~{busy:.1f} of this machine's {cores} cores; --threads "
        f"{threads} can run several times slower than --threads {free} beside it "
        f"(benchmarks/README.md, Threads)"
    )
