"""What ``ptc paper`` runs, through the library functions the other commands call.

The offline loop (:func:`~ptc_bringup.offline_loop.run_offline`) for each case, ``ptc demo
--lockstep`` (:func:`ptc_bringup.demo.command.run` with its own parser's arguments), Theorem 1's
check (``ptc check-gains``' functions), the sampled-data limit (``ptc check-rate``'s) and a
sweep (:func:`~ptc_bringup.sweep.engine.run_sweep` on a spec written beside the report, so
its command line can be pasted).  Each result carries the ``ptc`` command line that measures
it, with the flags of the variant being judged.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ptc_bringup.check_rate import inertia_scales
from ptc_bringup.demo import command as demo
from ptc_bringup.errors import PaperCheckError
from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_bringup.paper.claims import JointErrors, TorqueFigures
from ptc_bringup.scenario_args import add_scenario_arguments, gain_params
from ptc_controller.gain_conditions import GainCheck, check_gains, estimate_lambda_m
from ptc_controller.law import PrescribedTimeParams
from ptc_controller.sampled_data import zeta_limit
from ptc_msgs_util.arm_model import ArmModel, ModelMismatch
from ptc_msgs_util.metrics import TrackingSummary, error_norm_at, max_abs_after, summarize
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import PiecewiseQuintic

#: The control rates of ``check-rate`` the report gives: Baxter's default 100 Hz, the real
#: robot's 800 Hz and the simulated 1 kHz.
RATES_HZ = (100.0, 800.0, 1000.0)
#: Flags of the offline loop only: a ROS run cannot take them.
OFFLINE_ONLY = ("dt", "delay_ticks", "urdf")


@dataclass
class CaseRun:
    """One run: its series, figures and the command that repeats it.

    Attributes:
        label: what it is ("offline, D = 0.1 sin 5t").
        run: the aligned series.
        summary: ``ptc simulate``'s per-joint figures.
        ratio_at_t: |e(T)| / |e(0)| (NaN: the run ends before T).
        command: the ``ptc`` command line.
    """

    label: str
    run: RunData
    summary: TrackingSummary
    ratio_at_t: float
    command: str

    def worst_after(self, start_s: float) -> tuple[float, str]:
        """The largest joint's max |e| from ``start_s`` on, deg, and that joint."""
        per_joint = max_abs_after(self.run.time_s, np.degrees(self.run.error), start_s - 1e-12)
        if per_joint[0] is None:
            return math.nan, "none"
        j = int(np.argmax(per_joint))
        return per_joint[j], self.run.joint_names[j]

    def joint_errors_at(self, t_s: float) -> JointErrors:
        """Per-joint |e_i| at the first sample at or after ``t_s`` and at the start, deg.

        NaN where the run ends before ``t_s``.
        """
        index = int(np.searchsorted(self.run.time_s, t_s - 1e-12))
        joints = tuple(self.run.joint_names)
        initial = tuple(float(v) for v in np.degrees(np.abs(self.run.error[0])))
        if index >= self.run.num_samples:
            return JointErrors(self.label, joints, (math.nan,) * len(joints), initial)
        at = tuple(float(v) for v in np.degrees(np.abs(self.run.error[index])))
        return JointErrors(self.label, joints, at, initial)

    def mean_error_after(self, start_s: float) -> np.ndarray:
        """Per joint, the mean error (signed) from ``start_s`` on, deg (NaN: no sample)."""
        after = self.run.time_s >= start_s - 1e-12
        if not after.any():
            return np.full(len(self.run.joint_names), math.nan)
        return np.degrees(self.run.error[after].mean(axis=0))

    def torque_figures(self) -> TorqueFigures:
        """The worst joint's peak, saturated share and largest step, shares of its limit."""
        s = self.summary
        limit = np.asarray(s.torque_limit_nm, dtype=float)
        joints = list(self.run.joint_names)

        def worst(values) -> tuple[float, str]:
            values = np.asarray(values, dtype=float)
            if not np.isfinite(values).any():
                return math.nan, "none"
            j = int(np.nanargmax(values))
            return float(values[j]), joints[j]

        peak = worst(np.asarray(s.peak_abs_torque_nm, dtype=float) / limit)
        saturated = worst(s.saturated_fraction)
        step = worst(np.asarray(s.max_torque_step_nm, dtype=float) / limit)
        return TorqueFigures(*peak, *saturated, *step)


def _norm_ratio_at(run: RunData, t_s: float) -> float:
    initial = error_norm_at(run, run.time_s[0])
    return error_norm_at(run, t_s) / initial if initial else math.nan


def case_of(label: str, run: RunData, law: PrescribedTimeParams, command: str) -> CaseRun:
    """The figures of a run of the law ``law``."""
    summary = summarize(run, law.terminal_time_s, law.clip_time_s)
    return CaseRun(label, run, summary, _norm_ratio_at(run, law.terminal_time_s), command)


def scenario_parser() -> argparse.ArgumentParser:
    """A parser of the scenario flags only (their defaults, their option strings)."""
    parser = argparse.ArgumentParser(add_help=False)
    add_scenario_arguments(parser)
    return parser


def scenario_argv(args: argparse.Namespace, skip: tuple[str, ...] = ()) -> list[str]:
    """The scenario flags of ``args`` that differ from their defaults, as a command line."""
    argv = []
    for action in scenario_parser()._actions:
        if action.dest in skip or not action.option_strings:
            continue
        value = getattr(args, action.dest, action.default)
        if value == action.default:
            continue
        flag = max(action.option_strings, key=len)
        if action.nargs == 0:  # a switch (store_true)
            argv.append(flag)
        else:
            argv += [flag, str(value)]
    return argv


def command_line(*words) -> str:
    """``ptc ...`` as a shell would take it."""
    return " ".join(shlex.quote(str(word)) for word in ("ptc", *words))


def with_flags(argv: list[str], **values) -> list[str]:
    """``argv`` with ``--name value`` set (replaced where present); None removes it."""
    out = list(argv)
    for name, value in values.items():
        flag = "--" + name.replace("_", "-")
        if flag in out:
            index = out.index(flag)
            del out[index:index + 2]
        if value is not None:
            out += [flag, f"{value:g}" if isinstance(value, float) else str(value)]
    return out


def offline_case(label: str, scenario: Scenario, reference: PiecewiseQuintic,
                 model: ArmModel, argv: list[str]) -> CaseRun:
    """``ptc simulate`` of ``scenario`` (``argv``: its flags, for the command line)."""
    result = run_offline(scenario, reference, model)
    result.run.label = label
    return case_of(label, result.run, scenario.law, command_line("simulate", *argv))


def variant(scenario: Scenario, **changes) -> Scenario:
    """The scenario with some fields replaced (disturbance, mismatch, duration, payload)."""
    return dataclasses.replace(scenario, **changes)


def ros_lockstep(label: str, argv: list[str], out_dir: Path, law: PrescribedTimeParams,
                 domain_id: int | None) -> CaseRun | None:
    """``ptc demo --lockstep`` (the demo's own entry and parser), read back from its bag.

    None if the demo failed (it has said why on stderr).
    """
    parser = argparse.ArgumentParser(prog="ptc demo")
    demo.add_arguments(parser)
    extra = ["--lockstep", "--no-plots", "--output", str(out_dir)]
    if domain_id is not None:
        extra += ["--domain-id", str(domain_id)]
    if demo.run(parser.parse_args([*argv, *extra])) != 0:
        return None
    from ptc_controller.parameters import LAW_PARAMETERS
    from ptc_msgs_util.bag import read_run
    from ptc_msgs_util.parameters import defaults

    run = read_run(out_dir / "bag", label=label, law_defaults=defaults(LAW_PARAMETERS))
    return case_of(label, run, law, command_line("demo", "--lockstep", *argv))


def largest_difference(a: TrackingSummary, b: TrackingSummary) -> float:
    """The largest per-joint difference of max |e| after zeta T, deg (NaN: none)."""
    pairs = [(x, y) for x, y in zip(a.max_abs_error_after_zeta_t_deg,
                                    b.max_abs_error_after_zeta_t_deg, strict=True)
             if x is not None and y is not None]
    return max((abs(x - y) for x, y in pairs), default=math.nan)


@dataclass(frozen=True)
class GainsResult:
    check: GainCheck
    lambda_m: float
    k_plus_theta: float
    command: str


def theorem_gains(args: argparse.Namespace, mass_scale: float, samples: int) -> GainsResult:
    """``ptc check-gains``: lambda_M sampled, then (23)-(24)."""
    estimate = ArmModel()
    plant = estimate.with_mismatch(ModelMismatch(mass_scale))
    sampled = estimate_lambda_m(plant, estimate, samples, 0)
    argv = [*gain_argv(args), *(["--mass-scale", f"{mass_scale:g}"] if mass_scale != 1 else []),
            "--samples", str(samples)]
    return GainsResult(check_gains(gain_params(args), sampled.lambda_m), sampled.lambda_m,
                       args.k_theta, command_line("check-gains", *argv))


def gain_argv(args: argparse.Namespace) -> list[str]:
    """The gain flags (check-gains, check-rate take only these) that differ from defaults."""
    return [word for pair in zip(*[iter(scenario_argv(args))] * 2, strict=False)
            if pair[0] in ("--terminal-time", "--k-theta", "--eta", "--alpha")
            for word in pair]


def rate_limits(args: argparse.Namespace, samples: int) -> tuple[dict[float, float], str]:
    """``ptc check-rate`` at :data:`RATES_HZ`: rate -> the largest stable zeta."""
    mismatch = ModelMismatch(args.mass_scale, args.rotor_inertia)
    scales = inertia_scales(mismatch, samples)
    bounds = (float(scales.min()), float(scales.max()))
    limits = {rate: zeta_limit(gain_params(args), 1.0 / rate, args.delay_ticks, bounds)
              for rate in RATES_HZ}
    periods = [word for rate in RATES_HZ for word in ("--period", f"{1.0 / rate:g}")]
    extra = [*gain_argv(args)]
    if args.delay_ticks != 1:
        extra += ["--delay-ticks", str(args.delay_ticks)]
    if not mismatch.is_exact:
        extra += ["--mass-scale", f"{args.mass_scale:g}", "--rotor-inertia",
                  f"{args.rotor_inertia:g}", "--samples", str(samples)]
    return limits, command_line("check-rate", *periods, *extra)


#: Random tasks of the Monte Carlo: each distinct posture of the built-in pick-and-place
#: moved by up to this on every joint, rad (the timing and the gripper events kept).
TASK_SPREAD_RAD = 0.15
#: Draws of a random task before giving up on one (a posture out of range or past 80 % of a
#: torque limit is drawn again).
TASK_REDRAWS = 200


def random_tasks(out_dir: Path, count: int, seed: int = 0,
                 spread_rad: float = TASK_SPREAD_RAD) -> list[Path]:
    """``count`` admissible variants of the built-in task, written as waypoint files.

    Each distinct posture moved uniformly by up to ``spread_rad`` on every joint, inside the
    joint limits; a task is kept when its reference stays in range, under the velocity
    limits and within 80 % of every torque limit (the trajectory node's own rule).
    """
    from ptc_msgs_util.gripper import GRIP, RELEASE
    from ptc_trajectory.pick_and_place import (
        PICK_AND_PLACE_GRIPPER_EVENTS,
        PICK_AND_PLACE_WAYPOINTS,
        check_admissible,
    )
    from ptc_trajectory.waypoints import parse_task

    model = ArmModel()
    rng = np.random.default_rng(seed)
    postures = list(dict.fromkeys(tuple(q) for _, _, q in PICK_AND_PLACE_WAYPOINTS))
    events = {event.time_s: event.action for event in PICK_AND_PLACE_GRIPPER_EVENTS}
    names = {GRIP: "grip", RELEASE: "release"}
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for k in range(count):
        for _ in range(TASK_REDRAWS):
            moved = {q: np.clip(np.asarray(q) + rng.uniform(-spread_rad, spread_rad, 7),
                                model.position_lower + 0.05, model.position_upper - 0.05)
                     for q in postures}
            lines = [f"joints: {list(model.joint_names)}", "waypoints:"]
            for _, t_s, q in PICK_AND_PLACE_WAYPOINTS:
                grip = f", gripper: {names[events[t_s]]}" if t_s in events else ""
                values = ", ".join(f"{x:.6f}" for x in moved[tuple(q)])
                lines.append(f"  - {{t: {t_s:g}, q: [{values}]{grip}}}")
            text = "\n".join(lines) + "\n"
            task = parse_task(text, f"random task {k}", model)
            if not check_admissible(task.reference, model).problems(0.8):
                break
        else:
            raise PaperCheckError(f"no admissible random task in {TASK_REDRAWS} draws")
        path = out_dir / f"task_{k}.yaml"
        path.write_text(f"# ptc paper's random task {k} (seed {seed}): the built-in "
                        f"pick-and-place, each posture moved by up to {spread_rad:g} rad\n"
                        + text, encoding="utf-8")
        paths.append(path)
    return paths


def monte_carlo_spec(args: argparse.Namespace, samples: int, duration_s: float,
                     tasks: list[Path] | None = None) -> dict:
    """The sweep of T and of the start, everything else the flags'.

    T uniform in [T/2, 3T/2]; the offset's size uniform in [offset/4, 2 offset] and its
    direction uniform in the cube (each run's largest joint offset is its size; starts
    outside the joint limits are drawn again); the disturbance's phase uniform in [0, 2 pi);
    the task a choice of the built-in and ``tasks`` (:func:`random_tasks`), unless the flags
    name one.
    """
    terminal = args.terminal_time
    fixed = {"offset_deg": args.offset_deg,
             "k_plus_theta": args.k_theta, "eta": args.eta, "alpha": args.alpha,
             "zeta": args.zeta, "gain_schedule": args.gain_schedule,
             "disturbance_amplitude_nm": args.amplitude,
             "disturbance_frequency_rad_s": args.frequency, "disturbance_bias_nm": args.bias,
             "mass_scale": args.mass_scale, "rotor_inertia_kg_m2": args.rotor_inertia,
             "coulomb_friction_nm": args.coulomb, "delay_ticks": args.delay_ticks,
             "dt_s": args.dt, "duration_s": duration_s}
    if args.waypoints:
        fixed["waypoints"] = str(Path(args.waypoints).resolve())
    fixed.pop("offset_deg")
    return {"seed": 0, "samples": samples, "fixed": fixed,
            "random": {"terminal_time_s": {"uniform": [0.5 * terminal, 1.5 * terminal]},
                       "offset_deg": {"uniform": [0.25 * args.offset_deg, 2.0 * args.offset_deg]},
                       "offset_direction": "random",
                       "disturbance_phase_rad": {"uniform": [0.0, 2.0 * math.pi]},
                       **({"waypoints": {"choice": ["pick-and-place", *map(str, tasks)]}}
                          if tasks and not args.waypoints else {})}}


@dataclass(frozen=True)
class SweepResult:
    """The sweep's per-run figures.

    The largest |e_i(T)| over the largest |e_i(0)|, T, the offset's size (deg) and the
    largest |e_i(T)| (deg).
    """

    ratios_at_t: list[float]
    terminal_times_s: list[float]
    offsets_deg: list[float]
    errors_at_t_deg: list[float]
    tasks: list[str]
    figures: list[Path]
    command: str


def monte_carlo(spec: dict, out_dir: Path, workers: int | None, figures: bool) -> SweepResult:
    """``ptc sweep`` of ``spec`` (written to ``out_dir/spec.yaml``) into ``out_dir``.

    Its progress on stderr as ``ptc sweep`` shows it (:func:`~ptc_bringup.progress.progress_bar`).
    """
    from ptc_bringup.progress import progress_bar
    from ptc_bringup.sweep.engine import collect, run_sweep
    from ptc_bringup.sweep.spec import load_spec

    out_dir.mkdir(parents=True, exist_ok=True)
    spec_path = out_dir / "spec.yaml"
    spec_path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    runs = load_spec(spec_path)
    with progress_bar(sys.stderr, total=len(runs), desc="  sweep", unit=" runs",
                      mininterval=0.0, miniters=1) as bar:
        run_sweep(runs, out_dir, 128, workers, None, progress=lambda n, _s: bar.update(n))
    table = collect(out_dir, runs)
    files = []
    if figures:
        from ptc_bringup.sweep.figures import write_sweep_figures

        files = write_sweep_figures(table, out_dir / "figures")
    def column(name: str) -> list[float]:
        return [math.nan if v is None else float(v) for v in table.column(name).to_pylist()]

    worker_flag = ["--workers", str(workers)] if workers else []
    return SweepResult(column("e_joint_T_ratio"), column("terminal_time_s"),
                       column("e_joint_0_max_deg"), column("e_joint_T_max_deg"),
                       [str(v) for v in table.column("waypoints").to_pylist()], files,
                       command_line("sweep", spec_path, "-o", out_dir, *worker_flag))
