"""``ptc bench loop``: the ROS 1 kHz loop in real time beside baselines of the same run.

The cases (``--cases`` picks some; the naive baseline always runs): the naive rclpy echo
(timer + executors), two floors (the suite's own path with no work, a bare UDP echo), a
ping-pong (what bounds lock-step), ``ptc demo`` with and without the recorder, in company
(the visitors of :mod:`ptc_tools.visitors`: a slow reliable reader joining twice, a
best-effort reader, a participant joining every second), under a flood of malformed
messages, the four nodes started as ``ros2 run`` starts them (their own real-time defaults),
lock-step, and ``live``: recorded with the live view (``--live``) and a Foxglove client
reading every channel, beside ``recorded``, the same without.  Each prints its loop figures
and CPU per tick per process.  The cases run in :mod:`ptc_tools.loop_echo_cases` (the
echoes), :mod:`ptc_tools.loop_demo_cases` (``ptc demo``) and
:mod:`ptc_tools.loop_ros2_run_case`; this module holds the table of cases and prints.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from collections.abc import Callable

import numpy as np

from ptc_tools.loop_demo_cases import FLOOD_RATE, suite_loop
from ptc_tools.loop_echo_cases import kernel_loop, naive_loop, pingpong
from ptc_tools.loop_ros2_run_case import ros2_run_loop

#: The suite's own message path with no work: what bounds its loop's CPU from below.
FLOOR = "floor"
#: The same echo over a bare UDP socket: what the kernel costs under any middleware.
KERNEL = "kernel"
#: The same path as a ping-pong: what bounds lock-step's rate from above.
PINGPONG = "pingpong"
#: ``ptc bench loop`` cases: key (for ``--cases``) -> (row title, run of ``seconds``).
LOOP_CASES: dict[str, tuple[str, Callable[[float], dict]]] = {
    "naive": ("naive rclpy echo (baseline)", naive_loop),
    FLOOR: ("the suite's path, no work", lambda s: naive_loop(s, lean=True)),
    KERNEL: ("bare UDP echo, no middleware", kernel_loop),
    PINGPONG: ("lock-step floor: ping-pong", lambda s: pingpong(s)),
    "alone": ("suite, no recorder", lambda s: suite_loop(s, record=False)),
    "recorded": ("suite + recorder", lambda s: suite_loop(s, record=True)),
    "company": ("suite in company", lambda s: suite_loop(s, record=True, company=True)),
    "ros2-run": ("ros2 run defaults", ros2_run_loop),
    "flood": (f"under ~{FLOOD_RATE:.0f} malformed msg/s",
              lambda s: suite_loop(s, record=True, flood=True)),
    "lockstep": ("lock-step, recorded", lambda s: suite_loop(s, record=True, lockstep=True)),
    "live": ("suite + rec. + live + client",
             lambda s: suite_loop(s, record=True, live=True)),
}
BASELINE = "naive"
#: The targets the table is read against.
TARGETS = ("targets: fresh >= 99.5 % (>= 95 % under the flood), p99 <= 0.6 ms, max <= 10 ms, "
           "0 timeouts, 0 lost")


def _case_keys(text: str | None) -> list[str]:
    """The cases of ``--cases`` (comma-separated keys), the baseline first, always."""
    if not text:
        return list(LOOP_CASES)
    keys = [key.strip() for key in text.split(",") if key.strip()]
    unknown = [key for key in keys if key not in LOOP_CASES]
    if unknown:
        raise ValueError(f"unknown case(s) {', '.join(unknown)}; choose from "
                         f"{', '.join(LOOP_CASES)}")
    return [BASELINE, *dict.fromkeys(key for key in keys if key != BASELINE)]


def _visitor_note(reports: dict) -> str:
    notes = []
    for kind, report in (reports or {}).items():
        if report is None:
            notes.append(f"{kind}: no report")
        elif kind == "malformed-flood":
            notes.append(f"flood {report['published']} msgs at {report['rate_hz']:.0f}/s")
        elif kind == "graph-visitor":
            notes.append(f"graph visits {report['ok']}/{report['visits']} read the parameter")
        elif kind == "foxglove-client":
            notes.append(f"Foxglove client read {report['messages']} messages"
                         + (f" ({report['error']})" if "error" in report else ""))
        elif kind == "slow-reader":
            notes.append(f"slow reader {report['visits']} visits, {report['received']} states")
    return "; ".join(notes)


def bench_loop(args: argparse.Namespace) -> int:
    try:
        keys = _case_keys(args.cases)
    except ValueError as error:
        print(f"ptc bench: error: {error}", file=sys.stderr)
        return 2
    results: dict[str, list[dict]] = {key: [] for key in keys}
    for _ in range(max(1, args.repeat)):  # interleaved, so drifts of the machine are shared
        for key in keys:
            try:
                results[key].append(LOOP_CASES[key][1](args.duration))
            except (subprocess.SubprocessError, OSError, json.JSONDecodeError) as error:
                results[key].append({"failed": f"{type(error).__name__}: {error}"})
    print(f"1 kHz loop, real time, {args.duration:g} s per run, {args.repeat} runs each "
          f"(interleaved); cores: {os.cpu_count()}")
    print(f"{'case':<30} {'state Hz':>9} {'fresh %':>16} {'stale':>6} {'p50 ms':>7} "
          f"{'p99 ms':>7} {'max ms':>7} {'timeouts':>8} {'lost':>6}")
    baseline = [r["loop"]["round_trip_ms"]["p99"] for r in results[BASELINE] if "loop" in r]
    baseline_p99 = float(np.median(baseline)) if baseline else float("nan")
    notes = []
    for key, runs in results.items():
        name = LOOP_CASES[key][0]
        done = [r for r in runs if "loop" in r and r["loop"].get("state_rate_hz") is not None
                and "round_trip_ms" in r["loop"]]  # the floors have none: CPU table only
        for failed in (r for r in runs if "failed" in r):
            kept = " (its loop statistics from its bag are in the row)" if "loop" in failed \
                else ""
            notes.append(f"{name}: a run failed{kept}: {failed['failed']}")
        for r in runs:
            if r.get("visitors"):
                notes.append(f"{name}: {_visitor_note(r['visitors'])}")
            if r.get("scheduling"):
                notes.append(f"{name}: scheduling: {r['scheduling']}")
            if (r.get("cpu") or {}).get("live_view") is not None:
                notes.append(f"{name}: live_view {r['cpu']['live_view']:.2f} cores")
        if not done:
            if key not in (FLOOR, KERNEL, PINGPONG):  # no loop figures: their own lines have them
                print(f"{name:<30} {'(no run finished)':>9}")
            continue
        loops = [r["loop"] for r in done]

        def median(values):
            values = [v for v in values if v is not None]
            return float(np.median(values)) if values else float("nan")

        fresh = [100 * loop["fresh_command_ratio"] for loop in loops]
        p99 = median([loop["round_trip_ms"]["p99"] for loop in loops])
        timeouts = [loop.get("timeouts") for loop in loops]
        timeouts_text = "-" if None in timeouts else str(max(timeouts))
        lost = [r.get("lost") for r in done]
        lost_text = "-" if None in lost else str(max(lost))
        print(f"{name:<30} {median([loop['state_rate_hz'] for loop in loops]):>9.1f} "
              f"{np.median(fresh):>7.2f} ({min(fresh):.2f}) "
              f"{int(median([loop['stale_ticks'] for loop in loops])):>6} "
              f"{median([loop['round_trip_ms']['p50'] for loop in loops]):>7.2f} {p99:>7.2f} "
              f"{max(loop['round_trip_ms']['max'] for loop in loops):>7.2f} "
              f"{timeouts_text:>8} {lost_text:>6}   p99 = {p99 / baseline_p99:.2f} x baseline")
    print("medians over runs; fresh % in brackets: the worst run; max, timeouts and lost: the "
          "worst run; lost: published - recorded over every recorded topic ('-': not counted)")
    print(TARGETS)
    _print_cpu(results)
    pings = [r["pingpong"]["cycles_per_s"] for r in results.get(PINGPONG, [])
             if r.get("pingpong")]
    if pings:
        print(f"lock-step floor: a bare ping-pong through the suite's path does "
              f"{np.median(pings):.0f} cycles a second (lock-step's states a second with no "
              "work)")
    for note in notes:
        print(f"note: {note}")
    return 0


#: The processes of the CPU table, in its column order.
CPU_COLUMNS = ("baxter_sim", "pt_controller", "recorder", "pick_and_place")
#: The issue's targets: robot and controller against the echo's sides, the suite in cores.
CPU_TARGETS = "targets: robot <= 0.5x echo publisher, controller <= 0.6x echo answerer, " \
              "suite <= 0.6 cores"


def _print_cpu(results: dict[str, list[dict]]) -> None:
    """CPU per tick of each process (all threads, /proc), medians over runs, and the ratios.

    The suite's processes and the naive echo's, measured in the same interleaved runs: us of
    CPU per 1 kHz tick (cores x 1000), the echo's per message it sends or answers.
    """
    def median(values):
        values = [v for v in values if v is not None]
        return float(np.median(values)) if values else None

    def sides(key: str) -> tuple[float | None, float | None]:
        echo = [r["cpu"] for r in results.get(key, []) if r.get("cpu")]
        return (median([c.get("echo publisher") for c in echo]),
                median([c.get("echo answerer") for c in echo]))

    publisher, answerer = sides(BASELINE)

    def us(cores):
        return "-" if cores is None else f"{1000 * cores:.0f}"

    print("CPU per tick, us (all threads, /proc, steady part of each run; medians):")
    print(f"{'case':<30} " + " ".join(f"{name:>14}" for name in CPU_COLUMNS)
          + f" {'suite cores':>12} {'robot/echo':>11} {'ctrl/echo':>10}")
    for key in (BASELINE, FLOOR, KERNEL):
        if key in results:
            up, down = sides(key)
            print(f"{LOOP_CASES[key][0]:<30} {'publisher ' + us(up):>14} "
                  f"{'answerer ' + us(down):>14}")
    for key, runs in results.items():
        cpus = [r["cpu"] for r in runs if r.get("cpu")]
        if key in (BASELINE, FLOOR, KERNEL) or not cpus or key == "lockstep":
            continue
        cores = {name: median([c.get(name) for c in cpus]) for name in CPU_COLUMNS}
        total = median([sum(c.get(name, 0.0) for name in CPU_COLUMNS) for c in cpus])
        robot = cores["baxter_sim"]
        controller = cores["pt_controller"]
        robot_ratio = f"{robot / publisher:.2f}" if robot and publisher else "-"
        controller_ratio = f"{controller / answerer:.2f}" if controller and answerer else "-"
        print(f"{LOOP_CASES[key][0]:<30} " + " ".join(f"{us(cores[name]):>14}"
                                                      for name in CPU_COLUMNS)
              + f" {total:>12.2f} {robot_ratio:>11} {controller_ratio:>10}")
    print(CPU_TARGETS)
