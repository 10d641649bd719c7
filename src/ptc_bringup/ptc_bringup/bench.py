"""``ptc bench offline|loop``: numbers, not tests.

- ``offline``: real-time factor of the paper scenario and what a tick costs, pinned to one
  core; also as ratios against baselines measured in the same run (one Pinocchio ABA call,
  one numpy operation on 7 values), so results compare across machines.
- ``loop``: the ROS 1 kHz loop in real time (``ptc demo`` runs, with and without the
  recorder) next to the naive rclpy echo loop measured in the same run (timer + executors).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from ptc_baxter_sim.plant import ArmPlant, Disturbance
from ptc_bringup import launcher
from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_controller.law import PrescribedTimeLaw, PrescribedTimeParams
from ptc_msgs_util.arm_model import ArmModel
from ptc_trajectory.pick_and_place import pick_and_place_reference


def _per_call_us(function, calls: int) -> float:
    best = float("inf")
    for _ in range(3):
        started = time.perf_counter()
        for _ in range(calls):
            function()
        best = min(best, (time.perf_counter() - started) / calls * 1e6)
    return best


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("target", choices=["offline", "loop"], help="what to benchmark")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each case")
    parser.add_argument("--cpu", type=int, default=None,
                        help="offline: core to pin to (default: the first allowed one)")
    parser.add_argument("--duration", type=float, default=10.0,
                        help="loop: seconds of each run (default %(default)s)")


def run(args: argparse.Namespace) -> int:
    return bench_loop(args) if args.target == "loop" else bench_offline(args)


def _naive_loop(seconds: float) -> dict:
    env = launcher.ros_environment(random.randint(1, 101), localhost_only=True)
    command = [sys.executable, "-m", "ptc_bringup.naive_echo"]
    echo = subprocess.Popen([*command, "echo", str(seconds + 15)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        result = subprocess.run([*command, "robot", str(seconds)], env=env, capture_output=True,
                                text=True, timeout=seconds + 60, check=True)
    finally:
        echo.kill()
        echo.wait()
    return json.loads(result.stdout)


def _suite_loop(seconds: float, record: bool) -> dict:
    with tempfile.TemporaryDirectory() as directory:
        summary = Path(directory) / "summary.json"
        command = [sys.executable, "-m", "ptc_bringup.cli", "demo", "--duration", str(seconds),
                   "--no-plots", "--output", str(Path(directory) / "run"), "--json",
                   str(summary)]
        if not record:
            command.append("--no-record")
        subprocess.run(command, capture_output=True, timeout=seconds + 120, check=True)
        return json.loads(summary.read_text())["loop"]


def bench_loop(args: argparse.Namespace) -> int:
    cases = {"naive rclpy echo (baseline)": lambda: _naive_loop(args.duration),
             "suite, no recorder": lambda: _suite_loop(args.duration, record=False),
             "suite + recorder": lambda: _suite_loop(args.duration, record=True)}
    results: dict[str, list[dict]] = {name: [] for name in cases}
    for _ in range(max(1, args.repeat)):  # interleaved, so drifts of the machine are shared
        for name, case in cases.items():
            results[name].append(case())
    print(f"1 kHz loop, real time, {args.duration:g} s per run, {args.repeat} runs each "
          f"(interleaved); cores: {os.cpu_count()}")
    print(f"{'case':<28} {'state Hz':>9} {'fresh %':>16} {'stale':>6} {'p50 ms':>7} "
          f"{'p99 ms':>7} {'max ms':>7}")
    baseline_p99 = np.median([r["round_trip_ms"]["p99"] for r in results[next(iter(cases))]])
    for name, runs in results.items():
        fresh = [100 * r["fresh_command_ratio"] for r in runs]
        p99 = float(np.median([r["round_trip_ms"]["p99"] for r in runs]))
        print(f"{name:<28} {np.median([r['state_rate_hz'] for r in runs]):>9.1f} "
              f"{np.median(fresh):>7.2f} ({min(fresh):.2f}) "
              f"{int(np.median([r['stale_ticks'] for r in runs])):>6} "
              f"{np.median([r['round_trip_ms']['p50'] for r in runs]):>7.2f} {p99:>7.2f} "
              f"{max(r['round_trip_ms']['max'] for r in runs):>7.2f}   "
              f"p99 = {p99 / baseline_p99:.2f} x baseline")
    print("medians over runs; fresh % in brackets: the worst run")
    return 0


def bench_offline(args: argparse.Namespace) -> int:
    allowed = sorted(os.sched_getaffinity(0))
    cpu = args.cpu if args.cpu is not None else allowed[0]
    os.sched_setaffinity(0, {cpu})
    model = ArmModel()
    reference = pick_and_place_reference()
    q = reference.sample(1.0).position
    dq = np.full(model.nv, 0.1)
    tau = model.gravity(q)
    law = PrescribedTimeLaw(PrescribedTimeParams(), model)
    # Held by its exact gravity torque the plant stays put: the steps never touch a limit.
    plant = ArmPlant(model, 1e-3, Disturbance(), q, np.zeros(model.nv))
    data = model.new_data()
    zero = np.zeros(model.nv)
    calls = 20000
    costs = {
        "numpy op on 7 values (baseline)": _per_call_us(lambda: q + dq, calls),
        "Pinocchio ABA call (baseline)": _per_call_us(
            lambda: pin.aba(model.pin_model, data, q, dq, tau), calls),
        "Pinocchio RNEA call": _per_call_us(
            lambda: pin.rnea(model.pin_model, data, q, zero, dq), calls),
        "law: eqs. (9)-(22), (46) incl. one RNEA": _per_call_us(
            lambda: law.compute(1.0, q, dq, q, dq, dq), calls),
        "plant: one RK4 step incl. four ABA": _per_call_us(lambda: plant.step(tau), calls),
        "reference sample (ROS node path)": _per_call_us(lambda: reference.sample(1.234), calls),
    }
    results = [run_offline(Scenario(), reference, model) for _ in range(max(1, args.repeat))]
    best = max(results, key=lambda r: r.real_time_factor)
    tick_us = best.wall_time_s / best.run.num_samples * 1e6
    aba = costs["Pinocchio ABA call (baseline)"]
    numpy_op = costs["numpy op on 7 values (baseline)"]
    print(f"offline loop, paper scenario ({best.run.num_samples} ticks at 1 kHz), core {cpu}, "
          f"best of {len(results)}")
    print(f"real-time factor: {best.real_time_factor:.1f}x "
          f"(runs: {', '.join(f'{r.real_time_factor:.1f}' for r in results)})")
    print(f"one tick: {tick_us:.1f} us = {tick_us / aba:.1f} ABA calls "
          f"= {tick_us / numpy_op:.0f} numpy ops")
    print(f"{'component':<42} {'us/call':>8} {'x ABA':>6} {'% tick':>7}")
    for name, cost in costs.items():
        print(f"{name:<42} {cost:>8.2f} {cost / aba:>6.2f} {100 * cost / tick_us:>6.1f}%")
    rest = tick_us - costs["law: eqs. (9)-(22), (46) incl. one RNEA"] - \
        costs["plant: one RK4 step incl. four ABA"]
    print(f"{'loop bookkeeping (recording, saturation)':<42} {rest:>8.2f} {rest / aba:>6.2f} "
          f"{100 * rest / tick_us:>6.1f}%")
    return 0
