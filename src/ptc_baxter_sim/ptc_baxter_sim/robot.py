"""Baxter's right-arm behaviours around the plant, as the real robot shows them (pure).

What the real robot does with a torque command (Rethink SDK, the Baxter wiki):
- TORQUE mode: the newest command is applied (zero-order hold) *plus the robot's own
  gravity compensation*, unless ``suppress_gravity_compensation`` messages arrive at more
  than 5 Hz (i.e. the last one is less than 0.2 s old).
- Command timeout (default 0.2 s): with no new command in time the arm leaves torque mode
  and holds the position it has at that moment (a stiff position servo with its own
  gravity compensation: here a PD + gravity servo on the robot's model).
- Disabled (``set_super_enable`` false): no motor torque at all; the arm sags onto its stops.
- Stopped (``set_super_stop``, the software E-stop): disabled, and enabling is refused until
  ``set_super_reset``; ``/robot/state`` (AssemblyState) reports ``stopped``.
- Torque limits (50/15 Nm) and joint stops: in the plant.
Time is an argument (seconds of plant time); nothing here reads a clock.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from ptc_baxter_sim.errors import RobotConfigError
from ptc_baxter_sim.plant import ArmPlant
from ptc_msgs_util.baxter import DEFAULT_COMMAND_TIMEOUT_S, GRAVITY_SUPPRESSION_MIN_RATE_HZ


class ArmMode(enum.Enum):
    DISABLED = "disabled"  #: motors off
    HOLD = "hold"  #: position hold (start-up, and after a command timeout)
    TORQUE = "torque"  #: applying torque commands


@dataclass(frozen=True)
class RobotConfig:
    """Behaviour parameters.

    Attributes:
        command_timeout_s: a torque command older than this is dropped for position hold.
        hold_frequency_rad_s: natural frequency of the hold servo per joint (each joint's PD
            gains scale with its own inertia, critically damped if it were alone).
        gravity_suppression_window_s: suppression lasts this long after each message
            (1 / 5 Hz on the real robot).
    """

    command_timeout_s: float = DEFAULT_COMMAND_TIMEOUT_S
    hold_frequency_rad_s: float = 40.0
    gravity_suppression_window_s: float = 1.0 / GRAVITY_SUPPRESSION_MIN_RATE_HZ

    def __post_init__(self) -> None:
        validate_timeout(self.command_timeout_s)
        if not (math.isfinite(self.hold_frequency_rad_s) and self.hold_frequency_rad_s > 0):
            raise RobotConfigError(
                f"hold_frequency_rad_s must be > 0, got {self.hold_frequency_rad_s}")


def validate_timeout(value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise RobotConfigError(
            f"command timeout must be a finite number of seconds > 0, got {value}")
    return float(value)


def hold_servo_torque(inertia: np.ndarray, omega: float, hold_position: np.ndarray,
                      q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The hold servo's PD part, m_i (w^2 (q_hold - q) - 2 w dq), Nm, elementwise.

    ``inertia`` is each joint's M_ii at the hold position.
    """
    return inertia * (omega * omega * (hold_position - q) - 2.0 * omega * dq)


@dataclass
class TickResult:
    """What the arm did over one step.

    Attributes:
        motor_torque: torque the motors were asked for (command + gravity, or hold), Nm.
        applied_torque: after saturation, the measured effort, Nm.
        gravity_torque: the gravity compensation the robot added itself (zeros if none).
        mode: the mode of the step.
        timed_out: this step is the one at which a command timeout happened.
    """

    motor_torque: np.ndarray
    applied_torque: np.ndarray
    gravity_torque: np.ndarray
    mode: ArmMode
    timed_out: bool


class SimulatedRightArm:
    """The right arm: plant + Baxter's command behaviours.

    Args:
        plant: the simulated dynamics (owns the state and the step).
        config: behaviour parameters.
        enabled: start enabled (the real robot starts disabled until ``enable``).
    """

    def __init__(self, plant: ArmPlant, config: RobotConfig = RobotConfig(),
                 enabled: bool = True) -> None:
        self.plant = plant
        self.model = plant.model
        self.config = config
        self.command_timeout_s = config.command_timeout_s
        self.mode = ArmMode.HOLD if enabled else ArmMode.DISABLED
        self._hold_position = plant.q.copy()
        self._hold_inertia = np.diag(self.model.mass_matrix(plant.q))
        self._command = np.zeros(self.model.nv)
        self._command_time_s = -math.inf
        self._suppressed_until_s = -math.inf
        self._zero = np.zeros(self.model.nv)
        #: Number of command timeouts so far.
        self.timeouts = 0
        #: The software E-stop is asserted (``stop``), until ``reset``.
        self.stopped = False
        #: The last :meth:`begin_step` ended torque mode (a command timeout).
        self.timed_out = False

    # --- inputs ------------------------------------------------------------------------
    def command_torque(self, t_s: float, torque: np.ndarray) -> None:
        """A validated torque command (7 finite values, kinematic order) received at t_s."""
        if self.mode is ArmMode.DISABLED:
            return
        self._command = torque
        self._command_time_s = t_s
        self.mode = ArmMode.TORQUE

    def suppress_gravity_compensation(self, t_s: float) -> None:
        self._suppressed_until_s = t_s + self.config.gravity_suppression_window_s

    def set_command_timeout(self, timeout_s: float) -> None:
        self.command_timeout_s = validate_timeout(timeout_s)

    def set_enabled(self, enabled: bool) -> bool:
        """Enable or disable the motors; False if refused (enabling while stopped)."""
        if enabled and self.stopped:
            return False
        if enabled and self.mode is ArmMode.DISABLED:
            self._enter_hold()
        elif not enabled:
            self.mode = ArmMode.DISABLED
        return True

    def stop(self) -> None:
        """The E-stop: motors off at once; they stay off until :meth:`reset` and enable."""
        self.stopped = True
        self.mode = ArmMode.DISABLED

    def reset(self) -> None:
        """Clear the E-stop (the motors stay disabled until enabled)."""
        self.stopped = False

    def gravity_compensation_suppressed(self, t_s: float) -> bool:
        return t_s < self._suppressed_until_s

    # --- one step ------------------------------------------------------------------------
    def _enter_hold(self, q: np.ndarray | None = None) -> None:
        self.mode = ArmMode.HOLD
        self._hold_position = (self.plant.q if q is None else q).copy()
        self._hold_inertia = np.diag(self.model.mass_matrix(self._hold_position))

    def begin_step(self, t_s: float, q: np.ndarray) -> bool:
        """The mode for the step at ``t_s``; whether its motor torque includes G(q).

        A torque command older than the timeout ends torque mode: the arm holds ``q``
        (counted in :attr:`timeouts`, :attr:`timed_out`).  G(q) is part of the hold servo's
        torque and, unless suppressed, of torque mode's.
        """
        mode = self.mode
        self.timed_out = False
        if mode is ArmMode.TORQUE:
            if t_s - self._command_time_s > self.command_timeout_s:
                self.timeouts += 1
                self.timed_out = True
                self._enter_hold(q)
                return True
            return not t_s < self._suppressed_until_s
        return mode is ArmMode.HOLD

    def motor_torque(self, q: np.ndarray, dq: np.ndarray,
                     gravity: np.ndarray | None) -> np.ndarray:
        """The motors' torque for the step :meth:`begin_step` began, in its mode, Nm.

        ``gravity``: G(q) where :meth:`begin_step` said the step includes it, else None.
        TORQUE: the newest command, plus ``gravity`` unless suppressed (None).  HOLD: the PD +
        gravity servo to the hold position, tau = G(q) + F(dq) + m_i (w^2 e - 2 w dq) per
        joint, m_i the joint's own inertia M_ii at the hold position (unlike computed torque
        it stays stable when the motors saturate: PD + G is passive).  DISABLED: zero.
        """
        if self.mode is ArmMode.TORQUE:
            return self._command if gravity is None else self._command + gravity
        if self.mode is ArmMode.HOLD:
            servo = hold_servo_torque(self._hold_inertia, self.config.hold_frequency_rad_s,
                                      self._hold_position, q, dq)
            return gravity + self.model.friction(dq) + servo
        return self._zero

    def decide(self, t_s: float) -> TickResult:
        """The motor torque for the step starting at ``t_s``, before the plant moves.

        Mode logic, timeout and gravity compensation: what the robot reports as its effort.
        """
        q = self.plant.q
        gravity = self.model.gravity(q) if self.begin_step(t_s, q) else None
        motor = self.motor_torque(q, self.plant.dq, gravity)
        added = gravity if gravity is not None and self.mode is ArmMode.TORQUE else self._zero
        return TickResult(motor, self.model.saturate(motor), added, self.mode, self.timed_out)

    def step(self, t_s: float) -> TickResult:
        """Decide the motor torque for the step starting at ``t_s`` and advance the plant."""
        result = self.decide(t_s)
        self.plant.step(result.motor_torque)
        return result
