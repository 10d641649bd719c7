"""``ptc bench sweep``: what batching and Ray buy, beside the single run, in one process run.

1. The single-run loop (``run_offline``, the paper's scenario): its real-time factor.
2. One batch of ``batch_size`` runs (the same scenario, offsets spread over 5-35 deg) in
   this process on one core: simulated seconds of all runs per wall second
   (``real_time_factor_per_core``), and per run-tick against one ``pin.aba`` call measured
   here (the machine-relative figure); beside it the bound its C++ calls alone set.
3. ``batches`` such batches as a sweep on a local Ray instance with 1, then 2 CPUs (Ray
   started and its workers warm before the clock starts): throughput and the speed-up.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_bringup.sweep import engine
from ptc_bringup.sweep.batch import run_batch
from ptc_bringup.sweep.spec import expand_spec
from ptc_msgs_util.arm_model import ArmModel
from ptc_tools.timing import per_call_us
from ptc_trajectory.pick_and_place import pick_and_place_task


def _aba_call_us(model: ArmModel) -> float:
    data = model.new_data()
    q, v, tau = np.zeros(model.nv), np.full(model.nv, 0.1), np.ones(model.nv)
    return per_call_us(lambda: pin.aba(model.pin_model, data, q, v, tau), 20000)


def _batched_calls_us(model: ArmModel, batch_size: int) -> float:
    """The C++ calls of one batched tick, us per run-tick: what bounds the batched loop.

    Four ``abaInParallel`` (RK4) and one ``rneaInParallel`` (the law).
    """
    pool = pin.ModelPool(model.pin_model, 1)
    rng = np.random.default_rng(0)
    q = np.asfortranarray(rng.uniform(-0.5, 0.5, (model.nv, batch_size)))
    v = np.asfortranarray(rng.uniform(-0.5, 0.5, (model.nv, batch_size)))
    tau = np.asfortranarray(rng.uniform(-1.0, 1.0, (model.nv, batch_size)))

    def tick() -> None:
        for _ in range(4):
            pin.abaInParallel(1, pool, q, v, tau)
        pin.rneaInParallel(1, pool, q, v, tau)

    return per_call_us(tick, 300) / batch_size


def _ray_throughput(runs, cpus: int, batch_size: int, output: Path) -> dict:
    import ray

    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False,
             configure_logging=False)
    try:
        warm = ray.remote(num_cpus=1)(lambda: os.getpid())
        ray.get([warm.remote() for _ in range(cpus)])  # workers started before the clock
        stats = engine.run_sweep(runs, output, batch_size, workers=cpus)
    finally:
        ray.shutdown()
    return {"cpus": cpus, "runs": stats["runs"], "wall_s": stats["wall_s"],
            "real_time_factor": stats["simulated_s"] / stats["wall_s"],
            "runs_per_s": stats["runs"] / stats["wall_s"]}


def bench_sweep(duration_s: float, batch_size: int, batches: int, json_path: str | None,
                ray_cpus: tuple[int, ...] = (1, 2)) -> int:
    model = ArmModel()
    task = pick_and_place_task()
    scenario = Scenario(duration_s=duration_s, gripper_events=task.gripper_events)
    aba_us = _aba_call_us(model)
    single = run_offline(scenario, task.reference, model)
    single_rtf = single.real_time_factor
    offsets = np.linspace(5.0, 35.0, batch_size)
    batch = run_batch([Scenario(duration_s=duration_s, gripper_events=task.gripper_events,
                                initial_offset_deg=float(o)) for o in offsets],
                      task.reference, model)
    per_core = batch.simulated_s / batch.wall_time_s
    ticks = batch.runs[0].run.num_samples * batch_size
    run_tick_us = batch.wall_time_s / ticks * 1e6
    single_tick_us = single.wall_time_s / single.run.num_samples * 1e6
    calls_us = _batched_calls_us(model, batch_size)
    bound = scenario.dt_s * 1e6 / calls_us
    print(f"offline sweeps, the paper's scenario, {duration_s:g} s runs; cores: {os.cpu_count()}")
    print(f"baseline: one pin.aba call {aba_us:.2f} us")
    print(f"{'loop':<44} {'x real time':>12} {'us/run-tick':>12} {'x ABA':>7}")
    print(f"{'single run (run_offline)':<44} {single_rtf:>12.1f} {single_tick_us:>12.2f} "
          f"{single_tick_us / aba_us:>7.2f}")
    print(f"{f'one batch of {batch_size}, one core (per core)':<44} {per_core:>12.1f} "
          f"{run_tick_us:>12.2f} {run_tick_us / aba_us:>7.2f}")
    print(f"{'its C++ calls alone (4 ABA + 1 RNEA, batched)':<44} {bound:>12.1f} "
          f"{calls_us:>12.2f} {calls_us / aba_us:>7.2f}")
    print(f"batched / single: {per_core / single_rtf:.2f}x; batched / its C++ bound: "
          f"{per_core / bound:.2f}")
    result = {
        "duration_s": duration_s, "batch_size": batch_size, "cores": os.cpu_count(),
        "aba_call_us": aba_us,
        "single_run_real_time_factor": single_rtf,
        "real_time_factor_per_core": per_core,
        "batched_over_single": per_core / single_rtf,
        "run_tick_us": run_tick_us, "single_run_tick_us": single_tick_us,
        "cpp_calls_run_tick_us": calls_us, "cpp_bound_real_time_factor": bound,
        "ray": [],
    }
    try:
        import ray  # noqa: F401
    except ImportError:
        print("ray is not installed: no scaling figures", file=sys.stderr)
        ray_cpus = ()
    if ray_cpus:
        import tempfile

        document = {"duration_s": duration_s, "samples": batch_size * batches, "seed": 1,
                    "random": {"offset_deg": {"uniform": [5.0, 35.0]}}}
        with tempfile.TemporaryDirectory(prefix="ptc-bench-sweep-") as scratch:
            runs = expand_spec(document, Path(scratch), model)
            for cpus in ray_cpus:
                measured = _ray_throughput(runs, cpus, batch_size, Path(scratch) / f"ray{cpus}")
                result["ray"].append(measured)
                print(f"Ray, {cpus} CPU(s), {len(runs)} runs in {batches} batches: "
                      f"{measured['real_time_factor']:.1f}x real time, "
                      f"{measured['runs_per_s']:.2f} runs/s ({measured['wall_s']:.1f} s)")
        if len(result["ray"]) >= 2:
            speedup = result["ray"][-1]["real_time_factor"] / result["ray"][0]["real_time_factor"]
            result["ray_speedup"] = speedup
            print(f"Ray scaling {ray_cpus[0]} -> {ray_cpus[-1]} CPUs: {speedup:.2f}x")
    if json_path:
        Path(json_path).parent.mkdir(parents=True, exist_ok=True)
        Path(json_path).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
        print(f"json: {json_path}")
    return 0
