"""What the benchmark reports say about the machine: the CPU model (Linux /proc/cpuinfo)."""

from __future__ import annotations

from pathlib import Path


def cpu_model(unknown: str = "unknown") -> str:
    """The first 'model name' of /proc/cpuinfo, or `unknown` where there is none."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return unknown
