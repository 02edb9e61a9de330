"""What machine a benchmark ran on: the line every benchmark prints first.

Absolute times from different machines do not compare (the same benchmark ran about 1.8x
slower on a 2-core AMD EPYC than on a 2-vCPU Intel Xeon), so each benchmark prints the CPU
model, the cores it may use and the versions that matter, and reports its figures next to
a same-run reference.
"""

from __future__ import annotations

import os
import platform
from importlib import metadata


def cpu_model() -> str:
    """The CPU model name (``lscpu``'s "Model name"), or the platform's processor."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity: 1 under ``taskset -c 1``)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def package_version(dist: str) -> str:
    """The installed version of distribution ``dist``, or ``"not installed"``."""
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def machine_line(*dists: str) -> str:
    """``machine: <CPU model>, N logical CPUs, affinity K; python X; <dist> <version> ...``."""
    versions = "".join(f"; {d} {package_version(d)}" for d in dists)
    return (
        f"machine: {cpu_model()}, {os.cpu_count()} logical CPUs, affinity {usable_cpus()}; "
        f"python {platform.python_version()}{versions}"
    )
