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

#: Transform fields per row: translation x, y, z (m), then quaternion x, y, z, w.
TRANSFORM_WIDTH = 7


@dataclass(frozen=True)
class FrameEdge:
    """One parent link -> child link transform of the tree."""

    parent: str
    child: str
    moving: bool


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

        edges, indices = [], []
        for index in bodies[1:]:
            parent = parent_body(index)
            if parent is None:
                continue
            moving = frames[index].parentJoint != frames[parent].parentJoint
            edges.append(FrameEdge(frames[parent].name, frames[index].name, moving))
            indices.append((parent, index))
        self.edges: tuple[FrameEdge, ...] = tuple(edges)
        self._indices = indices
        self._joint_q_index = {
            self.model.names[j]: self.model.joints[j].idx_q
            for j in range(1, self.model.njoints) if self.model.joints[j].nq == 1}
        self._static_rows = self._rows(pin.neutral(self.model), moving=False)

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
            raise ValueError(f"the URDF has no frame {frame!r}")
        path = np.empty((len(positions), 3))
        for row, values in enumerate(np.asarray(positions, dtype=float)):
            pin.framesForwardKinematics(self.model, self._data,
                                        self.configuration(names, values))
            path[row] = self._data.oMf[frame_id].translation
        return path

    def transforms_at(self, q: np.ndarray) -> np.ndarray:
        """(len(moving_edges), 7): the joint-dependent transforms at the full model's q."""
        return self._rows(q, moving=True)

    def _rows(self, q: np.ndarray, moving: bool) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self._data, q)
        placements = self._data.oMf
        return np.array([
            _pose_row(placements[parent].actInv(placements[child]))
            for (parent, child), edge in zip(self._indices, self.edges, strict=True)
            if edge.moving == moving]).reshape(-1, TRANSFORM_WIDTH)

    def static_transforms(self) -> np.ndarray:
        """(len(static_edges), 7): the fixed transforms, translation then quaternion xyzw."""
        return self._static_rows.copy()

    def moving_transforms(self, names: Sequence[str], positions: np.ndarray) -> np.ndarray:
        """(len(moving_edges), 7): the joint-dependent transforms at a joint state."""
        return self._rows(self.configuration(names, positions), moving=True)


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
