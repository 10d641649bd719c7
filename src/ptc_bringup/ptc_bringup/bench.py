"""``ptc bench offline``: real-time factor of the paper scenario and what a tick costs.

Pinned to one core.  Machine-relative numbers are also given as ratios against baselines
measured in the same run (one Pinocchio ABA call; one numpy operation on 7 values), so
results compare across machines.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import pinocchio as pin

from ptc_baxter_sim.plant import ArmPlant, Disturbance
from ptc_controller.law import PrescribedTimeLaw, PrescribedTimeParams
from ptc_msgs_util.arm_model import ArmModel
from ptc_trajectory.pick_and_place import pick_and_place_reference

from ptc_bringup.offline_loop import Scenario, run_offline


def _per_call_us(function, calls: int) -> float:
    best = float("inf")
    for _ in range(3):
        started = time.perf_counter()
        for _ in range(calls):
            function()
        best = min(best, (time.perf_counter() - started) / calls * 1e6)
    return best


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("target", choices=["offline"], help="what to benchmark")
    parser.add_argument("--repeat", type=int, default=3, help="runs of the scenario (best kept)")
    parser.add_argument("--cpu", type=int, default=None,
                        help="core to pin to (default: the first allowed one)")


def run(args: argparse.Namespace) -> int:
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
