"""``python -m ptc_tools.boundary_cases``: each stranger's message class during ``ptc demo``.

Runs ``ptc demo`` undisturbed, then once per case with a visitor
(:mod:`ptc_tools.visitors.fuzz`: ``crafted --case NAME``, one class at a time, and ``fuzz``)
started once the loop runs, on a domain of its own, and prints one row per run: the demo's
exit code, the tracking against the undisturbed run (the largest difference of max |e|
after zeta T over the joints, deg), fresh commands, timeouts, whether every node lived,
and what the nodes refused (input: kind count, from their last ``/diagnostics`` statuses
in the recording).  Numbers, not a test (``test/suite/test_input_boundary.py`` is the test).
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ptc_bringup.launcher import DemoProcess, ros_environment
from ptc_tools.visitors import final_report, start_visitor, stop_visitor
from ptc_tools.visitors.fuzz import CASES

DEFAULT_CASES = [case for case in CASES if case != "all"] + ["fuzz"]


def run_demo(env, run_dir: Path, duration_s: float, flags: list[str], visitor: dict | None):
    """``ptc demo`` with ``visitor`` (its kind and options) started once its loop runs.

    Returns the exit code, the output, the summary (None if none) and the visitor's report.
    """
    json_path = run_dir.parent / f"{run_dir.name}.json"
    demo = DemoProcess([sys.executable, "-m", "ptc_bringup.cli", "demo", "--duration",
                        str(duration_s), "--no-plots", "--output", str(run_dir), "--json",
                        str(json_path), "--domain-id", env["ROS_DOMAIN_ID"], *flags], env=env)
    stranger, log = None, run_dir.parent / f"{run_dir.name}-visitor.log"
    try:
        if visitor is not None and demo.wait_running(120.0):
            stranger = start_visitor(visitor.pop("kind"), env, log, **visitor)
        code = demo.finish(240.0 + 10 * duration_s)
    except subprocess.TimeoutExpired:
        code = None
    finally:
        if stranger is not None:
            stop_visitor(stranger)
        demo.stop()
    summary = json.loads(json_path.read_text()) if json_path.is_file() else None
    lines = "".join(demo.lines)
    return code, lines, summary, final_report(log) if stranger is not None else None


def _refusals(run_dir: Path) -> str:
    """What each node refused, from the last statuses in the recording."""
    from ptc_msgs_util.bag import read_run
    from ptc_msgs_util.status_fields import rejection_details

    try:
        statuses = read_run(run_dir / "bag").extra["loop"]
    except Exception as error:  # noqa: BLE001 - a row says why it has no counts
        return f"(no recording: {error})"
    parts = []
    for name, values in sorted(statuses.items()):
        details = rejection_details(values)
        for label, kinds in sorted(details.items()):
            parts.append(f"{name.split(':')[0]} {label}: " + ", ".join(
                f"{kind} {count}" for kind, count in sorted(kinds.items())))
    return "; ".join(parts) or "none"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ptc_tools.boundary_cases",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=",".join(DEFAULT_CASES),
                        help="comma-separated (default: every crafted case, then fuzz)")
    parser.add_argument("--duration", type=float, default=10.0, help="s of each demo")
    parser.add_argument("--lockstep", action="store_true", help="lock-step demos")
    parser.add_argument("--live", action="store_true", help="with the live view (--live)")
    parser.add_argument("--rate", type=float, default=None,
                        help="the visitor's messages a second (crafted 50, fuzz 1500)")
    args = parser.parse_args(argv)
    flags = (["--lockstep"] if args.lockstep else []) + (["--live"] if args.live else [])
    work = Path(tempfile.mkdtemp(prefix="boundary-cases-"))
    env = ros_environment(random.randint(1, 101), localhost_only=True)
    code, lines, alone, _ = run_demo(env, work / "alone", args.duration, flags, None)
    if code != 0 or alone is None:
        print(f"the undisturbed demo failed (exit {code}):\n{lines[-2000:]}", file=sys.stderr)
        return 1
    baseline = np.array(alone["max_abs_error_deg"]["after_zeta_T"], dtype=float)
    print(f"undisturbed: fresh {alone['loop']['fresh_command_ratio']:.2%}, timeouts "
          f"{alone['loop']['timeouts']}, max|e| after zeta T {baseline.max():.3f} deg "
          f"(runs in {work})")
    print(f"{'case':<26} {'exit':>4} {'d max|e| deg':>13} {'fresh':>8} {'timeouts':>8} "
          f"{'sent':>6}  refused")
    for case in args.cases.split(","):
        visitor = {"kind": "fuzz", "rate": args.rate or 1500.0, "seed": 22} if case == "fuzz" \
            else {"kind": "crafted", "case": case, "rate": args.rate or 50.0,
                  "wait_match": 5.0, "start_after": 1.0 if case == "takeover" else 0.0}
        visitor["duration"] = 10 * args.duration + 120.0
        code, lines, summary, report = run_demo(env, work / case, args.duration, flags, visitor)
        if summary is None:
            print(f"{case:<26} {code!s:>4}  (no summary) {lines[-300:]!r}")
            continue
        errors = np.array(summary["max_abs_error_deg"]["after_zeta_T"], dtype=float)
        difference = float(np.nanmax(np.abs(errors - baseline)))
        loop = summary["loop"]
        sent = report.get("published") if report else None
        print(f"{case:<26} {code!s:>4} {difference:>13.4f} "
              f"{loop['fresh_command_ratio']:>8.2%} {loop['timeouts']!s:>8} {sent!s:>6}  "
              f"{_refusals(work / case)}")
        for line in lines.splitlines():
            if line.startswith(("ptc demo: error", "ptc demo: note: its own view")):
                print(f"{'':<26} {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
