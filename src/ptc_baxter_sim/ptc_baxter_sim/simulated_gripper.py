"""The simulated right electric gripper and the object it picks (pure).

Commands act at once (the task's events are instantaneous): ``grip`` closes the fingers,
``release`` and ``go`` move them, ``calibrate`` calibrates; an uncalibrated gripper does
nothing but ``calibrate`` (the real one too: ``baxter_interface`` refuses to grip before).
There is one object of ``payload_mass_kg``.  It lies wherever the first grip closes (unless
``object_position`` says where); a grip within ``grasp_radius_m`` of it holds it, and a
release leaves it where the gripper is.  While the gripper holds it the plant carries the
mass at the ``right_gripper`` frame (:meth:`ptc_baxter_sim.plant.ArmPlant.set_payload`).
Time and the gripper frame's position are arguments; nothing here reads a clock.
"""

from __future__ import annotations

import math

import numpy as np

from ptc_baxter_sim.errors import PlantSetupError
from ptc_msgs_util.gripper import (
    ELECTRIC_GRIPPER_ID,
    HOLD_FORCE_PERCENT,
    HOLD_POSITION,
    POSITION_CLOSED,
    POSITION_OPEN,
    GripperCommand,
    GripperState,
)

#: Distance within which a grip takes the object, m.
GRASP_RADIUS_M = 0.05


class SimulatedGripper:
    """Baxter's electric gripper with one object.

    Args:
        payload_mass_kg: the object's mass (0: nothing to pick; grips close on air).
        object_position: where the object lies in the base frame, m (None: where the first
            grip closes).
        calibrated: start calibrated.
    """

    def __init__(self, payload_mass_kg: float = 0.0, object_position: np.ndarray | None = None,
                 calibrated: bool = True, grasp_radius_m: float = GRASP_RADIUS_M) -> None:
        if not (math.isfinite(payload_mass_kg) and payload_mass_kg >= 0.0):
            raise PlantSetupError(f"payload_mass_kg must be >= 0, got {payload_mass_kg}")
        self.payload_mass_kg = float(payload_mass_kg)
        self.object_position = None if object_position is None else np.asarray(
            object_position, dtype=float)
        self.grasp_radius_m = grasp_radius_m
        self.calibrated = calibrated
        self.position = POSITION_OPEN
        self.holding = False
        self.missed = False
        self.last: GripperCommand | None = None

    @property
    def carried_mass_kg(self) -> float:
        """The mass the arm carries now, kg."""
        return self.payload_mass_kg if self.holding else 0.0

    def apply(self, command: GripperCommand, gripper_position_m: np.ndarray) -> bool:
        """Carry out a checked command with the gripper frame at ``gripper_position_m``.

        Returns:
            Whether the held mass changed (the plant's payload must follow).
        """
        self.last = command
        before = self.holding
        if command.command in ("calibrate", "reset"):
            self.calibrated, self.missed = True, False
        elif command.command == "clear_calibration":
            self.calibrated = False
        elif not self.calibrated:
            self.missed = True  # the real gripper ignores motion before calibration
        elif command.command == "grip":
            self._grip(np.asarray(gripper_position_m, dtype=float))
        elif command.command in ("release", "go"):
            target = POSITION_OPEN if command.command == "release" else command.position
            if self.holding and target > HOLD_POSITION:
                self.holding = False
                self.object_position = np.asarray(gripper_position_m, dtype=float).copy()
            self.position = max(target, HOLD_POSITION) if self.holding else target
        return self.holding != before

    def _grip(self, at: np.ndarray) -> None:
        reachable = self.payload_mass_kg > 0.0 and (
            self.object_position is None
            or float(np.linalg.norm(at - self.object_position)) <= self.grasp_radius_m)
        self.holding = self.holding or reachable
        self.missed = not self.holding
        self.position = HOLD_POSITION if self.holding else POSITION_CLOSED

    def state(self, timestamp_ns: int, enabled: bool = True) -> GripperState:
        """What ``/robot/end_effector/right_gripper/state`` says now."""
        last = self.last
        return GripperState(
            timestamp_ns=timestamp_ns, enabled=enabled, calibrated=self.calibrated,
            ready=self.calibrated and enabled, moving=False, gripping=self.holding,
            missed=self.missed, error=False, position=self.position,
            force=HOLD_FORCE_PERCENT if self.holding else 0.0,
            command=last.command if last else "", command_sender=last.sender if last else "",
            command_sequence=last.sequence if last else 0, id=ELECTRIC_GRIPPER_ID)
