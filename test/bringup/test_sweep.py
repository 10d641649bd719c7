"""``ptc sweep`` (issue 10, part 1).

Batched runs equal single runs, Ray equals in-process, resuming redoes nothing, and bad
specs name their field.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest

from ptc_baxter_sim.plant import Disturbance
from ptc_bringup.cli import main
from ptc_bringup.errors import SpecError
from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_bringup.sweep import engine
from ptc_bringup.sweep.batch import run_batch
from ptc_bringup.sweep.spec import batch_groups, expand_spec, load_spec
from ptc_controller.law import GainSchedule, PrescribedTimeParams
from ptc_controller.sampled_data import zeta_limit
from ptc_msgs_util.arm_model import ModelMismatch
from ptc_trajectory.pick_and_place import pick_and_place_task

#: A batched run and its single run agree to this, rad (observed ~1e-15).
BATCH_TOLERANCE_RAD = 1e-9
DURATION_S = 3.0


@pytest.fixture(scope="module")
def task():
    return pick_and_place_task()


def _scenario(task, **changes) -> Scenario:
    return dataclasses.replace(Scenario(duration_s=DURATION_S,
                                        gripper_events=task.gripper_events), **changes)


def _assert_same_run(batched, single, until_s: float = math.inf) -> None:
    keep = single.time_s < until_s
    np.testing.assert_allclose(batched.position[keep], single.position[keep], rtol=0,
                               atol=BATCH_TOLERANCE_RAD)
    np.testing.assert_allclose(batched.velocity[keep], single.velocity[keep], rtol=0,
                               atol=1e-6)
    assert np.array_equal(np.isnan(batched.command_torque[keep]),
                          np.isnan(single.command_torque[keep]))  # the same ticks answered
    np.testing.assert_allclose(batched.applied_torque[keep], single.applied_torque[keep],
                               rtol=0, atol=1e-6)
    np.testing.assert_allclose(batched.diagnostics["mu1"][keep],
                               single.diagnostics["mu1"][keep], rtol=1e-12)


LAWS = {
    "paper": {},
    "short T, late clip": {"law": PrescribedTimeParams(terminal_time_s=2.0, zeta=0.7)},
    "fixed-gain baseline, biased disturbance": {
        "law": PrescribedTimeParams(schedule=GainSchedule.FIXED),
        "disturbance": Disturbance(0.3, 2.0, 0.05)},
    "other gains": {"law": PrescribedTimeParams(k_plus_theta=9.0, eta=0.02, alpha=3.0)},
    "large offset onto a joint stop": {"initial_offset_deg": -60.0},
    "no disturbance, small offset": {"disturbance": Disturbance(0.0, 0.0, 0.0),
                                     "initial_offset_deg": 3.0},
}


def test_every_run_of_a_batch_is_its_single_run(model, task):
    scenarios = [_scenario(task, **changes) for changes in LAWS.values()]
    batch = run_batch(scenarios, task.reference, model)
    hit_a_stop = False
    for name, scenario, run in zip(LAWS, scenarios, batch.runs, strict=True):
        single = run_offline(scenario, task.reference, model)
        _assert_same_run(run.run, single.run)
        assert run.plant_limit_hits == single.plant_limit_hits, name
        assert run.timeouts == single.robot.timeouts, name
        assert np.array_equal(run.run.carrying, single.run.carrying), name
        hit_a_stop |= single.plant_limit_hits > 0
    assert hit_a_stop  # the stop's per-run path was exercised


@pytest.mark.parametrize("shared", [
    {"mismatch": ModelMismatch(1.2, 0.02, 0.3)},
    {"delay_ticks": 3},
    {"dt_s": 2e-3},
], ids=["mismatch", "delay 3 ticks", "500 Hz"])
def test_batches_share_the_plant_step_and_delay_of_their_runs(model, task, shared):
    scenarios = [_scenario(task, **shared),
                 _scenario(task, **shared, initial_offset_deg=-10.0,
                           law=PrescribedTimeParams(zeta=0.3))]
    batch = run_batch(scenarios, task.reference, model)
    for scenario, run in zip(scenarios, batch.runs, strict=True):
        _assert_same_run(run.run, run_offline(scenario, task.reference, model).run)


def test_the_unclipped_law_matches_until_its_gain_passes_the_sampled_data_limit(model, task):
    """The unclipped law (9): equal runs until its gain passes check-rate's limit.

    Past that limit the sampled loop is unstable: rounding differences (1e-16) grow
    ~1e12-fold in 0.1 s, so runs agree only before it.  Then the controller stops at T and
    the robot holds (its timeout), in both.
    """
    law = PrescribedTimeParams(terminal_time_s=2.0, schedule=GainSchedule.UNCLIPPED)
    scenario = _scenario(task, law=law)
    batch = run_batch([scenario, _scenario(task)], task.reference, model)
    single = run_offline(scenario, task.reference, model)
    stable_until = zeta_limit(law, scenario.dt_s, scenario.delay_ticks) * law.terminal_time_s
    assert 0.5 * law.terminal_time_s < stable_until < law.terminal_time_s
    _assert_same_run(batch.runs[0].run, single.run, until_s=stable_until)
    commanded = ~np.isnan(batch.runs[0].run.command_torque).any(axis=1)
    assert np.array_equal(commanded, ~np.isnan(single.run.command_torque).any(axis=1))
    assert batch.runs[0].run.time_s[commanded].max() < law.terminal_time_s
    assert batch.runs[0].expired and not single.controller.commanding
    assert batch.runs[0].timeouts == single.robot.timeouts == 1
    _assert_same_run(batch.runs[1].run, run_offline(_scenario(task), task.reference,
                                                    model).run)


def test_a_batch_refuses_runs_that_cannot_share_it(model, task):
    with pytest.raises(ValueError, match="must share"):
        run_batch([_scenario(task), _scenario(task, delay_ticks=2)], task.reference, model)
    with pytest.raises(ValueError, match="payload"):
        run_batch([_scenario(task, payload_mass_kg=0.5)], task.reference, model)


def test_a_row_of_the_sweep_is_ptc_simulate_with_the_same_inputs(tmp_path):
    spec = tmp_path / "one.yaml"
    spec.write_text("duration_s: 3\nfixed: {zeta: 0.5, disturbance_bias_nm: 0.05, "
                    "offset_deg: 15}\n")
    assert main(["sweep", str(spec), "-o", str(tmp_path / "out"), "--workers", "1",
                 "--no-figures", "--settling-band-deg", "0.2"]) == 0
    row = pq.read_table(tmp_path / "out" / "runs.parquet").to_pylist()[0]
    assert main(["simulate", "--duration", "3", "--zeta", "0.5", "--bias", "0.05",
                 "--offset-deg", "15", "--json", str(tmp_path / "simulate.json")]) == 0
    simulated = json.loads((tmp_path / "simulate.json").read_text())
    joints = simulated["joints"]
    for key, column in (("after_zeta_T", "max_abs_error_after_zeta_T_deg"),
                        ("after_T", "max_abs_error_after_T_deg")):
        expected = [math.nan if v is None else v for v in simulated["max_abs_error_deg"][key]]
        np.testing.assert_allclose([row[f"{column}.{j}"] for j in joints], expected,
                                   rtol=1e-9, atol=1e-9)  # NaN: the run ends before T
    np.testing.assert_allclose([row[f"peak_abs_torque_nm.{j}"] for j in joints],
                               simulated["peak_abs_torque_nm"], rtol=1e-9)
    settled = [s for s in simulated["settling_time_s"] if s is not None]
    expected = max(settled) if len(settled) == len(joints) else math.nan
    assert row["settling_time_s"] == pytest.approx(expected, nan_ok=True)
    assert row["plant_limit_hits"] == simulated["plant_limit_hits"]
    assert row["problems"] == "; ".join(simulated["problems"])  # one rule
    assert row["e_norm_0_deg"] == pytest.approx(15.0 * math.sqrt(7), rel=1e-9)


def test_a_sweep_marks_a_run_that_diverged_and_still_exits_0(tmp_path, capsys):
    """The fixed-gain baseline with 20 % heavier links falls onto its stops after ~4.5 s."""
    spec = tmp_path / "heavy.yaml"
    spec.write_text("duration_s: 6\nfixed: {gain_schedule: fixed}\n"
                    "grid: {mass_scale: [1.0, 1.2]}\n")
    assert main(["sweep", str(spec), "-o", str(tmp_path / "out"), "--workers", "1",
                 "--no-figures"]) == 0
    printed = capsys.readouterr()
    exact, heavy = pq.read_table(tmp_path / "out" / "runs.parquet").to_pylist()
    assert exact["problems"] == ""
    assert heavy["plant_limit_hits"] > 0 and "diverged: max |e| after zeta T" in \
        heavy["problems"] and "ended on a joint stop" in heavy["problems"]
    assert "note: 1 of 2 runs failed (left the joint range, diverged or saturated): run 1;" \
        in printed.out
    assert "warning" not in printed.err  # 6 s: T is reached


SMALL_SPEC = """
seed: 5
samples: 2
duration_s: 1.5
grid: {gain_schedule: [clipped, fixed], terminal_time_s: [1.0, 2.0]}
random: {offset_deg: {uniform: [5, 25]}, offset_direction: random}
"""


def _rows(table) -> list[dict]:
    return [{k: ("nan" if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
            for r in table.to_pylist()]


def test_a_sweep_on_a_local_ray_instance_gives_the_in_process_table(tmp_path):
    ray = pytest.importorskip("ray")
    spec = tmp_path / "small.yaml"
    spec.write_text(SMALL_SPEC)
    runs = load_spec(spec)
    assert len(runs) == 8
    engine.run_sweep(runs, tmp_path / "here", batch_size=8, workers=1)
    in_process = engine.collect(tmp_path / "here", runs)
    try:
        stats = engine.run_sweep(runs, tmp_path / "ray", batch_size=3, workers=2)
        assert ray.is_initialized()  # Ray really ran the batches
    finally:
        ray.shutdown()
    assert stats["batches"] == 3 and stats["runs"] == 8
    on_ray = engine.collect(tmp_path / "ray", runs)
    assert _rows(on_ray) == _rows(in_process)
    from ptc_bringup.sweep.figures import baseline_pairs

    assert len(baseline_pairs(on_ray)) == 4  # each clipped run has its fixed-gain twin
    csv_lines = (tmp_path / "ray" / "runs.csv").read_text().splitlines()
    assert len(csv_lines) == 1 + len(runs)


def test_an_interrupted_sweep_resumes_without_redoing_finished_runs(tmp_path, monkeypatch):
    spec = tmp_path / "small.yaml"
    spec.write_text(SMALL_SPEC)
    runs = load_spec(spec)
    engine.run_sweep(runs, tmp_path / "whole", batch_size=4, workers=1)
    whole = engine.collect(tmp_path / "whole", runs)

    simulated: list[int] = []
    real = engine.simulate_batch

    def interrupted_after_one_batch(batch, band_deg):
        if simulated:
            raise KeyboardInterrupt
        simulated.extend(r.index for r in batch)
        return real(batch, band_deg)

    monkeypatch.setattr(engine, "simulate_batch", interrupted_after_one_batch)
    with pytest.raises(KeyboardInterrupt):
        engine.run_sweep(runs, tmp_path / "resumed", batch_size=4, workers=1)
    assert len(engine.finished_keys(tmp_path / "resumed")) == 4

    redone: list[int] = []

    def counting(batch, band_deg):
        redone.extend(r.index for r in batch)
        return real(batch, band_deg)

    monkeypatch.setattr(engine, "simulate_batch", counting)
    stats = engine.run_sweep(runs, tmp_path / "resumed", batch_size=4, workers=1)
    assert stats["skipped"] == 4 and sorted(redone + simulated) == list(range(8))
    assert not set(redone) & set(simulated)
    assert _rows(engine.collect(tmp_path / "resumed", runs)) == _rows(whole)


def test_the_spec_expands_to_its_grid_and_draws_reproducibly(model, tmp_path):
    document = {"seed": 2, "samples": 3, "grid": {"zeta": [0.3, 0.5], "delay_ticks": [1, 2]},
                "random": {"offset_deg": {"uniform": [10, 60]}, "offset_direction": "random",
                           "disturbance_bias_nm": {"choice": [0.0, 0.05]}},
                "fixed": {"k_plus_theta": 7}}
    runs = expand_spec(document, tmp_path, model)
    assert len(runs) == 2 * 2 * 3
    assert {(r.values["zeta"], r.values["delay_ticks"]) for r in runs} == \
        {(0.3, 1), (0.3, 2), (0.5, 1), (0.5, 2)}
    assert all(r.values["k_plus_theta"] == 7 for r in runs)
    start = pick_and_place_task().reference.sample(0.0).position
    for run in runs:  # every random start inside the limits; directions at most 1
        q0 = start + run.offset_rad
        assert np.all((q0 >= model.position_lower) & (q0 <= model.position_upper))
        assert max(abs(x) for x in run.values["offset_direction"]) == pytest.approx(1.0)
    for sample in range(3):  # one draw per sample, the same at every grid point
        drawn = {json.dumps([r.values[f] for f in ("offset_deg", "offset_direction",
                                                     "disturbance_bias_nm")])
                 for r in runs[4 * sample:4 * sample + 4]}
        assert len(drawn) == 1
    again = expand_spec(document, tmp_path, model)
    assert [r.key for r in again] == [r.key for r in runs]
    assert len({r.key for r in runs}) == len(runs)
    # batches: one per (delay) group, the runs sharing everything the loop shares
    groups = batch_groups(runs, batch_size=4)
    assert all(len({r.values["delay_ticks"] for r in g}) == 1 for g in groups)
    assert sorted(r.index for g in groups for r in g) == list(range(len(runs)))


@pytest.mark.parametrize(("runs", "batch_size", "cpus", "sizes"), [
    (40, 128, 2, [20, 20]),  # a sweep smaller than a batch still uses both cores
    (20, 128, 2, [20]),  # ... unless its halves would be below MIN_SPLIT_BATCH
    (300, 128, 2, [100, 100, 100]),  # full batches, cut evenly
    (40, 128, 1, [40]),  # in-process: one batch
])
def test_batches_spread_a_small_sweep_over_the_cpus(model, tmp_path, runs, batch_size, cpus,
                                                    sizes):
    document = {"samples": runs, "random": {"offset_deg": {"uniform": [5, 10]}}}
    expanded = expand_spec(document, tmp_path, model)
    assert [len(b) for b in batch_groups(expanded, batch_size, cpus)] == sizes


@pytest.mark.parametrize(("document", "message"), [
    ({"grid": {"zeta": [0.3, 1.5]}}, r"run 1 \(grid.zeta\[1\]\): zeta must be in \(0, 1\)"),
    ({"grid": {"zetta": [0.3]}}, r"grid.zetta: unknown field"),
    ({"bogus": 1}, r"unknown field\(s\) \['bogus'\]"),
    ({"fixed": {"terminal_time_s": "six"}}, r"fixed.terminal_time_s: a finite number"),
    ({"random": {"eta": {"gauss": [0, 1]}}}, r"random.eta: unknown distribution 'gauss'"),
    ({"random": {"eta": {"uniform": [1]}}}, r"random.eta.uniform: two numbers"),
    ({"fixed": {"gain_schedule": "adaptive"}}, r"fixed.gain_schedule: one of"),
    ({"fixed": {"offset_direction": [1, 0, 0]}}, r"fixed.offset_direction: 'all', 'random'"),
    ({"grid": {"offset_deg": [20, 120]}}, r"run 1 \(grid.offset_deg\[1\]\): offset_deg 120 "
                                          r"along offset_direction puts right_\w+ at"),
    ({"fixed": {"waypoints": "nowhere.yaml"}}, r"fixed.waypoints: no waypoint file"),
    ({"grid": {"delay_ticks": [1.5]}}, r"grid.delay_ticks\[0\]: an integer"),
    ({"samples": 0}, r"samples: an integer >= 1"),
    ({"grid": {"offset_direction": ["all", "random"]}}, r"grid.offset_direction: 'random' is "
                                                        r"drawn per sample"),
    ({"fixed": {"zeta": 0.3}, "grid": {"zeta": [0.4]}}, r"grid.zeta: already given in fixed"),
])
def test_a_bad_spec_is_an_error_that_names_the_field(model, tmp_path, document, message):
    with pytest.raises(SpecError, match=message):
        expand_spec(document, tmp_path, model)


def test_ptc_sweep_writes_the_table_and_figures_and_refuses_a_bad_spec(tmp_path, capsys):
    spec = tmp_path / "tiny.yaml"
    spec.write_text("duration_s: 1.2\ngrid: {gain_schedule: [clipped, fixed]}\n")
    assert main(["sweep", str(spec), "-o", str(tmp_path / "out"), "--workers", "1"]) == 0
    out = tmp_path / "out"
    assert (out / "runs.csv").is_file() and (out / "spec.yaml").is_file()
    for name in ("error_ratios", "settling", "torque", "baseline"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 10_000
    printed = capsys.readouterr()
    assert "2 runs, 0 already done, 2 to run" in printed.out
    assert "2/2 runs" in printed.err
    # again: everything is done already
    assert main(["sweep", str(spec), "-o", str(out), "--workers", "1", "--no-figures"]) == 0
    assert "2 already done, 0 to run" in capsys.readouterr().out
    bad = tmp_path / "bad.yaml"
    bad.write_text("grid: {zeta: [2]}\n")
    assert main(["sweep", str(bad), "-o", str(tmp_path / "bad"), "--workers", "1"]) == 2
    assert "ptc sweep: error: run 0 (grid.zeta[0]): zeta must be in (0, 1)" in \
        capsys.readouterr().err
