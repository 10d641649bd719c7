"""``ptc bench offline|loop|sweep``: numbers, not tests.

- ``offline``: real-time factor of the paper scenario and what a tick costs, pinned to one
  core; also as ratios against baselines measured in the same run (one Pinocchio ABA call,
  one numpy operation on 7 values), so results compare across machines.
- ``loop``: the ROS 1 kHz loop in real time beside baselines of the same run
  (:mod:`ptc_tools.loop_bench`).
- ``sweep``: batched sweeps beside the single run, and Ray's scaling
  (:mod:`ptc_tools.sweep_bench`).

A command of ``ptc`` through the ``ptc.commands`` entry point (this package's setup.py).
"""

from __future__ import annotations

import argparse
import os

import numpy as np
import pinocchio as pin

from ptc_baxter_sim.plant import ArmPlant, Disturbance
from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_controller.law import PrescribedTimeLaw, PrescribedTimeParams
from ptc_msgs_util.arm_model import ArmModel
from ptc_tools.loop_bench import LOOP_CASES, bench_loop
from ptc_tools.sweep_bench import bench_sweep
from ptc_tools.timing import per_call_us
from ptc_trajectory.pick_and_place import pick_and_place_reference

#: ``ptc --help``'s line for this command.
HELP = "print benchmark numbers (e.g. 'ptc bench offline')"

#: Plant steps timed from one rest state (see ``bench_offline``).
PLANT_STEPS = 500


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("target", choices=["offline", "loop", "sweep"], help="what to benchmark")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each case")
    parser.add_argument("--cpu", type=int, default=None,
                        help="offline: core to pin to (default: the first allowed one)")
    parser.add_argument("--duration", type=float, default=10.0,
                        help="loop, sweep: seconds of each run (default %(default)s)")
    parser.add_argument("--batch-size", type=int, default=128,
                        help="sweep: runs per batch (default %(default)s)")
    parser.add_argument("--batches", type=int, default=4,
                        help="sweep: batches of the Ray scaling runs (default %(default)s)")
    parser.add_argument("--json", default=None, metavar="FILE",
                        help="sweep: write the figures as JSON")
    parser.add_argument("--cases", default=None, metavar="KEY[,KEY...]",
                        help="loop: only these cases (the naive baseline always runs): "
                             + ", ".join(f"{key} ({title})"
                                         for key, (title, _) in LOOP_CASES.items()))


def run(args: argparse.Namespace) -> int:
    if args.target == "sweep":
        return bench_sweep(args.duration, args.batch_size, args.batches, args.json)
    return bench_loop(args) if args.target == "loop" else bench_offline(args)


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
    plant = ArmPlant(model, 1e-3, Disturbance(), q, np.zeros(model.nv))
    data = model.new_data()
    zero = np.zeros(model.nv)
    calls = 20000

    def plant_steps() -> None:
        # From rest at q, held by a constant torque G(q): an unstable equilibrium, the arm
        # sags, but within PLANT_STEPS it stays clear of its stops.  (Stepped on and on, it
        # fell onto a stop within 2.5 s and the bench timed the slower stop path: a plant
        # step above a whole tick, the bug this replaces.)
        plant.reset(q, zero)
        for _ in range(PLANT_STEPS):
            plant.step(tau)

    baselines = {
        "numpy op on 7 values (baseline)": per_call_us(lambda: q + dq, calls),
        "Pinocchio ABA call (baseline)": per_call_us(
            lambda: pin.aba(model.pin_model, data, q, dq, tau), calls),
        "Pinocchio RNEA call": per_call_us(
            lambda: pin.rnea(model.pin_model, data, q, zero, dq), calls),
    }
    hits = plant.limit_hits
    components = {
        "law: eqs. (9)-(22), (46) incl. one RNEA": per_call_us(
            lambda: law.compute(1.0, q, dq, q, dq, dq), calls),
        "plant: one RK4 step incl. four ABA": per_call_us(plant_steps, 40) / PLANT_STEPS,
        "reference sample (ROS node path)": per_call_us(lambda: reference.sample(1.234), calls),
    }
    assert plant.limit_hits == hits, "the plant step was timed on a joint stop"
    results = [run_offline(Scenario(), reference, model) for _ in range(max(1, args.repeat))]
    best = max(results, key=lambda r: r.real_time_factor)
    tick_us = best.wall_time_s / best.run.num_samples * 1e6
    aba = baselines["Pinocchio ABA call (baseline)"]
    numpy_op = baselines["numpy op on 7 values (baseline)"]
    components["the rest: controller and robot logic, saturation, recording"] = \
        tick_us - sum(components.values())
    print(f"offline loop, paper scenario ({best.run.num_samples} ticks at 1 kHz), core {cpu}, "
          f"best of {len(results)}")
    print(f"real-time factor: {best.real_time_factor:.1f}x "
          f"(runs: {', '.join(f'{r.real_time_factor:.1f}' for r in results)})")
    print(f"one tick: {tick_us:.1f} us = {tick_us / aba:.1f} ABA calls "
          f"= {tick_us / numpy_op:.0f} numpy ops")
    print(f"{'baseline':<62} {'us/call':>8} {'x ABA':>6}")
    for name, cost in baselines.items():
        print(f"{name:<62} {cost:>8.2f} {cost / aba:>6.2f}")
    print(f"{'a tick, by component (they add up to the tick)':<62} {'us/call':>8} {'x ABA':>6} "
          f"{'% tick':>7}")
    for name, cost in components.items():
        print(f"{name:<62} {cost:>8.2f} {cost / aba:>6.2f} {100 * cost / tick_us:>6.1f}%")
    return 0
