"""Running a sweep's batches: in-process, or as Ray tasks; rows, resuming, the table.

Each batch (:func:`~ptc_bringup.sweep.spec.batch_groups`) is one call of
:func:`simulate_batch`, which returns one row per run: its inputs and ``ptc simulate``'s
summary figures.  With ``workers == 1`` the batches run here, one after the other; otherwise
each is a Ray task (``num_cpus=1``) on an embedded local Ray instance (``address=None``) or an
existing cluster (``address``): Ray schedules them, nothing here does.  Every finished batch is
written at once as ``parts/<batch key>.parquet`` under the output directory, so an interrupted
sweep resumes without redoing a finished run (a run is known by the hash of its inputs);
:func:`collect` joins the parts into ``runs.parquet`` and ``runs.csv``, in run order.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ptc_bringup.errors import NoFinishedRunsError
from ptc_bringup.run_checks import tracking_problems
from ptc_bringup.sweep.batch import BatchRun, run_batch
from ptc_bringup.sweep.spec import RunInputs, batch_groups, default_arm, load_task_cached
from ptc_msgs_util.metrics import (
    error_norm_at,
    largest_finite,
    law_times,
    settling_times,
    summarize,
)

PARTS_DIR = "parts"


def floats(values) -> np.ndarray:
    """Values as floats, None (a figure with no samples) as NaN."""
    return np.array([math.nan if v is None else float(v) for v in values])


def run_row(inputs: RunInputs, result: BatchRun, band_deg: float) -> dict[str, Any]:
    """One row of the table: the run's inputs and its summary figures.

    Errors in deg; ``e_norm_*``: |q - q_r| over the seven joints at t = 0, zeta T and T;
    ``*_ratio``: those over |e(0)|; ``e_joint_*``: the largest joint's |e_i| at 0 and T, and
    their ratio; ``settling_time_s``: the slowest joint's (NaN if one
    never settles in ``band_deg``); ``settling_time_norm_s``: from when |e(t)| stays inside
    ``band_deg``; ``peak_torque_ratio``: the largest peak |tau| / limit; ``problems``: why
    the run failed, ``; ``-separated (:func:`~ptc_bringup.run_checks.run_problems`; empty:
    it did not).
    """
    run = result.run
    terminal, clip = law_times(run)
    summary = summarize(run, terminal, clip, band_deg)
    row: dict[str, Any] = {"run": inputs.index, "run_key": inputs.key}
    for field, value in inputs.values.items():
        if field == "offset_direction":
            row.update({f"offset_direction_{j}": float(x) for j, x in enumerate(value)})
        else:
            row[field] = value
    row["waypoints"] = inputs.values["waypoints"] or "pick-and-place"
    row["duration_s"] = float(run.time_s[-1] - run.time_s[0])
    initial = float(np.degrees(error_norm_at(run, 0.0)))
    row["e_norm_0_deg"] = initial
    row["e_norm_zeta_T_deg"] = float(np.degrees(error_norm_at(run, clip)))
    row["e_norm_T_deg"] = float(np.degrees(error_norm_at(run, terminal)))
    row["e_zeta_T_ratio"] = row["e_norm_zeta_T_deg"] / initial if initial else math.nan
    row["e_T_ratio"] = row["e_norm_T_deg"] / initial if initial else math.nan
    # Per joint: the largest |e_i(T)| over the largest |e_i(0)| (a random direction leaves
    # some joints a tiny offset: their own ratio would say nothing).
    at_t = int(np.searchsorted(run.time_s, terminal - 1e-12))
    largest_initial = float(np.degrees(np.abs(run.error[0]).max()))
    row["e_joint_0_max_deg"] = largest_initial
    row["e_joint_T_max_deg"] = float(np.degrees(np.abs(run.error[at_t]).max())) \
        if at_t < run.num_samples else math.nan
    row["e_joint_T_ratio"] = row["e_joint_T_max_deg"] / largest_initial if largest_initial \
        else math.nan
    after_zeta = floats(summary.max_abs_error_after_zeta_t_deg)
    after_t = floats(summary.max_abs_error_after_t_deg)
    row["max_abs_error_after_zeta_T_deg"] = largest_finite(after_zeta)
    row["max_abs_error_after_T_deg"] = largest_finite(after_t)  # NaN: the run ends before T
    settling = summary.settling_time_s
    row["settling_time_s"] = math.nan if any(s is None for s in settling) else max(settling)
    norm_settling = settling_times(run.time_s, np.degrees(np.linalg.norm(run.error, axis=1))
                                   [:, None], band_deg)[0]
    row["settling_time_norm_s"] = math.nan if norm_settling is None else norm_settling
    peak = floats(summary.peak_abs_torque_nm)
    row["peak_torque_ratio"] = largest_finite(peak / np.asarray(summary.torque_limit_nm))
    row["saturated_fraction"] = largest_finite(floats(summary.saturated_fraction))
    row["max_torque_step_nm"] = largest_finite(floats(summary.max_torque_step_nm))
    for joint, e_zeta, e_t, p in zip(summary.joints, after_zeta, after_t, peak, strict=True):
        row[f"max_abs_error_after_zeta_T_deg.{joint}"] = float(e_zeta)
        row[f"max_abs_error_after_T_deg.{joint}"] = float(e_t)
        row[f"peak_abs_torque_nm.{joint}"] = float(p)
    row["plant_limit_hits"] = result.plant_limit_hits
    row["command_timeouts"] = result.timeouts
    row["expired_at_T"] = result.expired
    row["problems"] = "; ".join(tracking_problems(summary, run, result.plant_limit_hits))
    return row


#: Band of a sweep's settling times, deg.  The pick-and-place is still moving after T, and
#: with the paper's disturbance the clipped law's error in motion reaches 2.2 deg on the light
#: right_w2 (``ptc simulate``, paper's scenario): a band below that (0.2 deg, simulate's) is
#: never settled into, and the figure would say nothing about the offset.
SWEEP_SETTLING_BAND_DEG = 3.0


def simulate_batch(runs: list[RunInputs], band_deg: float = SWEEP_SETTLING_BAND_DEG
                   ) -> tuple[list[dict[str, Any]], float, float]:
    """Simulate one batch (runs sharing :func:`batch_groups`' key) in this process.

    Returns:
        The rows, the simulated seconds of all runs, the wall time of the loop, s.
    """
    task = load_task_cached(runs[0].values["waypoints"])
    scenarios = [dataclasses.replace(r.scenario(), gripper_events=task.gripper_events)
                 for r in runs]
    start = task.reference.sample(0.0).position
    result = run_batch(scenarios, task.reference, default_arm(),
                       q0=np.array([start + r.offset_rad for r in runs]))
    rows = [run_row(inputs, run, band_deg) for inputs, run in zip(runs, result.runs, strict=True)]
    return rows, result.simulated_s, result.wall_time_s


def batch_name(runs: list[RunInputs]) -> str:
    """A batch's file name: the hash of its runs' keys."""
    return hashlib.sha256(",".join(r.key for r in runs).encode()).hexdigest()[:16]


def finished_keys(output: Path) -> set[str]:
    """The run keys already written under ``output/parts``."""
    import pyarrow.parquet as pq

    keys: set[str] = set()
    for part in sorted((output / PARTS_DIR).glob("*.parquet")):
        keys.update(pq.read_table(part, columns=["run_key"]).column("run_key").to_pylist())
    return keys


def _write_part(output: Path, name: str, rows: list[dict[str, Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    parts = output / PARTS_DIR
    parts.mkdir(parents=True, exist_ok=True)
    temporary = parts / f".{name}.parquet.tmp"
    pq.write_table(pa.Table.from_pylist(rows), temporary)
    temporary.replace(parts / f"{name}.parquet")  # atomic: a part is whole or absent


def _start_ray(workers: int | None, address: str | None) -> int:
    """Ray started here (or joined at ``address``) unless it runs already; its CPUs."""
    import ray

    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
        else:
            ray.init(num_cpus=workers or os.cpu_count(), include_dashboard=False,
                     log_to_driver=False, configure_logging=False)
    return max(1, int(ray.cluster_resources().get("CPU", 1)))


def _ray_batches(batches: list[list[RunInputs]], band_deg: float
                 ) -> Iterable[tuple[list[RunInputs], tuple]]:
    """Each batch as a Ray task (one CPU); yields (batch, result) as tasks finish."""
    import ray

    remote = ray.remote(num_cpus=1)(simulate_batch)
    pending = {remote.remote(batch, band_deg): batch for batch in batches}
    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for reference in ready:
                yield pending.pop(reference), ray.get(reference)
    finally:
        for reference in pending:
            ray.cancel(reference)


def run_sweep(runs: list[RunInputs], output: Path, batch_size: int = 64,
              workers: int | None = None, address: str | None = None,
              band_deg: float = SWEEP_SETTLING_BAND_DEG,
              progress: Callable[[int, float], None] | None = None,
              on_start: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """Simulate every run not yet under ``output/parts``; write each batch as it finishes.

    Args:
        runs: the sweep's runs (:func:`~ptc_bringup.sweep.spec.load_spec`).
        output: the sweep's directory.
        batch_size: runs per batch (per vectorised loop); smaller batches where that keeps
            every CPU busy (:func:`~ptc_bringup.sweep.spec.batch_groups`).
        workers: 1 runs the batches in this process; otherwise Ray with this many CPUs
            (None: every core of the machine; ignored with ``address``).
        address: an existing Ray cluster's address.
        band_deg: band of the settling time, deg.
        progress: called with (runs, simulated seconds) after each batch.
        on_start: called with (runs to do, runs already done).

    Returns:
        Counts and timing: ``runs``, ``skipped`` (done before), ``batches``,
        ``simulated_s``, ``wall_s``, ``loop_s`` (sum of the batches' loop times).
    """
    output.mkdir(parents=True, exist_ok=True)
    done = finished_keys(output)
    todo = [run for run in runs if run.key not in done]
    in_process = workers == 1 and address is None
    cpus = 1 if in_process or not todo else _start_ray(workers, address)
    batches = batch_groups(todo, batch_size, cpus)
    if on_start:
        on_start(len(todo), len(runs) - len(todo))
    started = time.perf_counter()
    simulated = loop = 0.0
    if in_process:
        results = ((batch, simulate_batch(batch, band_deg)) for batch in batches)
    else:
        results = _ray_batches(batches, band_deg)
    for batch, (rows, batch_simulated, batch_loop) in results:
        _write_part(output, batch_name(batch), rows)
        simulated += batch_simulated
        loop += batch_loop
        if progress:
            progress(len(batch), batch_simulated)
    return {"runs": len(todo), "skipped": len(runs) - len(todo), "batches": len(batches),
            "simulated_s": simulated, "wall_s": time.perf_counter() - started, "loop_s": loop}


def collect(output: Path, runs: list[RunInputs] | None = None):
    """The sweep's table (a pyarrow Table, in run order) from its parts.

    Also written as ``runs.parquet`` and ``runs.csv``.  With ``runs``, only those (by key),
    indexed as given.
    """
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    parts = sorted((output / PARTS_DIR).glob("*.parquet"))
    if not parts:
        raise NoFinishedRunsError(f"{output}: no finished runs ({PARTS_DIR}/ is empty)")
    table = pa.concat_tables([pq.read_table(part) for part in parts], promote_options="default")
    if runs is not None:
        index = {run.key: run.index for run in runs}
        keys = table.column("run_key").to_pylist()
        keep = [i for i, key in enumerate(keys) if key in index]
        table = table.take(keep)
        table = table.set_column(table.schema.get_field_index("run"), "run",
                                 pa.array([index[keys[i]] for i in keep], pa.int64()))
        # a run done twice (same inputs in two sweeps' parts) is kept once
        _, first = np.unique(np.asarray(table.column("run")), return_index=True)
        table = table.take(np.sort(first))
    table = table.take(pc.sort_indices(table, [("run", "ascending")]))
    pq.write_table(table, output / "runs.parquet")
    pcsv.write_csv(table, output / "runs.csv")
    return table
