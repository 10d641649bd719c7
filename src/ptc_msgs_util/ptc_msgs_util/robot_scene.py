"""Baxter's link tree as tf2 frames, from recorded joint states: what RViz and Foxglove draw.

The whole URDF (every link, not only the right arm) is loaded with Pinocchio.  Each link
other than the root (``base``) gets one transform from its parent link, as
robot_state_publisher gives them:

* **static** (``/tf_static``): the parent and the child move together (a fixed joint, or a
  chain of them), so the transform is the URDF's constant placement;
* **moving** (``/tf``): a revolute or prismatic joint lies between them; the transform is
  parent_T_child(q) = (base_T_parent(q))^-1 base_T_child(q), by Pinocchio's forward
  kinematics of the full configuration.

The configuration comes from a joint state by name: joints the message names are set, the
others stay at the URDF's neutral (0).  A transform is (translation m, quaternion x y z w).
Composing them from ``base`` to ``right_gripper`` is ``ArmModel.end_effector_position``'s
point, the path of the paper's Fig. 3.  Pure: numpy and Pinocchio, no ROS.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ptc_msgs_util.arm_model import default_urdf_path
from ptc_msgs_util.errors import ArmModelError

#: Transform fields per row: translation x, y, z (m), then quaternion x, y, z, w.
TRANSFORM_WIDTH = 7


@dataclass(frozen=True)
class FrameEdge:
    """One parent link -> child link transform of the tree."""

    parent: str
    child: str
    moving: bool


def quaternions(rotations: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions x, y, z, w of (n, 3, 3) rotation matrices, w >= 0.

    Each from the largest of 4 w^2, 4 x^2, 4 y^2, 4 z^2 (Shepperd's method: no division by
    a small number).
    """
    r = rotations
    trace = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    candidates = np.stack([1.0 + 2.0 * r[:, 0, 0] - trace, 1.0 + 2.0 * r[:, 1, 1] - trace,
                           1.0 + 2.0 * r[:, 2, 2] - trace, 1.0 + trace], axis=1)  # 4x^2 ...
    xy, xz, yz = r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1]
    wx, wy, wz = r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]
    c0, c1, c2, c3 = candidates.T
    # Row k: 4 |q_k| q (x, y, z, w) when q_k is the largest component, i.e. 2 big q.
    numerators = np.stack([np.stack([c0, xy, xz, wx], 1), np.stack([xy, c1, yz, wy], 1),
                           np.stack([xz, yz, c2, wz], 1), np.stack([wx, wy, wz, c3], 1)], 1)
    rows = np.arange(len(r))
    pick = candidates.argmax(axis=1)
    result = numerators[rows, pick] / (2.0 * np.sqrt(candidates[rows, pick]))[:, None]
    result *= np.where(result[:, 3:] < 0.0, -1.0, 1.0)
    return result


def _pose_row(placement: pin.SE3) -> np.ndarray:
    quaternion = pin.Quaternion(placement.rotation).coeffs()  # x, y, z, w
    return np.concatenate([placement.translation, quaternion])


class RobotScene:
    """The URDF's frames and their transforms for given joint positions.

    Args:
        urdf_path: the URDF (default: example-robot-data's Baxter, the models' own).
    """

    def __init__(self, urdf_path: str | Path | None = None) -> None:
        self.urdf_path = Path(urdf_path) if urdf_path else default_urdf_path()
        self.urdf_text = self.urdf_path.read_text(encoding="utf-8")
        self.model = pin.buildModelFromUrdfString(self.urdf_text) \
            if hasattr(pin, "buildModelFromUrdfString") else pin.buildModelFromUrdf(
                str(self.urdf_path))
        self._data = self.model.createData()
        frames = self.model.frames
        bodies = [index for index, frame in enumerate(frames)
                  if frame.type == pin.FrameType.BODY]
        self.root = frames[bodies[0]].name

        def parent_body(index: int) -> int | None:
            parent = frames[index].parentFrame
            while parent != index and frames[parent].type != pin.FrameType.BODY:
                if parent == 0:
                    return None
                index, parent = parent, frames[parent].parentFrame
            return parent if frames[parent].type == pin.FrameType.BODY else None

        edges, indices = [], []  # one per link but the root: (parent frame, child frame)
        for index in bodies[1:]:
            parent = parent_body(index)
            if parent is None:
                continue
            moving = frames[index].parentJoint != frames[parent].parentJoint
            edges.append(FrameEdge(frames[parent].name, frames[index].name, moving))
            indices.append((parent, index))
        self.edges: tuple[FrameEdge, ...] = tuple(edges)
        self._pairs = {moving: [pair for pair, edge in zip(indices, edges, strict=True)
                                if edge.moving == moving] for moving in (False, True)}
        self._joint_q_index = {
            self.model.names[j]: self.model.joints[j].idx_q
            for j in range(1, self.model.njoints) if self.model.joints[j].nq == 1}
        self._static_rows = self._rows(pin.neutral(self.model), moving=False)
        self._moving_batch = self._batch_of_moving_edges()

    def _batch_of_moving_edges(self) -> tuple | None:
        """Constants of parent_T_child = L M_j(q_j) R for every moving edge, or None.

        L = (parent link in its joint)^-1 (joint j in its parent), R = child link in joint
        j, M_j the joint's own motion: a rotation about z (RZ) or a translation along y
        (PY), Baxter's only kinds.  None (the slow, per-frame path) for anything else.
        """
        model, frames = self.model, self.model.frames
        lefts, rights, q_index, revolute = [], [], [], []
        for parent, child in self._pairs[True]:
            joint = frames[child].parentJoint
            kind = model.joints[joint].shortname()
            if model.parents[joint] != frames[parent].parentJoint or kind not in (
                    "JointModelRZ", "JointModelPY"):
                return None
            left = frames[parent].placement.inverse() * model.jointPlacements[joint]
            lefts.append(left.homogeneous)
            rights.append(frames[child].placement.homogeneous)
            q_index.append(model.joints[joint].idx_q)
            revolute.append(kind == "JointModelRZ")
        return (np.array(lefts), np.array(rights), np.array(q_index), np.array(revolute))

    @property
    def static_edges(self) -> list[FrameEdge]:
        return [edge for edge in self.edges if not edge.moving]

    @property
    def moving_edges(self) -> list[FrameEdge]:
        return [edge for edge in self.edges if edge.moving]

    def configuration(self, names: Sequence[str], positions: np.ndarray,
                      start: np.ndarray | None = None) -> np.ndarray:
        """The full model's q: ``start`` (default neutral) with the named joints set.

        Names the URDF does not have are ignored (another device's joints).
        """
        q = pin.neutral(self.model) if start is None else np.array(start, dtype=float)
        for name, value in zip(names, positions, strict=True):
            index = self._joint_q_index.get(name)
            if index is not None:
                q[index] = value
        return q

    def knows_any(self, names: Sequence[str]) -> bool:
        """Whether any of ``names`` is a joint of the URDF."""
        return any(name in self._joint_q_index for name in names)

    def frame_path(self, names: Sequence[str], positions: np.ndarray,
                   frame: str = "right_gripper") -> np.ndarray:
        """(N, 3): the origin of ``frame`` in the root frame, m, for (N, len(names)) joints."""
        frame_id = self.model.getFrameId(frame)
        if frame_id >= len(self.model.frames):
            raise ArmModelError(f"the URDF has no frame {frame!r}")
        path = np.empty((len(positions), 3))
        for row, values in enumerate(np.asarray(positions, dtype=float)):
            pin.framesForwardKinematics(self.model, self._data,
                                        self.configuration(names, values))
            path[row] = self._data.oMf[frame_id].translation
        return path

    def transforms_at(self, q: np.ndarray) -> np.ndarray:
        """(len(moving_edges), 7): the joint-dependent transforms at the full model's q.

        Batched: parent_T_child = L M_j(q_j) R for all edges at once (numpy), equal to the
        forward kinematics' (oMf_parent)^-1 oMf_child (tested to 1e-12).
        """
        if self._moving_batch is None:
            return self._rows(q, moving=True)
        lefts, rights, q_index, revolute = self._moving_batch
        values = np.asarray(q, dtype=float)[q_index]
        motion = np.tile(np.eye(4), (values.size, 1, 1))
        cos, sin = np.cos(values[revolute]), np.sin(values[revolute])
        motion[revolute, 0, 0], motion[revolute, 0, 1] = cos, -sin
        motion[revolute, 1, 0], motion[revolute, 1, 1] = sin, cos
        motion[~revolute, 1, 3] = values[~revolute]
        transforms = lefts @ motion @ rights
        return np.column_stack([transforms[:, :3, 3], quaternions(transforms[:, :3, :3])])

    def _rows(self, q: np.ndarray, moving: bool) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self._data, q)
        placements = self._data.oMf
        return np.array([_pose_row(placements[parent].actInv(placements[child]))
                         for parent, child in self._pairs[moving]]).reshape(-1, TRANSFORM_WIDTH)

    def static_transforms(self) -> np.ndarray:
        """(len(static_edges), 7): the fixed transforms, translation then quaternion xyzw."""
        return self._static_rows.copy()


#: Samples of the reference per second of task time in its drawn gripper path.
REFERENCE_PATH_RATE_HZ = 100.0


#: The most samples of a reference's drawn path (20 s at 100 Hz).
MAX_PATH_SAMPLES = 2000


def reference_gripper_path(scene: RobotScene, reference, rate_hz: float = REFERENCE_PATH_RATE_HZ
                           ) -> tuple[np.ndarray, np.ndarray]:
    """The reference's gripper path (N, 3) at ``rate_hz`` of task time, and its knots (K, 3).

    ``reference``: a :class:`~ptc_msgs_util.spline.PiecewiseQuintic` (joint names, knot
    times and positions, ``sample_many``).  At most :data:`MAX_PATH_SAMPLES` samples: a long
    reference is drawn at a lower rate (the work is bounded whatever its span).
    """
    span_s = float(reference.times_s[-1] - reference.times_s[0])
    rate_hz = min(rate_hz, MAX_PATH_SAMPLES / span_s) if span_s > 0 else rate_hz
    times = np.arange(reference.times_s[0], reference.times_s[-1], 1.0 / rate_hz)
    positions, _, _ = reference.sample_many(np.append(times, reference.times_s[-1]))
    names = list(reference.joint_names)
    return scene.frame_path(names, positions), scene.frame_path(names, reference.positions)


def compose(transforms: dict[str, tuple[str, np.ndarray]], target: str, root: str
            ) -> pin.SE3:
    """root_T_target from child -> (parent, row) transforms, as a tf2 lookup composes them."""
    result = pin.SE3.Identity()
    frame = target
    while frame != root:
        parent, row = transforms[frame]
        quaternion = pin.Quaternion(row[6], row[3], row[4], row[5])  # w, x, y, z
        result = pin.SE3(quaternion.matrix(), row[:3]) * result
        frame = parent
    return result
