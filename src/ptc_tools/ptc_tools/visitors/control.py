"""Visitors from the caller's side (tests, ``ptc bench loop``): start, stop, read reports."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

from ptc_bringup.launcher import stop_process

#: ``python -m`` this.
MODULE = "ptc_tools.visitors"
KINDS = ("slow-reader", "best-effort-reader", "graph-visitor", "commander", "malformed-flood",
         "every-topic", "fuzz", "crafted")


def visitor_command(kind: str, **options) -> list[str]:
    """The command line of a visitor; ``options`` by their flag names (``join_after=1.0``).

    A True option is a bare flag, False or None is left out.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown visitor kind {kind!r} (one of {', '.join(KINDS)})")
    command = [sys.executable, "-m", MODULE, kind]
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is True:
            command.append(flag)
        elif value is not None and value is not False:
            command += [flag, str(value)]
    return command


def start_visitor(kind: str, env: Mapping[str, str], log_path: str | Path,
                  **options) -> subprocess.Popen:
    """Start a visitor in its own session, stdout and stderr into ``log_path``.

    Args:
        kind: one of :data:`KINDS`.
        env: its environment (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE, ...).
        log_path: its output; :func:`read_reports` parses the reports from it.
        **options: its command-line options (:func:`visitor_command`).

    Returns:
        The process; stop it with :func:`stop_visitor`.
    """
    log_path = Path(log_path)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    with open(log_path, "wb") as log:
        return subprocess.Popen(visitor_command(kind, **options), env=dict(env), stdout=log,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)


#: A visitor dumps the Python stacks of its threads into its log on this signal.
DUMP_SIGNAL = signal.SIGUSR1


#: How long a visitor gets to exit after SIGINT: longer than the graph visitor's own wait for
#: its visits in progress (service timeout + 5 s), which a loaded machine can use up.
STOP_GRACE_S = 15.0


def stop_visitor(process: subprocess.Popen, grace_s: float = STOP_GRACE_S) -> int:
    """SIGINT, then SIGKILL by PID after ``grace_s``; returns the exit code.

    A visitor still running after the grace period first dumps its threads' stacks into its
    log (:data:`DUMP_SIGNAL`), to show where it hung.
    """
    return stop_process(process, grace_s, before_kill=_dump_stacks)


def _is_visitor(process: subprocess.Popen) -> bool:
    args = process.args
    return isinstance(args, list | tuple) and list(args[1:3]) == ["-m", MODULE]


def _dump_stacks(process: subprocess.Popen) -> None:
    if _is_visitor(process):  # only ours handle the signal (it would end another process)
        try:
            os.kill(process.pid, DUMP_SIGNAL)
            process.wait(timeout=1.0)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            pass


def read_reports(log_path: str | Path) -> list[dict]:
    """The JSON reports in a visitor's output, in order (other lines are skipped)."""
    reports = []
    for line in Path(log_path).read_text(errors="replace").splitlines():
        if line.startswith("{"):
            try:
                reports.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return reports


def final_report(log_path: str | Path) -> dict | None:
    """The report a visitor printed at exit, or None if it printed none."""
    finals = [report for report in read_reports(log_path) if report.get("final")]
    return finals[-1] if finals else None
