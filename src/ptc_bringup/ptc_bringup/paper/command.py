"""``ptc paper``: the paper's Sec. 6 regenerated on this emulation, and each claim judged.

Runs the offline loop for both of the paper's disturbance cases (D = a sin(w t), and the
same + 0.05 Nm, from the initial offset on every joint), the same over ROS 2 in lock-step
(``ptc demo --lockstep``), Theorem 1's check (``check-gains``), the sampled-data limit of
zeta at 100 Hz, 800 Hz and 1 kHz (``check-rate``), a mass-mismatch run, an unknown-payload
run and a Monte Carlo sweep of T and the start (``ptc sweep``'s engine, on Ray unless
``--workers 1``);
then writes ``DIR/report.html`` (self-contained), ``DIR/report.md`` and ``DIR/claims.json``:
one row per claim, what the paper says, what was measured, the command that measures it,
and a verdict computed from the numbers (``ptc_bringup.paper.claims``).  The scenario flags
are ``ptc simulate``'s: a variant is judged against the same claims.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path

from ptc_baxter_sim.plant import Disturbance
from ptc_bringup.paper import baselines, runs
from ptc_bringup.paper.checks import dh_check
from ptc_bringup.paper.claims import PAPER_BIAS_NM, REPRODUCED
from ptc_bringup.paper.report import Figure, Report, write_report
from ptc_bringup.paper.table import (
    check_rows,
    dh_table,
    paper_rows,
    per_joint_table,
    suite_rows,
)
from ptc_bringup.scenario_args import add_scenario_arguments, prepare_run
from ptc_msgs_util.gripper import GRIP

#: The robustness runs' defaults when the flags give no mismatch / payload of their own.
DEFAULT_MISMATCH_SCALE = 1.1
DEFAULT_PAYLOAD_KG = 1.0
#: Sizes: (Monte Carlo runs, check-gains samples, check-rate samples), full and --quick.
FULL_SIZES = (24, 2000, 500)
QUICK_SIZES = (4, 300, 100)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    report = parser.add_argument_group("report")
    report.add_argument("--output", "-o", metavar="DIR", default=None,
                        help="report directory (default reports/paper-<time>)")
    report.add_argument("--quick", action="store_true",
                        help="short runs (to T + 2 s), one short lock-step run, a 4-run "
                             "sweep in this process: a smoke test, not the paper's numbers")
    report.add_argument("--workers", type=int, default=None, metavar="N",
                        help="the sweep's CPUs as in ptc sweep (default: every core; "
                             "--quick: 1, in this process without Ray)")
    report.add_argument("--samples", type=int, default=None, metavar="N",
                        help=f"Monte Carlo runs (default {FULL_SIZES[0]}; --quick "
                             f"{QUICK_SIZES[0]})")
    report.add_argument("--mismatch-scale", type=float, default=DEFAULT_MISMATCH_SCALE,
                        help="link mass scale of the model-error run when --mass-scale is 1 "
                             "(default %(default)s)")
    report.add_argument("--payload-run-kg", type=float, default=DEFAULT_PAYLOAD_KG,
                        help="unknown payload of the payload run when --payload-kg is 0 "
                             "(default %(default)s)")
    ros = parser.add_argument_group("ROS")
    ros.add_argument("--no-ros", action="store_true", help="skip the lock-step ROS runs")
    ros.add_argument("--domain-id", type=int, default=None,
                     help="ROS_DOMAIN_ID of the lock-step runs (default: a random one)")


class _Steps:
    """Numbered progress lines on stdout."""

    def __init__(self, total: int) -> None:
        self.total, self.done = total, 0
        self.started = time.monotonic()

    def __call__(self, what: str) -> None:
        self.done += 1
        print(f"paper: [{self.done}/{self.total}] {what} "
              f"({time.monotonic() - self.started:.0f} s)", flush=True)


def _check(args: argparse.Namespace, out: Path) -> str | None:
    if (out / "claims.json").exists() or (out / "ros").exists():
        return f"{out} holds a report already; reports are never overwritten"
    if args.workers is not None and args.workers < 1:
        return f"--workers {args.workers}: must be >= 1"
    if args.samples is not None and args.samples < 1:
        return f"--samples {args.samples}: must be >= 1"
    if not 0.0 < args.mismatch_scale < math.inf:
        return f"--mismatch-scale {args.mismatch_scale:g}: must be > 0"
    if not 0.0 < args.payload_run_kg < math.inf:
        return f"--payload-run-kg {args.payload_run_kg:g}: must be > 0 (the payload run's mass)"
    return None


def run(args: argparse.Namespace) -> int:
    out = Path(args.output or f"reports/paper-{time.strftime('%Y%m%d-%H%M%S')}").resolve()
    problem = _check(args, out)
    prepared = None if problem else prepare_run(args, "paper")
    if problem:
        print(f"ptc paper: error: {problem}", file=sys.stderr)
    if prepared is None:
        return 2
    scenario, model, reference = prepared
    law = scenario.law
    sweep_runs, gain_samples, rate_samples = QUICK_SIZES if args.quick else FULL_SIZES
    sweep_runs = args.samples or sweep_runs
    workers = args.workers or (1 if args.quick else None)
    full_s = scenario.duration_s or reference.end_time_s
    offline_s = min(full_s, law.terminal_time_s + 2.0) if args.quick else full_s
    ros_s = min(full_s, law.clip_time_s + 1.0) if args.quick else full_s
    ros_ok = not args.no_ros and args.dt == 1e-3 and args.delay_ticks == 1 and not args.urdf
    grips = [event.time_s for event in scenario.gripper_events if event.action == GRIP]
    steps = _Steps(11 + (1 if args.quick else 2) * ros_ok)
    print(f"ptc paper: {'quick' if args.quick else 'full'} report into {out}", flush=True)

    argv = runs.scenario_argv(args)
    if args.quick or args.duration is not None:
        argv = runs.with_flags(argv, duration=offline_s)
    base = runs.variant(scenario, duration_s=offline_s)
    a, f = args.amplitude, args.frequency
    bias = args.bias or PAPER_BIAS_NM
    cases = {"zero-mean": (Disturbance(a, f, 0.0), runs.with_flags(argv, bias=None)),
             "biased": (Disturbance(a, f, bias), runs.with_flags(argv, bias=bias))}
    label = {"zero-mean": f"D = {a:g} sin {f:g}t", "biased": f"D = {a:g} sin {f:g}t + {bias:g}"}
    offline = {}
    for name, (disturbance, case_argv) in cases.items():
        steps(f"offline loop, {label[name]}, {offline_s:g} s")
        offline[name] = runs.offline_case(f"offline, {label[name]}",
                                          runs.variant(base, disturbance=disturbance),
                                          reference, model, case_argv)
    zero_argv = cases["zero-mean"][1]
    steps("offline loop, D = 0 (what the Coriolis terms leave alone)")
    free = runs.offline_case("offline, D = 0", runs.variant(
        base, disturbance=Disturbance(0.0, f, 0.0)), reference, model,
        runs.with_flags(zero_argv, amplitude=0.0))
    scale = args.mass_scale if args.mass_scale != 1.0 else args.mismatch_scale
    steps(f"offline loop, plant links x{scale:g} (model error)")
    zero = offline["zero-mean"]
    mismatch = dataclasses.replace(base.mismatch, mass_scale=scale)
    mismatched = runs.offline_case(f"offline, links x{scale:g}", runs.variant(
        base, disturbance=cases["zero-mean"][0], mismatch=mismatch), reference, model,
        runs.with_flags(zero_argv, mass_scale=scale))
    exact = zero if args.mass_scale == 1.0 else runs.offline_case(
        "offline, exact model", runs.variant(base, disturbance=cases["zero-mean"][0],
                                             mismatch=dataclasses.replace(
                                                 base.mismatch, mass_scale=1.0)),
        reference, model, runs.with_flags(zero_argv, mass_scale=None))
    payload_kg = args.payload_kg or args.payload_run_kg
    steps(f"offline loop, unknown {payload_kg:g} kg payload")
    payload = no_payload = None
    if grips:
        payload_s = min(full_s, max(offline_s, grips[0] + 2.0))
        payload_argv = [w for w in runs.with_flags(zero_argv, payload_kg=payload_kg,
                                                   duration=payload_s if args.quick else None)
                        if w != "--payload-known"]
        payload = runs.offline_case(f"offline, {payload_kg:g} kg unknown", runs.variant(
            base, disturbance=cases["zero-mean"][0], payload_mass_kg=payload_kg,
            payload_known=False, duration_s=payload_s), reference, model, payload_argv)
        no_payload = zero if args.payload_kg == 0.0 else runs.offline_case(
            "offline, no payload", runs.variant(base, disturbance=cases["zero-mean"][0],
                                                payload_mass_kg=0.0),
            reference, model, runs.with_flags(zero_argv, payload_kg=None))

    ros_pairs, ros_runs = [], {}
    if ros_ok:
        for name in ("zero-mean",) if args.quick else ("zero-mean", "biased"):
            steps(f"ROS 2 lock-step run (ptc demo --lockstep), {label[name]}, {ros_s:g} s")
            ros_argv = runs.with_flags(cases[name][1], duration=ros_s if args.quick or
                                       args.duration is not None else None)
            ros = runs.ros_lockstep(f"ROS lock-step, {label[name]}", ros_argv,
                                    out / "ros" / name, law, args.domain_id)
            twin = offline[name] if math.isclose(ros_s, offline_s) else runs.offline_case(
                f"offline, {label[name]}, {ros_s:g} s", runs.variant(
                    base, disturbance=cases[name][0], duration_s=ros_s), reference, model,
                runs.with_flags(cases[name][1], duration=ros_s))
            ros_pairs.append((ros, twin))
            if ros is not None:
                ros_runs[name] = ros.run

    steps("offline loop, the baselines: held gains, computed torque, unclipped to T")
    baseline_runs = baselines.baseline_cases(runs.variant(base, disturbance=cases["zero-mean"][0]),
                                             reference, model, zero_argv)
    steps("Table 1 against the URDF, mu1_bar^2, joint 7's torque")
    dh = dh_check(model)
    steps(f"check-gains (Theorem 1, {gain_samples} configurations)")
    gains = runs.theorem_gains(args, args.mass_scale, gain_samples)
    steps("check-rate at 100 Hz, 800 Hz and 1 kHz")
    limits, limits_command = runs.rate_limits(args, rate_samples)
    steps(f"Monte Carlo sweep of T and the start: {sweep_runs} runs, "
          f"{'in this process' if workers == 1 else 'on Ray'}")
    sweep_s = 1.5 * law.terminal_time_s + (0.5 if args.quick else 1.0)
    tasks = runs.random_tasks(out / "sweep" / "tasks", 1 if args.quick else 3)
    sweep = runs.monte_carlo(runs.monte_carlo_spec(args, sweep_runs, sweep_s, tasks),
                             out / "sweep", workers, True)

    steps("figures and the report")
    rows = paper_rows(zero, offline["biased"], free, gains, mismatched, scale,
                      args.offset_deg, law.terminal_time_s, exact)
    rows += suite_rows(law.zeta, limits, limits_command, 1.0 / args.dt, no_payload or zero,
                       payload, payload_kg, args.offset_deg, sweep, ros_pairs)
    rows += check_rows(zero, args.frequency, dh, model)
    tables = [per_joint_table(zero, offline["biased"], law.terminal_time_s, law.clip_time_s),
              baselines.baseline_table(zero, baseline_runs, law.terminal_time_s,
                                       law.clip_time_s), dh_table(dh)]
    figures = _figures(out, model, law, offline, ros_runs, exact, mismatched, payload, sweep,
                       args.quick)
    figures.append(Figure(baselines.error_norm_figure(
        zero, baseline_runs, out / "figures" / "baselines.png", law.terminal_time_s,
        law.clip_time_s), "the clipped law against its baselines: |e(t)| over the joints"))
    figures.append(Figure(baselines.torque_spectrum_figure(
        zero, len(zero.run.joint_names) - 1, law.clip_time_s, args.frequency,
        out / "figures" / "joint7_spectrum.png"),
        "joint 7's command torque after zeta T: its spectrum, D's frequency marked (Fig. 6)"))
    notes = _notes(args, offline_s, ros_s, ros_ok, ros_pairs, grips, rows)
    flags = " ".join(runs.scenario_argv(args)) or "none (the paper's parameters)"
    scenario_line = (f"T = {law.terminal_time_s:g} s, k + theta = {law.k_plus_theta:g}, eta = "
                     f"{law.eta:g}, alpha = {law.alpha:g}, zeta = {law.zeta:g} "
                     f"({law.schedule.value}); {args.offset_deg:g} deg initial error on every "
                     f"joint; runs of {offline_s:g} s; flags: {flags}.")
    files = write_report(Report("ptc paper: the paper's Sec. 6, regenerated and judged",
                                scenario_line, notes, rows, figures, tables), out)
    for row in rows:
        print(f"  {row.id:<30} {row.verdict:<17} {row.why}")
    print(f"report: {', '.join(str(path) for path in files)}")
    return 0


def _figures(out: Path, model, law, offline: dict, ros_runs: dict, exact, mismatched,
             payload, sweep, quick: bool) -> list[Figure]:
    """The runs' figures (``plots.write_figures``, as ``ptc simulate --plots``) to embed.

    Full: one set per disturbance case (offline with its ROS run) and one of the robustness
    runs; quick: every run in one set (matplotlib's layout costs ~7 s a set here).
    """
    from ptc_msgs_util.plots import write_figures

    marks = (law.terminal_time_s, law.clip_time_s)
    robustness = [mismatched.run] + ([payload.run] if payload else [])
    if quick:
        sets = {"all runs": [case.run for case in offline.values()] + list(ros_runs.values())
                + robustness}
    else:
        sets = {case.label: [case.run] + ([ros_runs[name]] if name in ros_runs else [])
                for name, case in offline.items()}
        sets["model error and payload"] = [exact.run, *robustness]
    figures = []
    for index, (title, overlay) in enumerate(sets.items()):
        files = {p.name: p for p in write_figures(overlay, out / "figures" / f"set{index}",
                                                  model, *marks)}
        for file, what in (("fig3_end_effector_path.png", "end-effector path (Fig. 3)"),
                           ("fig4_joints.png", "joint trajectories (Fig. 4)"),
                           ("fig5_errors.png", "tracking errors (Figs. 5, 7)"),
                           ("fig6_torques.png", "command torques (Fig. 6)"),
                           ("mu1.png", "mu1(t)")):
            if title == "model error and payload" and file != "fig5_errors.png":
                continue
            figures.append(Figure(files[file], f"{title}: {what}"))
    # error_ratios only: the sweep's other figures are against |e(0)|, the same in every run
    figures += [Figure(path, "Monte Carlo sweep of T and the start: |e(zeta T)| / |e(0)| "
                             "and |e(T)| / |e(0)|")
                for path in sweep.figures if path.stem == "error_ratios"]
    return figures


def _notes(args, offline_s: float, ros_s: float, ros_ok: bool, ros_pairs: list,
           grips: list, rows) -> list[str]:
    notes = []
    if args.quick:
        notes.append(f"--quick: every offline run cut at {offline_s:g} s, one lock-step ROS "
                     f"run of {ros_s:g} s (the zero-mean case only), a small "
                     "sweep in this process, fewer samples for check-gains and check-rate. "
                     "A smoke test of the report, not the paper's numbers: run without "
                     "--quick for those.")
    if not ros_ok:
        notes.append("No lock-step ROS run: --no-ros, or an offline-only flag (--dt, "
                     "--delay-ticks, --urdf) the ROS loop cannot take.")
    failed = [twin.label for ros, twin in ros_pairs if ros is None]
    if failed:
        notes.append(f"The lock-step ROS run failed for {', '.join(failed)} (its log is under "
                     "ros/ in this directory).")
    if not grips:
        notes.append("The task has no grip: no payload run.")
    disagree = [row.id for row in rows if row.source == "paper" and row.verdict != REPRODUCED]
    if disagree:
        notes.append("Where the emulation disagrees with the paper, or agrees only with a "
                     f"caveat: {', '.join(disagree)}; each row's 'why' says what the numbers "
                     "show and what explains it.")
    return notes
