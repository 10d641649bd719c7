"""Command-line flags for a scenario (law, disturbance, mismatch, initial condition).

Shared by ``ptc simulate``, ``ptc bench`` and ``ptc demo`` so that every command takes the
same flags with the same defaults (the paper's Sec. 6).
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import sys

from ptc_baxter_sim.plant import Disturbance
from ptc_bringup.offline_loop import Scenario
from ptc_controller.law import GainSchedule, PrescribedTimeParams
from ptc_controller.parameters import LAW_PARAMETERS
from ptc_msgs_util.arm_model import ArmModel, ModelMismatch
from ptc_msgs_util.parameters import defaults
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_trajectory.pick_and_place import check_admissible, pick_and_place_task
from ptc_trajectory.waypoints import Task, load_task

#: The controller node's defaults (the paper's Sec. 6): the flags start where the node does.
_LAW = defaults(LAW_PARAMETERS)
_DISTURBANCE = Disturbance()
#: The flag of each range-checked field of a scenario, the law, the plant's mismatch or a
#: command's sampling (the names their ValueErrors give: ``duration_s must be > 0, got -1``).
FIELD_FLAGS = {
    "terminal_time_s": "--terminal-time", "k_plus_theta": "--k-theta", "eta": "--eta",
    "alpha": "--alpha", "zeta": "--zeta", "amplitude_nm": "--amplitude",
    "frequency_rad_s": "--frequency", "bias_nm": "--bias", "phase_rad": "--phase",
    "mass_scale": "--mass-scale",
    "rotor_inertia_kg_m2": "--rotor-inertia", "coulomb_friction_nm": "--coulomb",
    "payload_mass_kg": "--payload-kg", "initial_offset_deg": "--offset-deg", "dt_s": "--dt",
    "delay_ticks": "--delay-ticks", "duration_s": "--duration", "samples": "--samples",
}
#: A field's range error: ``<field> must ...[, got <value>]``.
_FIELD_ERROR = re.compile(r"(?P<field>\w+) (?P<rule>must .*?)(?:, got .*)?")


def add_gain_arguments(group) -> None:
    """``--terminal-time --k-theta --eta --alpha`` with the controller's defaults.

    The gains every command that reasons about the law takes (simulate, demo, check-gains,
    check-rate); ``group`` is a parser or an argument group.
    """
    group.add_argument("--terminal-time", "-T", type=float, default=_LAW["terminal_time_s"],
                       metavar="S", help="prescribed time T, s (default %(default)s)")
    group.add_argument("--k-theta", type=float, default=_LAW["k_plus_theta"],
                       help="k + theta (default %(default)s)")
    group.add_argument("--eta", type=float, default=_LAW["eta"],
                       help="nonlinear damping gain eta (default %(default)s)")
    group.add_argument("--alpha", type=float, default=_LAW["alpha"],
                       help="alpha of z = dw/dt + alpha w (default %(default)s)")


def gain_params(args: argparse.Namespace) -> PrescribedTimeParams:
    """The law of :func:`add_gain_arguments`'s flags (other parameters: the defaults)."""
    return PrescribedTimeParams(terminal_time_s=args.terminal_time, k_plus_theta=args.k_theta,
                                eta=args.eta, alpha=args.alpha)


def add_scenario_arguments(parser: argparse.ArgumentParser, offline: bool = True) -> None:
    """Flags for every parameter of a run; defaults reproduce the paper's scenario.

    ``offline``: also the offline loop's own flags (step, delay, URDF).
    """
    law = parser.add_argument_group("law (eqs. 9-22, 46)")
    add_gain_arguments(law)
    law.add_argument("--zeta", type=float, default=_LAW["zeta"],
                     help="gain clipping point, mu1 <= 1/(1 - zeta) (default %(default)s)")
    law.add_argument("--gain-schedule", choices=[s.value for s in GainSchedule],
                     default=_LAW["gain_schedule"],
                     help="clipped (46), unclipped (9); baselines: fixed mu1 = 1, held mu1 = "
                          "1/(1 - zeta) throughout, computed_torque (held gains, C dq "
                          "compensated, no nonlinear damping)")
    plant = parser.add_argument_group("plant and disturbance (eq. 1)")
    plant.add_argument("--amplitude", type=float, default=_DISTURBANCE.amplitude_nm,
                       metavar="NM", help="disturbance amplitude a of a sin(w t) + b")
    plant.add_argument("--frequency", type=float, default=_DISTURBANCE.frequency_rad_s,
                       metavar="RAD_S", help="disturbance frequency w")
    plant.add_argument("--bias", type=float, default=_DISTURBANCE.bias_nm, metavar="NM",
                       help="disturbance bias b (the paper's second case: 0.05)")
    plant.add_argument("--phase", type=float, default=_DISTURBANCE.phase_rad, metavar="RAD",
                       help="disturbance phase phi of a sin(w t + phi) + b (default 0)")
    plant.add_argument("--mass-scale", type=float, default=1.0,
                       help="plant link masses and inertias x this (model mismatch)")
    plant.add_argument("--rotor-inertia", type=float, default=0.0, metavar="KG_M2",
                       help="rotor inertia the plant has and the estimate lacks")
    plant.add_argument("--coulomb", type=float, default=0.0, metavar="NM",
                       help="Coulomb friction the plant has and the estimate lacks")
    payload = parser.add_argument_group("payload (the gripper's object)")
    payload.add_argument("--payload-kg", type=float, default=0.0, metavar="KG",
                         help="mass of the object the gripper picks at the task's grip and "
                              "leaves at its release (default 0: nothing; Baxter's rated "
                              "payload is 2.2 kg)")
    payload.add_argument("--payload-known", action="store_true",
                         help="the controller's estimate includes the object while gripping "
                              "(default: unknown to it, the law's robustness carries it)")
    run = parser.add_argument_group("run")
    run.add_argument("--waypoints", default=None, metavar="FILE",
                     help="reference from a waypoint YAML file (default: built-in pick-and-place)")
    run.add_argument("--offset-deg", type=float, default=20.0,
                     help="initial error on every joint, deg (default %(default)s)")
    run.add_argument("--duration", type=float, default=None, metavar="S",
                     help="run length, s (default: the whole reference)")
    if offline:
        plant.add_argument("--urdf", default=None,
                           help="Baxter URDF (default: example-robot-data)")
        run.add_argument("--delay-ticks", type=int, default=1,
                         help="ticks between a state and its command taking effect (default 1)")
        run.add_argument("--dt", type=float, default=1e-3, metavar="S",
                         help="control and plant period, s (default 0.001: Baxter's 1 kHz)")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The validated scenario; raises ValueError with a clear message on a bad value."""
    law = PrescribedTimeParams(
        terminal_time_s=args.terminal_time, k_plus_theta=args.k_theta, eta=args.eta,
        alpha=args.alpha, zeta=args.zeta, schedule=GainSchedule(args.gain_schedule))
    return Scenario(
        law=law,
        disturbance=Disturbance(args.amplitude, args.frequency, args.bias, args.phase),
        mismatch=ModelMismatch(args.mass_scale, args.rotor_inertia, args.coulomb),
        initial_offset_deg=args.offset_deg,
        dt_s=getattr(args, "dt", 1e-3),
        delay_ticks=getattr(args, "delay_ticks", 1),
        duration_s=args.duration,
        payload_mass_kg=getattr(args, "payload_kg", 0.0),
        payload_known=getattr(args, "payload_known", False),
    )


def flag_error(error: Exception, args: argparse.Namespace) -> str:
    """The message of a range error, naming the flag and the value typed, not the field.

    ``duration_s must be > 0, got -1.0`` -> ``--duration -1: must be > 0``; any other message
    (or a field no flag of ``args`` set) unchanged.  The flag's value is ``args``' attribute
    of the flag's name (``--duration``: ``duration``) or of the field's (``ptc analyze``'s
    ``--terminal-time``: ``terminal_time_s``).
    """
    text = str(error)
    match = _FIELD_ERROR.fullmatch(text)
    flag = FIELD_FLAGS.get(match["field"]) if match else None
    if flag is None:
        return text
    value = next((getattr(args, name) for name in (flag[2:].replace("-", "_"), match["field"])
                  if getattr(args, name, None) is not None), None)
    if value is None:
        return text
    return f"{flag} {value:g}: {match['rule']}" if isinstance(value, float) else \
        f"{flag} {value}: {match['rule']}"


def task_from_args(args: argparse.Namespace, model: ArmModel) -> tuple[Task, list[str]]:
    """The task (reference and gripper events) and the warnings about it.

    Warnings: the waypoint file's (events while moving) and the reference's admissibility
    (torque margin 80 %).
    """
    task = load_task(args.waypoints, model) if args.waypoints else pick_and_place_task()
    warnings = list(task.warnings)
    warnings += check_admissible(task.reference, model).problems(torque_margin=0.8)
    return task, warnings


def prepare_run(args: argparse.Namespace, command: str
                ) -> tuple[Scenario, ArmModel, PiecewiseQuintic] | None:
    """Scenario (with the task's gripper events), model and reference from the flags.

    On a bad value, says why on stderr (``ptc <command>: error: ...``) and returns None.
    Reference warnings are printed.
    """
    try:
        scenario = scenario_from_args(args)
        model = ArmModel(getattr(args, "urdf", None))
        task, warnings = task_from_args(args, model)
        scenario = dataclasses.replace(scenario, gripper_events=task.gripper_events)
        reference = task.reference
    except (ValueError, FileNotFoundError) as error:
        print(f"ptc {command}: error: {flag_error(error, args)}", file=sys.stderr)
        return None
    for warning in warnings:
        print(f"ptc {command}: warning: reference: {warning}", file=sys.stderr)
    return scenario, model, reference
