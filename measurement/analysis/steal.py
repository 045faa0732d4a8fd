"""The hypervisor's steal time, from /proc/stat: the time it ran something else while a virtual
CPU of this machine wanted to run. On a shared VM it comes and goes over seconds and dominates the
tails, so every measurement prints it beside its figures. The one reader of /proc/stat."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

__all__ = ["PROC_STAT", "STEAL_FIELD", "cpu_times", "steal_and_total", "steal_percent"]

PROC_STAT = Path("/proc/stat")
STEAL_FIELD = 7
"""Index of ``steal`` among a ``cpuN`` line's times (user nice system idle iowait irq softirq
steal ...): time the hypervisor ran something else while this virtual CPU wanted to run."""


def cpu_times(stat_path: Path = PROC_STAT) -> dict[str, list[int]]:
    """Per-CPU times (jiffies) from /proc/stat; empty where there is no such file."""
    try:
        lines = stat_path.read_text(encoding="ascii").splitlines()
    except OSError:
        return {}
    times = {}
    for line in lines:
        name, *fields = line.split() or [""]
        if name.startswith("cpu") and name != "cpu" and len(fields) > STEAL_FIELD:
            times[name] = [int(x) for x in fields]
    return times


def steal_and_total(times: Mapping[str, Sequence[int]]) -> tuple[int, int]:
    """(steal, total) jiffies of all CPUs together, up to and including steal."""
    steal = sum(fields[STEAL_FIELD] for fields in times.values())
    total = sum(sum(fields[: STEAL_FIELD + 1]) for fields in times.values())
    return steal, total


def steal_percent(
    before: Mapping[str, Sequence[int]], after: Mapping[str, Sequence[int]]
) -> dict[str, float]:
    """Per CPU, the share of the interval the hypervisor stole (0-100 %)."""
    shares = {}
    for cpu, end in after.items():
        start = before.get(cpu)
        if start is None:
            continue
        total = sum(end[: STEAL_FIELD + 1]) - sum(start[: STEAL_FIELD + 1])
        stolen = end[STEAL_FIELD] - start[STEAL_FIELD]
        shares[cpu] = round(100.0 * stolen / total, 1) if total > 0 else 0.0
    return shares
