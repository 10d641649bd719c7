"""Timed samples batched as one ``trajectory_msgs/JointTrajectory``, from templates.

The controller's ``/ptc/reference`` and ``/ptc/controller/diagnostics``
(:class:`SampleBatchWriter`), and the stamp of each point when reading them back
(:func:`batch_point_stamps`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ptc_msgs_util.cdr.definitions import JOINT_TRAJECTORY, JOINT_TRAJECTORY_FIELDDEFS
from ptc_msgs_util.cdr.walker import (
    CDR_HEADER,
    NANOSECONDS,
    TIME_STRUCT,
    serialize,
)


class SampleBatchWriter:
    """Batches of timed samples as one ``trajectory_msgs/JointTrajectory``, from templates.

    The controller's ``/ptc/reference`` (joint names; each point q_r, dq_r, ddq_r in
    rad, rad/s, rad/s^2) and ``/ptc/controller/diagnostics`` (channel names; each point the
    channels' values in ``positions``) go out ``size`` answered states a message, not one:
    at 1 kHz a publication and its reception cost the controller and the recorder more
    than the sample itself.  A point's ``time_from_start`` is its sample's task time
    (stamp - task start, exact ns) and ``header.stamp`` is the first sample's stamp, so the
    stamp of point k is ``header.stamp + time_from_start[k] - time_from_start[0]``
    (:func:`batch_point_stamps`).  A batch of one is the one-point message of the suite's
    earlier bags.  What rclpy would serialise (padding zeroed).

    Args:
        names: the ``joint_names`` field.
        fields: the point's arrays each sample fills (``positions``, ``velocities``,
            ``accelerations``), each as long as ``names``.
        size: samples per message (>= 1).
    """

    def __init__(self, names: Sequence[str], fields: Sequence[str], size: int) -> None:
        if size < 1:
            raise ValueError(f"a batch holds at least one sample, got {size}")
        self._names = list(names)
        self._fields = tuple(fields)
        self.size = size
        n, f = len(self._names), len(self._fields)
        self._stamps = np.zeros(size, dtype=np.int64)
        self._task_ns = np.zeros(size, dtype=np.int64)
        self._values = np.zeros((f, size, n))
        self.pending = 0
        self._templates: dict[int, tuple] = {}

    def _template(self, count: int) -> tuple:
        """The message with ``count`` points: buffer and where its numbers lie."""
        if count not in self._templates:
            n = len(self._names)
            point = {name: np.zeros(n) for name in self._fields}
            point["time_from_start"] = {"sec": 0, "nanosec": 0}
            template, layout = serialize(JOINT_TRAJECTORY_FIELDDEFS, JOINT_TRAJECTORY, {
                "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
                "joint_names": self._names, "points": [point] * count})
            buffer = bytearray(template)
            # Numbers are aligned from the byte after the encapsulation: index them there.
            doubles = np.frombuffer(buffer, "<f8", (len(buffer) - CDR_HEADER) // 8, CDR_HEADER)
            words = np.frombuffer(buffer, "<u4", (len(buffer) - CDR_HEADER) // 4, CDR_HEADER)
            data = [np.array([(layout.leaves[f"points[{k}].{name}"].offset - CDR_HEADER) // 8
                              + np.arange(n) for k in range(count)]) for name in self._fields]
            sec = np.array([(layout.leaves[f"points[{k}].time_from_start.sec"].offset
                             - CDR_HEADER) // 4 for k in range(count)])
            self._templates[count] = (buffer, doubles, words, data, sec,
                                      layout.leaves["header.stamp.sec"].offset)
        return self._templates[count]

    def add(self, stamp_ns: int, task_time_ns: int, *arrays: np.ndarray) -> bytes | None:
        """Add a sample; the message's bytes when this sample completes a batch, else None.

        Args:
            stamp_ns: the sample's stamp (the state it answers).
            task_time_ns: its task time, ns (>= 0).
            arrays: one per field, each as long as ``names``.
        """
        k = self.pending
        self._stamps[k] = stamp_ns
        self._task_ns[k] = task_time_ns
        for index, values in enumerate(arrays):
            self._values[index, k] = values
        self.pending = k + 1
        return self.flush() if self.pending == self.size else None

    def flush(self) -> bytes | None:
        """The message of the samples added and not yet written (None if there are none)."""
        count = self.pending
        if not count:
            return None
        self.pending = 0
        buffer, doubles, words, data, sec, stamp_offset = self._template(count)
        TIME_STRUCT.pack_into(buffer, stamp_offset, *divmod(int(self._stamps[0]), NANOSECONDS))
        seconds, nanoseconds = np.divmod(self._task_ns[:count], NANOSECONDS)
        words[sec] = seconds
        words[sec + 1] = nanoseconds
        for index, where in enumerate(data):
            doubles[where] = self._values[index, :count]
        return bytes(buffer)


def batch_point_stamps(header_stamp_ns: np.ndarray, time_from_start_ns: np.ndarray,
                       first_time_from_start_ns: np.ndarray) -> np.ndarray:
    """The stamps of batched points (:class:`SampleBatchWriter`), ns (elementwise)."""
    return header_stamp_ns + time_from_start_ns - first_time_from_start_ns
