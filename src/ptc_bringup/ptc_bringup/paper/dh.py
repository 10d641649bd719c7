r"""Table 1's Denavit-Hartenberg parameters against the URDF's kinematics of the right arm.

The paper (Sec. 2, Table 1 "Baxter's Denavit-Hartenberg Parameters", "provided by the
manufacturer") prints, per link i, a_i, d_i, alpha_i and the joint angle theta_i
(q_i, except theta_2 = q_2 + pi/2).  No units are printed: a_i and d_i are metres
(0.27035 = 270.35 mm), alpha_i radians.  The convention is the *standard* (distal) one,
A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i): frame i sits on joint i+1's axis, a_i and
alpha_i are the common normal and twist between the axes of joints i and i+1, and row 7
(a_7 = 0, alpha_7 = 0, d_7 = 0.3945) is the tool offset along joint 7's axis.  The
modified (Craig) reading does not fit: its row 1 would put a_0 = 0.069 between the base
and joint 1's axis, and its last row has no tool offset.

The URDF's DH parameters are derived from its geometry, independent of how its link frames
are chosen: each joint's axis is a line in space (Pinocchio's joint Jacobian at q = 0);
a_i, alpha_i come from the common normal of axes i and i+1, d_i is the distance along
axis i between the feet of the normals i-1 and i, theta_i(q = 0) the angle between those
normals about axis i.  Only two choices are not the geometry's: frame 0 (origin and x on
axis 1) is the URDF's joint-1 frame (``right_s0`` at q_1 = 0), which fixes d_1 and
theta_1; frame 7 is the URDF's ``tool_frame`` (``right_gripper``, the suite's
end-effector point, by default), which fixes d_7 and theta_7.  The z axes are the URDF's
joint axes (the direction a positive q_i turns), as the paper's q_i are the robot's
angles; for intersecting axes the normal's direction is z_(i-1) x z_i.

On top of the per-joint table, forward kinematics of both at random configurations inside
the URDF's limits: the origin of every DH frame i (a point fixed in link i) and its
rotation, in frame 0, by Table 1's chain and by the URDF's (Pinocchio), so a difference
in a theta offset or a sign shows as a position error of the frames after it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ptc_bringup.errors import PaperCheckError
from ptc_msgs_util.arm_model import END_EFFECTOR_FRAME, ArmModel

#: Where the table is.
DH_WHERE = "Sec. 2, Table 1"
#: The paper's words about it.
DH_QUOTE = "Denavit-Hartenberg parameters are shown in Table 1 provided by the manufacturer."
#: Below this a common normal has no length (intersecting axes), m; and axes are parallel
#: below this sine of their angle.
_TOL_M = 1e-9
_TOL_SIN = 1e-9


@dataclass(frozen=True)
class DHRow:
    """One row of a standard DH table: a_i, d_i in m, alpha_i, theta offset in rad."""

    a_m: float
    d_m: float
    alpha_rad: float
    theta_offset_rad: float = 0.0


#: Table 1 as printed (m, rad; theta_i = q_i + offset).
PAPER_TABLE_1: tuple[DHRow, ...] = (
    DHRow(0.069, 0.27035, -math.pi / 2),
    DHRow(0.0, 0.0, math.pi / 2, math.pi / 2),
    DHRow(0.069, 0.36435, -math.pi / 2),
    DHRow(0.0, 0.0, math.pi / 2),
    DHRow(0.010, 0.37429, -math.pi / 2),
    DHRow(0.0, 0.0, math.pi / 2),
    DHRow(0.0, 0.3945, 0.0),
)


@dataclass(frozen=True)
class DHJoint:
    """One link of both tables and their differences (URDF - paper), mm and deg.

    ``fk_position_error_mm`` / ``fk_rotation_error_deg``: the largest distance between the
    two chains' frame i origin / angle between their frame i rotations over the
    configurations, in frame 0.
    """

    joint: int
    joint_name: str
    paper_a_mm: float
    paper_d_mm: float
    paper_alpha_deg: float
    paper_theta_offset_deg: float
    urdf_a_mm: float
    urdf_d_mm: float
    urdf_alpha_deg: float
    urdf_theta_offset_deg: float
    a_diff_mm: float
    d_diff_mm: float
    alpha_diff_deg: float
    theta_offset_diff_deg: float
    fk_position_error_mm: float
    fk_rotation_error_deg: float

    @property
    def largest_length_diff_mm(self) -> float:
        return max(abs(self.a_diff_mm), abs(self.d_diff_mm))

    @property
    def largest_angle_diff_deg(self) -> float:
        return max(abs(self.alpha_diff_deg), abs(self.theta_offset_diff_deg))


@dataclass(frozen=True)
class DHCheck:
    """Table 1 against the URDF: the rows, the largest differences, and what they say."""

    rows: tuple[DHJoint, ...]
    urdf_path: str
    tool_frame: str
    configurations: int
    max_length_diff_mm: float
    max_length_diff_at: str
    max_angle_diff_deg: float
    max_angle_diff_at: str
    max_fk_position_error_mm: float
    measured: bool
    description: str


def _wrap_deg(angle_rad: float) -> float:
    """An angle in deg, wrapped to (-180, 180]."""
    degrees = math.degrees(math.atan2(math.sin(angle_rad), math.cos(angle_rad)))
    return 180.0 if degrees == -180.0 else degrees


def _signed_angle(a: np.ndarray, b: np.ndarray, about: np.ndarray) -> float:
    """The angle turning unit vector a onto b about unit axis ``about``, rad."""
    return math.atan2(float(np.cross(a, b) @ about), float(a @ b))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _axes(model: ArmModel, q: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Points on and unit directions of the joints' axes at q, world frame.

    A revolute joint's world Jacobian column is (v, w) = (p x w, w) for p on its axis
    (Pinocchio's spatial velocity at the world origin), so p = w x v / |w|^2.
    """
    pm = model.pin_model
    data = pm.createData()
    jacobian = pin.computeJointJacobians(pm, data, q)
    points, directions = [], []
    for column in jacobian.T:
        v, w = column[:3], column[3:]
        if np.linalg.norm(w) < 0.5:  # a prismatic joint turns nothing
            raise PaperCheckError("the arm's joints are not all revolute")
        points.append(np.cross(w, v) / (w @ w))
        directions.append(_unit(w))
    return points, directions


def _normal(p1, u1, p2, u2, origin):
    """Feet of the common normal of lines (p1, u1), (p2, u2): on line 1, on line 2.

    Parallel lines: the normal through ``origin`` (which is on line 1).
    """
    cross = np.cross(u1, u2)
    if np.linalg.norm(cross) < _TOL_SIN:
        foot1 = origin
        return foot1, p2 + ((foot1 - p2) @ u2) * u2
    # Solve foot1 = p1 + s u1, foot2 = p2 + t u2 with foot2 - foot1 perpendicular to both.
    lhs = np.array([[u1 @ u1, -(u1 @ u2)], [u1 @ u2, -(u2 @ u2)]])
    rhs = np.array([(p2 - p1) @ u1, (p2 - p1) @ u2])
    s, t = np.linalg.solve(lhs, rhs)
    return p1 + s * u1, p2 + t * u2


def urdf_dh_frames(model: ArmModel, tool_frame: str = END_EFFECTOR_FRAME
                   ) -> tuple[tuple[DHRow, ...], list[pin.SE3]]:
    """The URDF's standard DH table (as the module says) and its frames 0..7 at q = 0."""
    pm = model.pin_model
    q0 = pin.neutral(pm)
    points, z = _axes(model, q0)
    data = pm.createData()
    pin.framesForwardKinematics(pm, data, q0)
    joint1 = data.oMi[pm.parents[1]] * pm.jointPlacements[1]
    if not pm.existFrame(tool_frame):
        raise PaperCheckError(f"the URDF has no frame {tool_frame!r}")
    tool = data.oMf[pm.getFrameId(tool_frame)]
    origins = [joint1.translation.copy()]
    xs = [_unit(joint1.rotation[:, 0] - (joint1.rotation[:, 0] @ z[0]) * z[0])]
    zs = [z[0]]
    rows = []
    n = len(z)
    for i in range(1, n + 1):
        z_prev, o_prev, x_prev = zs[-1], origins[-1], xs[-1]
        if i < n:
            foot_prev, origin = _normal(points[i - 1], z_prev, points[i], z[i], o_prev)
            z_i = z[i]
        else:  # frame n: the tool frame's origin and z
            z_i = tool.rotation[:, 2]
            origin = tool.translation.copy()
            foot_prev = o_prev + ((origin - o_prev) @ z_prev) * z_prev
        offset = origin - foot_prev
        a = float(np.linalg.norm(offset))
        if a > _TOL_M:
            x_i = offset / a
        elif np.linalg.norm(np.cross(z_prev, z_i)) > _TOL_SIN:
            x_i = _unit(np.cross(z_prev, z_i))
        else:  # coincident or parallel without offset: the tool's own x, else x_(i-1)
            x_i = tool.rotation[:, 0] if i == n else x_prev
            x_i = _unit(x_i - (x_i @ z_i) * z_i)
        rows.append(DHRow(a, float((foot_prev - o_prev) @ z_prev),
                          _signed_angle(z_prev, z_i, x_i), _signed_angle(x_prev, x_i, z_prev)))
        origins.append(origin)
        xs.append(x_i)
        zs.append(z_i)
    frames = [pin.SE3(np.column_stack([x, np.cross(zz, x), zz]), o)
              for x, zz, o in zip(xs, zs, origins, strict=True)]
    return tuple(rows), frames


def dh_chain(table: tuple[DHRow, ...], q: np.ndarray) -> list[pin.SE3]:
    """Frames 0..n of a standard DH table at q, in frame 0."""
    frames = [pin.SE3.Identity()]
    for row, angle in zip(table, q, strict=True):
        theta = angle + row.theta_offset_rad
        rz = pin.SE3(pin.utils.rotate("z", theta), np.array([0.0, 0.0, row.d_m]))
        rx = pin.SE3(pin.utils.rotate("x", row.alpha_rad), np.array([row.a_m, 0.0, 0.0]))
        frames.append(frames[-1] * rz * rx)
    return frames


def _urdf_chain(model: ArmModel, frames_at_zero: list[pin.SE3], q: np.ndarray
                ) -> list[pin.SE3]:
    """The URDF's DH frames 0..n at q, in frame 0 (frame i is fixed in link i)."""
    pm = model.pin_model
    zero, data = pm.createData(), pm.createData()
    pin.forwardKinematics(pm, zero, pin.neutral(pm))
    pin.forwardKinematics(pm, data, q)
    base = frames_at_zero[0]
    return [base.actInv(frames_at_zero[0])] + [
        base.actInv(data.oMi[i] * zero.oMi[i].actInv(frames_at_zero[i]))
        for i in range(1, len(frames_at_zero))]


def dh_check(model: ArmModel | str | Path | None = None,
             table: tuple[DHRow, ...] = PAPER_TABLE_1, tool_frame: str = END_EFFECTOR_FRAME,
             configurations: int = 20, seed: int = 0) -> DHCheck:
    """Table 1 (or ``table``) against the URDF's right arm, per joint and by FK.

    Args:
        model: the arm (an :class:`ArmModel`, a URDF path, or None: example-robot-data's).
        table: the DH table to check, one :class:`DHRow` per joint.
        tool_frame: the URDF frame taken as DH frame 7 (d_7, theta_7).
        configurations: random configurations inside the URDF's limits for the FK.
        seed: their generator's seed.
    """
    if not isinstance(model, ArmModel):
        model = ArmModel(model)
    urdf, frames = urdf_dh_frames(model, tool_frame)
    if len(table) != len(urdf):
        return DHCheck((), str(model.urdf_path), tool_frame, 0, math.nan, "", math.nan, "",
                       math.nan, False, f"not measured: the table has {len(table)} rows, the "
                       f"URDF's arm {len(urdf)} joints")
    rng = np.random.default_rng(seed)
    samples = rng.uniform(model.position_lower, model.position_upper,
                          (configurations, model.nv))
    position_error = np.zeros(len(table))
    rotation_error = np.zeros(len(table))
    for q in samples:
        ours, theirs = dh_chain(table, q), _urdf_chain(model, frames, q)
        for i in range(len(table)):
            delta = ours[i + 1].actInv(theirs[i + 1])
            position_error[i] = max(position_error[i], np.linalg.norm(
                ours[i + 1].translation - theirs[i + 1].translation))
            rotation_error[i] = max(rotation_error[i], np.linalg.norm(pin.log3(delta.rotation)))
    rows = []
    for i, (p, u) in enumerate(zip(table, urdf, strict=True)):
        rows.append(DHJoint(
            i + 1, model.joint_names[i], 1e3 * p.a_m, 1e3 * p.d_m, math.degrees(p.alpha_rad),
            math.degrees(p.theta_offset_rad), 1e3 * u.a_m, 1e3 * u.d_m,
            math.degrees(u.alpha_rad), math.degrees(u.theta_offset_rad),
            1e3 * (u.a_m - p.a_m), 1e3 * (u.d_m - p.d_m), _wrap_deg(u.alpha_rad - p.alpha_rad),
            _wrap_deg(u.theta_offset_rad - p.theta_offset_rad), 1e3 * position_error[i],
            math.degrees(rotation_error[i])))
    return _summarize(tuple(rows), str(model.urdf_path), tool_frame, configurations)


def _summarize(rows: tuple[DHJoint, ...], urdf_path: str, tool_frame: str,
               configurations: int) -> DHCheck:
    lengths = [(abs(d), f"{name}{r.joint}") for r in rows
               for name, d in (("a", r.a_diff_mm), ("d", r.d_diff_mm))]
    angles = [(abs(d), f"{name}{r.joint}") for r in rows
              for name, d in (("alpha", r.alpha_diff_deg), ("theta", r.theta_offset_diff_deg))]
    length, length_at = max(lengths)
    angle, angle_at = max(angles)
    fk = max(r.fk_position_error_mm for r in rows) if configurations else math.nan
    measured = all(math.isfinite(v) for r in rows for v in (r.a_diff_mm, r.d_diff_mm,
                                                             r.alpha_diff_deg))
    if not measured:
        return DHCheck(rows, urdf_path, tool_frame, configurations, length, length_at, angle,
                       angle_at, fk, False, "not measured: a DH parameter is not finite")
    off = [f"{name}{r.joint} {d:+.2f} mm" for r in rows
           for name, d in (("a", r.a_diff_mm), ("d", r.d_diff_mm)) if abs(d) >= 0.005]
    turned = [f"{name}{r.joint} {d:+.2f} deg" for r in rows
              for name, d in (("alpha", r.alpha_diff_deg), ("theta", r.theta_offset_diff_deg))
              if abs(d) >= 0.005]
    description = (
        f"Table 1 vs the URDF (tool frame {tool_frame}): largest length difference "
        f"{length:.2f} mm{f' at {length_at}' if off else ''}, largest angle difference "
        f"{angle:.2f} deg{f' at {angle_at}' if turned else ''}; "
        f"{'; '.join(off + turned) or 'no difference of 0.005 mm or deg'}; "
        + (f"end point {rows[-1].fk_position_error_mm:.2f} mm apart at worst over "
           f"{configurations} configurations" if configurations else "no FK configurations"))
    return DHCheck(rows, urdf_path, tool_frame, configurations, length, length_at, angle,
                   angle_at, fk, True, description)
