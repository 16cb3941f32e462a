"""Where a comparison ran, for its timings."""

from __future__ import annotations

import os
import platform

import numpy as np


def machine_info() -> dict:
    """The machine, for timings: processors, CPU model, system, Python and numpy versions."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.lower().startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    nproc: int | None
    try:
        nproc = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        nproc = os.cpu_count()
    try:
        load = round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):
        load = None
    return {
        "nproc": nproc,
        "cpu": cpu,
        "system": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "load_average": load,
    }


def machine_line() -> str:
    """:func:`machine_info` in one line, for the header of a benchmark's output."""
    info = machine_info()
    load = info["load_average"]
    return (
        f"{info['cpu']}, nproc {info['nproc']}, {info['system']}, Python {info['python']}, "
        f"load average {'-' if load is None else f'{load:.2f}'}"
    )
