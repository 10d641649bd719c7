"""The live view's messages: Foxglove JSON built from decoded data, and the URDF's meshes.

What :mod:`ptc_msgs_util.ros.live_view` serves over Foxglove's WebSocket protocol, as
JSON-ready dicts (the channels' encoding is ``json``):

* ``/tf``: ``foxglove.FrameTransforms`` from :class:`~ptc_msgs_util.robot_scene.RobotScene`
  (the moving edges at a joint state, stamped with the state's stamp), and the fixed edges
  once a client subscribes (``/tf_static``, the same schema);
* ``/ptc/reference_path``: ``foxglove.SceneUpdate`` with one entity in the root frame, a
  line strip of the reference's gripper path and its knots as points;
* plottable channels (a schema of plain numbers): the joint states by name, the tracking
  errors (deg) and mu1 of the controller's newest point, the measured torques with Baxter's
  limits, and the gripper's state.

:class:`MeshAssets` answers the SDK's asset requests: ``package://<package>/<path>`` of the
URDF, from the installed package directory, refusing any path that leaves it.  Pure: no ROS,
no clock (every stamp is an argument).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ptc_msgs_util.baxter import RIGHT_ARM_JOINTS, TORQUE_LIMITS_NM
from ptc_msgs_util.gripper import GripperState
from ptc_msgs_util.robot_scene import FrameEdge

NANOSECONDS = 1_000_000_000
FRAME_TRANSFORMS = "foxglove.FrameTransforms"
SCENE_UPDATE = "foxglove.SceneUpdate"

_TIME = {"type": "object", "properties": {"sec": {"type": "integer"},
                                          "nsec": {"type": "integer"}}}
_VECTOR = {"type": "object", "properties": {axis: {"type": "number"} for axis in "xyz"}}
_QUATERNION = {"type": "object", "properties": {axis: {"type": "number"} for axis in "xyzw"}}
#: JSON schemas of the Foxglove message types the view uses (the fields it fills).
SCHEMAS: dict[str, dict] = {
    FRAME_TRANSFORMS: {"type": "object", "properties": {"transforms": {
        "type": "array", "items": {"type": "object", "properties": {
            "timestamp": _TIME, "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"}, "translation": _VECTOR,
            "rotation": _QUATERNION}}}}},
    "std_msgs/msg/String": {"type": "object", "properties": {"data": {"type": "string"}}},
    SCENE_UPDATE: {"type": "object", "properties": {
        "deletions": {"type": "array"}, "entities": {"type": "array", "items": {
            "type": "object", "properties": {
                "timestamp": _TIME, "frame_id": {"type": "string"}, "id": {"type": "string"},
                "frame_locked": {"type": "boolean"}, "lines": {"type": "array"},
                "spheres": {"type": "array"}}}}}},
}
#: Width of the reference path's line and diameter of its knots, m.
PATH_WIDTH_M, KNOT_SIZE_M = 0.005, 0.03


def stamp(stamp_ns: int) -> dict[str, int]:
    """Foxglove's time: whole seconds and nanoseconds."""
    sec, nsec = divmod(int(stamp_ns), NANOSECONDS)
    return {"sec": sec, "nsec": nsec}


def frame_transforms(stamp_ns: int, edges: Sequence[FrameEdge], rows: np.ndarray) -> dict:
    """``foxglove.FrameTransforms``: one transform per edge, rows translation + xyzw."""
    time = stamp(stamp_ns)
    return {"transforms": [
        {"timestamp": time, "parent_frame_id": edge.parent, "child_frame_id": edge.child,
         "translation": {"x": float(row[0]), "y": float(row[1]), "z": float(row[2])},
         "rotation": {"x": float(row[3]), "y": float(row[4]), "z": float(row[5]),
                      "w": float(row[6])}}
        for edge, row in zip(edges, rows, strict=True)]}


def transforms_by_child(message: Mapping) -> dict[str, tuple[str, np.ndarray]]:
    """Each child frame -> (parent, row) of a FrameTransforms message (for ``compose``)."""
    result = {}
    for transform in message["transforms"]:
        t, r = transform["translation"], transform["rotation"]
        result[transform["child_frame_id"]] = (transform["parent_frame_id"], np.array(
            [t["x"], t["y"], t["z"], r["x"], r["y"], r["z"], r["w"]]))
    return result


def _points(points: np.ndarray) -> list[dict[str, float]]:
    return [{"x": float(x), "y": float(y), "z": float(z)} for x, y, z in points]


def reference_path_update(stamp_ns: int, frame: str, path: np.ndarray,
                          knots: np.ndarray) -> dict:
    """``foxglove.SceneUpdate``: the reference's gripper path (a line) and knots (spheres)."""
    return {"deletions": [], "entities": [{
        "timestamp": stamp(stamp_ns), "frame_id": frame, "id": "ptc_reference",
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False, "metadata": [],
        "arrows": [], "cubes": [], "cylinders": [], "triangles": [], "texts": [],
        "models": [],
        "lines": [{"type": 0, "pose": _IDENTITY_POSE, "thickness": PATH_WIDTH_M,
                   "scale_invariant": False, "points": _points(path),
                   "color": {"r": 0.1, "g": 0.8, "b": 0.2, "a": 1.0}, "colors": [],
                   "indices": []}],
        "spheres": [{"pose": {"position": point, "orientation": _IDENTITY_POSE["orientation"]},
                     "size": {"x": KNOT_SIZE_M, "y": KNOT_SIZE_M, "z": KNOT_SIZE_M},
                     "color": {"r": 1.0, "g": 0.6, "b": 0.0, "a": 0.8}}
                    for point in _points(knots)]}]}


_IDENTITY_POSE = {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                  "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}


def _finite(value: float) -> float | None:
    """JSON has no NaN or infinity: those become null."""
    value = float(value)
    return value if math.isfinite(value) else None


def joint_state_message(stamp_ns: int, names: Sequence[str], position: np.ndarray,
                        velocity: np.ndarray, effort: np.ndarray) -> dict:
    """The joint state by name: positions (rad), velocities (rad/s), efforts (Nm)."""
    def by_name(values: np.ndarray) -> dict[str, float | None]:
        return {name: _finite(v) for name, v in zip(names, values, strict=False)}
    return {"timestamp": stamp(stamp_ns), "name": list(names), "position": by_name(position),
            "velocity": by_name(velocity), "effort": by_name(effort)}


def torque_message(stamp_ns: int, names: Sequence[str], effort: np.ndarray) -> dict:
    """The right arm's measured torques (Nm) by joint, with Baxter's limits (+-50 / 15 Nm)."""
    measured = dict(zip(names, effort, strict=False))
    return {"timestamp": stamp(stamp_ns),
            "torque": {joint: _finite(measured[joint]) for joint in RIGHT_ARM_JOINTS
                       if joint in measured},
            "limit": {joint: float(limit) for joint, limit
                      in zip(RIGHT_ARM_JOINTS, TORQUE_LIMITS_NM, strict=True)},
            "lower_limit": {joint: -float(limit) for joint, limit
                            in zip(RIGHT_ARM_JOINTS, TORQUE_LIMITS_NM, strict=True)}}


def controller_message(stamp_ns: int, channels: Sequence[str], values: Sequence[float]) -> dict:
    """One point of the controller's diagnostics: mu1, |z|, |w|, psi, errors (deg) by joint."""
    named = dict(zip(channels, values, strict=False))
    scalars = {key: _finite(named[key]) for key in ("task_time_s", "mu1", "z_norm", "w_norm",
                                                    "psi") if key in named}
    errors = {key.removeprefix("error_"): _finite(math.degrees(value))
              for key, value in named.items() if key.startswith("error_")}
    return {"timestamp": stamp(stamp_ns), **scalars, "error_deg": errors,
            "max_abs_error_deg": max((abs(e) for e in errors.values() if e is not None),
                                     default=None)}


def gripper_message(stamp_ns: int, state: GripperState) -> dict:
    """The gripper's state (EndEffectorState's fields, checked: :mod:`ptc_msgs_util.gripper`)."""
    return {"timestamp": stamp(stamp_ns), **dataclasses.asdict(state)}


_PACKAGE_URI = re.compile(r"package://([^/]+)/(.+)")
_URDF_PACKAGES = re.compile(r'"package://([^/"]+)/')


class MeshAssets:
    """The SDK's asset handler: ``package://<package>/<path>`` -> the file's bytes, or None.

    Args:
        roots: package name -> its directory.  A path that resolves outside its package
            directory (``..``, a symbolic link out) or names an unknown package is refused.
    """

    def __init__(self, roots: Mapping[str, Path]) -> None:
        self.roots = {name: Path(root).resolve() for name, root in roots.items()}
        self.refused: list[str] = []

    @classmethod
    def for_urdf(cls, urdf_path: Path, urdf_text: str) -> MeshAssets:
        """The packages the URDF's ``package://`` URIs name, found among its ancestors.

        example-robot-data installs ``share/example-robot-data/robots/...``: the package
        ``example-robot-data`` is the ancestor directory of that name.
        """
        ancestors = Path(urdf_path).resolve().parents
        roots = {}
        for name in set(_URDF_PACKAGES.findall(urdf_text)):
            found = next((a for a in ancestors if a.name == name), None)
            if found is not None:
                roots[name] = found
        return cls(roots)

    def path_of(self, uri: str) -> Path | None:
        """The file a URI names, or None (not a package URI, unknown, outside, missing)."""
        match = _PACKAGE_URI.fullmatch(uri)
        root = self.roots.get(match.group(1)) if match else None
        if root is None:
            return None
        path = (root / match.group(2)).resolve()
        if not path.is_relative_to(root) or not path.is_file():
            return None
        return path

    def __call__(self, uri: str) -> bytes | None:
        path = self.path_of(uri)
        if path is None:
            self.refused.append(uri)
            return None
        return path.read_bytes()
