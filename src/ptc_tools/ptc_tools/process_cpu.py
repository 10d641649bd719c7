"""CPU time of processes, all threads, from ``/proc`` (for ``ptc bench loop``).

``/proc/PID/stat`` fields 14 and 15 (utime, stime) count every thread the process has or had,
in clock ticks (``SC_CLK_TCK``, 100 a second here: a 6 s window resolves 0.2 % of a core).
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from pathlib import Path

CLOCK_TICKS_PER_S = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of process ``pid``, s (None: it has exited)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS_PER_S


def process_name(pid: int) -> str:
    """The executable a process runs (``baxter_sim`` for ``python .../bin/baxter_sim``)."""
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return "?"
    words = [word.decode(errors="replace") for word in argv if word]
    script = next((word for word in words[1:] if not word.startswith("-")), words[0])
    if "-m" in words:  # python -m package.module KIND
        index = words.index("-m")
        script = " ".join(words[index + 1:index + 3])
    return Path(script).name


def cores_used(pids: Sequence[int], window_s: float) -> dict[int, float]:
    """Cores each process used over the next ``window_s`` (sleeps that long)."""
    before = {pid: cpu_seconds(pid) for pid in pids}
    started = time.monotonic()
    time.sleep(window_s)
    after = {pid: cpu_seconds(pid) for pid in pids}
    elapsed = time.monotonic() - started
    return {pid: (after[pid] - before[pid]) / elapsed for pid in pids
            if before[pid] is not None and after[pid] is not None}


#: CPU is sampled from this long after the loop runs, for the run's length less this much.
CPU_WARMUP_S = 2.0
CPU_MARGIN_S = 4.0


def cpu_window(seconds: float) -> float:
    """The window CPU is sampled over in a run of ``seconds``, s (its steady part)."""
    return max(1.0, seconds - CPU_MARGIN_S)


def cores_of(pids: list[int], seconds: float) -> dict[str, float]:
    """Cores used per process (by executable name) over the steady part of a run."""
    names = {pid: process_name(pid) for pid in pids}
    return {names[pid]: share for pid, share in cores_used(pids, cpu_window(seconds)).items()}
