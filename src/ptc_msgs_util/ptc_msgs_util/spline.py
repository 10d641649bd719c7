"""Piecewise-quintic joint reference: q_r(t), dq_r(t), ddq_r(t) from knots.

Each segment [t_i, t_(i+1)] is the unique quintic that matches position, velocity and
acceleration at both knots, so the whole reference is C2 with bounded derivatives (the
paper's Assumption 3).  Rest-to-rest segments (zero velocity and acceleration at both knots)
are the minimum-jerk profile q0 + (q1 - q0)(10 s^3 - 15 s^4 + 6 s^5).  This is also how a
``trajectory_msgs/JointTrajectory`` whose points carry positions, velocities and accelerations
is interpolated, so the knots travel over ROS without loss.

Before the first knot the reference rests at the first position; after the last it rests at
the last (velocity and acceleration zero).  Times in seconds, angles in radians.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ptc_msgs_util.boundary import InputRejected, check_names, duration_ns
from ptc_msgs_util.errors import SplineError
from ptc_msgs_util.joint_map import JointMap

#: A reference message's limits by default: knots, and the time from the first to the last.
#: The pick-and-place has 9 knots over 17 s; a planner's trajectory sampled at 100 Hz for
#: 100 s has 10 000.
MAX_KNOTS = 10_000
MAX_SPAN_S = 3600.0
#: The most joint names a reference may carry, and their length (as a JointState's).
MAX_NAMES = 64
MAX_NAME_CHARS = 128


def _quintic_coefficients(
    p0: np.ndarray, v0: np.ndarray, a0: np.ndarray,
    p1: np.ndarray, v1: np.ndarray, a1: np.ndarray, h: float,
) -> np.ndarray:
    """Coefficients c0..c5 (rows) of p(s) = sum c_k s^k, s in [0, h], per joint (columns)."""
    dp = p1 - p0
    c3 = (20.0 * dp - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h**2) / (2.0 * h**3)
    c4 = (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h**2) / (2.0 * h**4)
    c5 = (12.0 * dp - 6.0 * (v1 + v0) * h - (a0 - a1) * h**2) / (2.0 * h**5)
    return np.vstack([p0, v0, 0.5 * a0, c3, c4, c5])


@dataclass(frozen=True)
class ReferenceSample:
    """q_r, dq_r, ddq_r at one instant, in the spline's joint order."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


class Reference(Protocol):
    """What a controller needs of a reference: q_r, dq_r, ddq_r at any task time, s."""

    def sample(self, t_s: float) -> ReferenceSample: ...


class PiecewiseQuintic:
    """A C2 joint-space reference through knots.

    Args:
        joint_names: names of the columns.
        times_s: knot times, strictly increasing, shape (K,), K >= 2.
        positions: knot positions, shape (K, J).
        velocities: knot velocities, shape (K, J); zeros when omitted.
        accelerations: knot accelerations, shape (K, J); zeros when omitted.
    """

    def __init__(
        self,
        joint_names: tuple[str, ...],
        times_s: np.ndarray,
        positions: np.ndarray,
        velocities: np.ndarray | None = None,
        accelerations: np.ndarray | None = None,
    ) -> None:
        times = np.asarray(times_s, dtype=float)
        positions = np.asarray(positions, dtype=float)
        velocities = (np.zeros_like(positions) if velocities is None
                      else np.asarray(velocities, float))
        accelerations = (
            np.zeros_like(positions) if accelerations is None else np.asarray(accelerations, float)
        )
        num_joints = len(joint_names)
        if times.ndim != 1 or times.size < 2:
            raise SplineError("a reference needs at least two knots")
        for label, array in (("positions", positions), ("velocities", velocities),
                             ("accelerations", accelerations)):
            if array.shape != (times.size, num_joints):
                raise SplineError(
                     f"{label} must have shape ({times.size}, {num_joints}), got {array.shape}"
                 )
            if not np.all(np.isfinite(array)):
                raise SplineError(f"{label} contain non-finite values")
        if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0.0):
            raise SplineError("knot times must be finite and strictly increasing")
        self.joint_names = tuple(joint_names)
        self.times_s = times
        self.positions = positions
        self.velocities = velocities
        self.accelerations = accelerations
        self._knot_times = times.tolist()
        self._coefficients = [
            _quintic_coefficients(
                positions[i], velocities[i], accelerations[i],
                positions[i + 1], velocities[i + 1], accelerations[i + 1],
                float(times[i + 1] - times[i]),
            )
            for i in range(times.size - 1)
        ]
        self._rest_first = ReferenceSample(positions[0].copy(), np.zeros(num_joints),
                                           np.zeros(num_joints))
        self._rest_last = ReferenceSample(positions[-1].copy(), np.zeros(num_joints),
                                          np.zeros(num_joints))

    @classmethod
    def rest_to_rest(
        cls, joint_names: tuple[str, ...], times_s: np.ndarray, positions: np.ndarray
    ) -> PiecewiseQuintic:
        """Minimum-jerk segments that start and end at rest at every waypoint."""
        return cls(joint_names, times_s, positions)

    @property
    def start_time_s(self) -> float:
        return self._knot_times[0]

    @property
    def end_time_s(self) -> float:
        return self._knot_times[-1]

    def sample(self, t_s: float) -> ReferenceSample:
        """q_r, dq_r, ddq_r at one time (the controller's hot path: one small matmul)."""
        if t_s <= self._knot_times[0]:
            return self._rest_first
        if t_s >= self._knot_times[-1]:
            return self._rest_last
        segment = bisect.bisect_right(self._knot_times, t_s) - 1
        s = t_s - self._knot_times[segment]
        s2 = s * s
        s3 = s2 * s
        s4 = s3 * s
        basis = np.array([
            [1.0, s, s2, s3, s4, s4 * s],
            [0.0, 1.0, 2.0 * s, 3.0 * s2, 4.0 * s3, 5.0 * s4],
            [0.0, 0.0, 2.0, 6.0 * s, 12.0 * s2, 20.0 * s3],
        ])
        position, velocity, acceleration = basis @ self._coefficients[segment]
        return ReferenceSample(position, velocity, acceleration)

    def sample_many(self, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised q_r, dq_r, ddq_r at many times, each of shape (N, J)."""
        times = np.asarray(times_s, dtype=float)
        num_joints = len(self.joint_names)
        position = np.empty((times.size, num_joints))
        velocity = np.zeros((times.size, num_joints))
        acceleration = np.zeros((times.size, num_joints))
        segment = np.clip(np.searchsorted(self.times_s, times, side="right") - 1,
                          0, len(self._coefficients) - 1)
        before = times <= self.times_s[0]
        after = times >= self.times_s[-1]
        inside = ~(before | after)
        position[before] = self.positions[0]
        position[after] = self.positions[-1]
        coefficients = np.stack(self._coefficients)[segment[inside]]  # (n, 6, J)
        s = (times[inside] - self.times_s[segment[inside]])[:, None]
        c = [coefficients[:, k, :] for k in range(6)]
        position[inside] = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
        velocity[inside] = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))
        acceleration[inside] = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))
        return position, velocity, acceleration


class GridSampledReference:
    """A reference sampled ahead (vectorised) at instants known in advance.

    :meth:`sample` answers at those instants from the table, anywhere else from the spline.

    Same values as :meth:`PiecewiseQuintic.sample_many`; for a loop that knows its instants in
    advance (the offline loop) it saves evaluating the quintic once per tick.

    Args:
        reference: the spline.
        times_s: the instants, a grid t_k = k dt up to rounding (k = 0..n-1), s.
    """

    def __init__(self, reference: PiecewiseQuintic, times_s: np.ndarray) -> None:
        self.reference = reference
        self.times_s = np.asarray(times_s, dtype=float)
        self.dt_s = float(self.times_s[1] - self.times_s[0]) if self.times_s.size > 1 else 1.0
        self.position, self.velocity, self.acceleration = reference.sample_many(self.times_s)
        self._last_time_s, self._last_sample = math.nan, None

    def sample(self, t_s: float) -> ReferenceSample:
        """q_r, dq_r, ddq_r at ``t_s`` (the last answer again for the same ``t_s``)."""
        if t_s == self._last_time_s:
            return self._last_sample
        k = int(round(t_s / self.dt_s))
        if 0 <= k < self.times_s.size and t_s == self.times_s[k]:
            sample = ReferenceSample(self.position[k], self.velocity[k], self.acceleration[k])
        else:
            sample = self.reference.sample(t_s)
        self._last_time_s, self._last_sample = t_s, sample
        return sample


def spline_from_trajectory(message: Any, mapping: JointMap, max_knots: int = MAX_KNOTS,
                           max_span_s: float = MAX_SPAN_S) -> PiecewiseQuintic:
    """The reference a JointTrajectory describes, columns mapped to ``mapping``'s joints.

    ``message`` is read through attributes only: an rclpy message or a rosbags one.

    Every point must carry positions, velocities and accelerations (the knots of C2
    quintic segments).  The number of points (2 to ``max_knots``) and of names is checked
    before any point is read; times are ``time_from_start``, from >= 0, strictly
    increasing, over at most ``max_span_s``.

    Raises:
        InputRejected: with the reason (``too_large`` past a limit).
    """
    points = message.points
    if len(points) < 2:
        raise InputRejected(f"a reference needs at least two points, got {len(points)}")
    if len(points) > max_knots:
        raise InputRejected(f"a reference of {len(points)} points, over the limit of "
                            f"{max_knots}", "too_large")
    names = check_names(message.joint_names, MAX_NAMES, MAX_NAME_CHARS, "joint_names")
    columns = {field: [] for field in ("positions", "velocities", "accelerations")}
    times = []
    for index, point in enumerate(points):
        for field, values in columns.items():
            try:
                values.append(mapping.gather(names, getattr(point, field), field))
            except InputRejected as error:
                raise InputRejected(f"point {index}: {error}", error.kind) from None
        times.append(duration_ns(point.time_from_start.sec, point.time_from_start.nanosec,
                                 f"point {index}'s time_from_start") * 1e-9)
    if times[0] < 0.0:
        raise InputRejected(f"the first point is at {times[0]:g} s (a reference starts at "
                            ">= 0)", "out_of_range")
    if times[-1] - times[0] > max_span_s:
        raise InputRejected(f"a reference over {times[-1] - times[0]:g} s, over the limit of "
                            f"{max_span_s:g} s", "too_large")
    try:
        return PiecewiseQuintic(mapping.joint_names, np.array(times),
                                np.array(columns["positions"]), np.array(columns["velocities"]),
                                np.array(columns["accelerations"]))
    except ValueError as error:
        raise InputRejected(str(error)) from None
