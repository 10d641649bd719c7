"""Rigid-body model of Baxter's right arm on Pinocchio: the terms of the paper's eq. (1).

    M(q) ddq + C(q, dq) dq + G(q) + F(dq) + D(t) = tau                                  (1)

The model is built from a Baxter URDF (by default the one shipped by ``example-robot-data``)
and reduced to the seven right-arm joints, every other joint locked at a fixed configuration.
``F(dq)`` is the URDF's viscous joint damping, plus an optional (smoothed) Coulomb term that
only a mismatched plant uses.  Units: rad, rad/s, rad/s^2, Nm, kg m^2.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from ptc_msgs_util.baxter import RIGHT_ARM_JOINTS, TORQUE_LIMITS_NM, VELOCITY_LIMITS_RAD_S
from ptc_msgs_util.errors import ArmModelError, UrdfNotFoundError

#: Frame whose origin is the end-effector point plotted in the paper's Fig. 3.
END_EFFECTOR_FRAME = "right_gripper"
#: Velocity scale (rad/s) of the tanh that smooths Coulomb friction for a fixed-step solver.
COULOMB_SMOOTHING_RAD_S = 1e-2
_URDF_SUFFIX = "robots/baxter_description/urdf/baxter.urdf"


def default_urdf_path() -> Path:
    """Path of the Baxter URDF installed by the ``example-robot-data`` wheel."""
    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as error:
        raise UrdfNotFoundError(
            "example-robot-data is not installed; install it or pass a Baxter URDF path"
        ) from error
    for file in distribution.files or ():
        if str(file).endswith(_URDF_SUFFIX):
            return Path(distribution.locate_file(file))
    raise UrdfNotFoundError(f"example-robot-data has no {_URDF_SUFFIX}")


def parallel_rows(columns: np.ndarray) -> np.ndarray:
    """A Pinocchio ``*InParallel`` result (nv, B) as B rows (B, nv); for B = 1 it is (nv,)."""
    return columns.T if columns.ndim == 2 else columns[None, :]


@dataclasses.dataclass(frozen=True)
class ModelMismatch:
    """How a plant differs from the controller's estimate (exercises Assumption 1).

    Attributes:
        mass_scale: factor on the mass and rotational inertia of every arm link (1 = exact).
        rotor_inertia_kg_m2: reflected rotor inertia added to every joint (M += diag).
        coulomb_friction_nm: Coulomb friction magnitude on every joint.
    """

    mass_scale: float = 1.0
    rotor_inertia_kg_m2: float = 0.0
    coulomb_friction_nm: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.mass_scale) and self.mass_scale > 0.0):
            raise ArmModelError(f"mass_scale must be > 0, got {self.mass_scale}")
        for name in ("rotor_inertia_kg_m2", "coulomb_friction_nm"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ArmModelError(f"{name} must be >= 0, got {value}")

    @property
    def is_exact(self) -> bool:
        return self == ModelMismatch()


class ArmModel:
    """Baxter's right arm: dynamics terms of eq. (1), limits and forward kinematics.

    Args:
        urdf_path: a Baxter URDF; ``None`` takes the one of ``example-robot-data``.
        joint_names: the joints kept, in kinematic order; all others are locked.
        mismatch: optional change of the rigid-body parameters (for a plant that differs
            from the controller's estimate).
        payload_mass_kg: a point mass held at the origin of the ``right_gripper`` frame
            (an object in the gripper), added to the last joint's body: G(q) gains
            m g J_z(q) (J the frame's translation Jacobian; the gravity force [0, 0, -m g]
            as a generalized force is J^T [0, 0, -m g] = -m g J_z), M(q) gains m J^T J.
    """

    def __init__(
        self,
        urdf_path: str | Path | None = None,
        joint_names: tuple[str, ...] = RIGHT_ARM_JOINTS,
        mismatch: ModelMismatch = ModelMismatch(),
        payload_mass_kg: float = 0.0,
    ) -> None:
        self.urdf_path = Path(urdf_path) if urdf_path is not None else default_urdf_path()
        if not self.urdf_path.is_file():
            raise UrdfNotFoundError(f"URDF not found: {self.urdf_path}")
        full = pin.buildModelFromUrdf(str(self.urdf_path))
        missing = [name for name in joint_names if not full.existJointName(name)]
        if missing:
            raise ArmModelError(f"URDF {self.urdf_path} has no joints {missing}")
        locked = [
            full.getJointId(name) for name in full.names[1:] if name not in joint_names
        ]
        model = pin.buildReducedModel(full, locked, pin.neutral(full))
        kept = tuple(model.names[1:])
        if kept != tuple(joint_names):
            raise ArmModelError(f"joints {joint_names} are not a kinematic chain in order: {kept}")
        self.joint_names = kept
        self.mismatch = mismatch
        if mismatch.mass_scale != 1.0:
            for joint_id in range(1, model.njoints):
                inertia = model.inertias[joint_id]
                model.inertias[joint_id] = pin.Inertia(
                    mismatch.mass_scale * inertia.mass,
                    inertia.lever,
                    mismatch.mass_scale * inertia.inertia,
                )
        model.armature = model.armature + mismatch.rotor_inertia_kg_m2
        if not (np.isfinite(payload_mass_kg) and payload_mass_kg >= 0.0):
            raise ArmModelError(f"payload_mass_kg must be >= 0, got {payload_mass_kg}")
        self.payload_mass_kg = float(payload_mass_kg)
        if payload_mass_kg:
            frame = model.frames[model.getFrameId(END_EFFECTOR_FRAME)]
            point_mass = pin.Inertia(float(payload_mass_kg), np.zeros(3), np.zeros((3, 3)))
            model.inertias[frame.parentJoint] = (model.inertias[frame.parentJoint]
                                                 + frame.placement.act(point_mass))
        self.pin_model = model
        self._data = model.createData()
        #: Viscous friction coefficients, Nm s/rad (URDF ``<dynamics damping>``).
        self.viscous_friction = np.array(model.damping, dtype=float)
        self.coulomb_friction_nm = float(mismatch.coulomb_friction_nm)
        self.position_lower = np.array(model.lowerPositionLimit, dtype=float)
        self.position_upper = np.array(model.upperPositionLimit, dtype=float)
        self.velocity_limit = np.minimum(
            np.array(model.velocityLimit, dtype=float), VELOCITY_LIMITS_RAD_S
        )
        self.torque_limit = np.minimum(np.array(model.effortLimit, dtype=float), TORQUE_LIMITS_NM)
        self._negative_torque_limit = -self.torque_limit
        self._ee_frame = model.getFrameId(END_EFFECTOR_FRAME)

    @property
    def nv(self) -> int:
        return self.pin_model.nv

    def new_data(self) -> pin.Data:
        """A fresh Pinocchio workspace (one per caller that keeps results by reference)."""
        return self.pin_model.createData()

    def with_mismatch(self, mismatch: ModelMismatch) -> ArmModel:
        """The same URDF and joints with other rigid-body parameters."""
        return ArmModel(self.urdf_path, self.joint_names, mismatch, self.payload_mass_kg)

    def with_payload(self, payload_mass_kg: float) -> ArmModel:
        """The same arm holding a point mass at the gripper frame (0: holding nothing)."""
        return ArmModel(self.urdf_path, self.joint_names, self.mismatch, payload_mass_kg)

    # --- terms of eq. (1) -------------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q), symmetric positive definite (CRBA; includes rotor inertia), kg m^2."""
        upper = pin.crba(self.pin_model, self._data, q)
        return np.triu(upper) + np.triu(upper, 1).T

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """G(q), Nm: the torque that holds the arm still at q."""
        return pin.computeGeneralizedGravity(self.pin_model, self._data, q).copy()

    def coriolis_centripetal(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, dq) dq, Nm."""
        nonlinear = pin.nonLinearEffects(self.pin_model, self._data, q, dq).copy()
        return nonlinear - self.gravity(q)

    def friction(self, dq: np.ndarray) -> np.ndarray:
        """F(dq) = b dq + f_c tanh(dq / v_s), Nm (viscous from the URDF, smoothed Coulomb)."""
        torque = self.viscous_friction * dq
        if self.coulomb_friction_nm:
            torque = torque + self.coulomb_friction_nm * np.tanh(dq / COULOMB_SMOOTHING_RAD_S)
        return torque

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy, J (its gradient is G(q))."""
        return float(pin.computePotentialEnergy(self.pin_model, self._data, q))

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Tau of eq. (1) without disturbance: M ddq + C dq + G + F, Nm (RNEA)."""
        return pin.rnea(self.pin_model, self._data, q, dq, ddq).copy() + self.friction(dq)

    def forward_dynamics(
        self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, disturbance: np.ndarray | None = None
    ) -> np.ndarray:
        """Ddq solving eq. (1) for the given tau and D(t), rad/s^2 (ABA)."""
        net = tau - self.friction(dq)
        if disturbance is not None:
            net = net - disturbance
        return pin.aba(self.pin_model, self._data, q, dq, net).copy()

    def end_effector_position(self, q: np.ndarray) -> np.ndarray:
        """Position of the gripper frame in the robot base frame, m."""
        pin.framesForwardKinematics(self.pin_model, self._data, q)
        return self._data.oMf[self._ee_frame].translation.copy()

    def end_effector_path(self, q_samples: np.ndarray) -> np.ndarray:
        """End-effector positions for a (N, 7) array of configurations, (N, 3) m."""
        return np.array([self.end_effector_position(q) for q in q_samples])

    def within_position_limits(self, q: np.ndarray) -> bool:
        return bool(np.all(q >= self.position_lower) and np.all(q <= self.position_upper))

    def saturate(self, torque: np.ndarray) -> np.ndarray:
        """Torque clipped to the joint torque limits, Nm."""
        return np.minimum(np.maximum(torque, self._negative_torque_limit), self.torque_limit)
