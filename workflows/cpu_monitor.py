"""The CPU time other processes use during a measurement, so that benchmarks on a shared
machine can drop the repetitions they disturbed (used by pyclaw_stoker.py and
benchmark_paths.py)."""

from __future__ import annotations

import os

CLK = os.sysconf("SC_CLK_TCK")


def busy_s() -> float:
    """CPU seconds all processes have used (/proc/stat: user, nice, system, irq, softirq,
    steal)."""
    with open("/proc/stat") as fh:
        v = [int(x) for x in fh.readline().split()[1:9]]
    return (v[0] + v[1] + v[2] + v[5] + v[6] + v[7]) / CLK


def clean(foreign_cpu_s: float, wall_s: float) -> bool:
    """Other processes used less than 5 % of a core during the run (+ 2 jiffies of
    /proc/stat resolution)."""
    return foreign_cpu_s < 0.05 * wall_s + 2.0 / CLK
