"""``/ptc/reference`` and ``/ptc/controller/diagnostics``: every answer's sample and channels.

For every answered state, the reference sample the law used and the named channels (t,
mu1, |z|, |w|, psi, compute time, errors) as JointTrajectory points, one per state
(``time_from_start`` its task time), sent in batches of ``sample_batch`` states; a new
task starts batches of its own.
"""

from __future__ import annotations

import math

import numpy as np
from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory

from ptc_controller.tracking import Command
from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import SampleBatchWriter
from ptc_msgs_util.ros import qos


class AnswerSamples:
    """The two batched streams of the answers (:class:`SampleBatchWriter` templates)."""

    def __init__(self, node: Node, batch: int) -> None:
        self.reference_publisher = node.create_publisher(
            JointTrajectory, baxter.TOPIC_REFERENCE_SAMPLE, qos.STREAM_PUBLISHER)
        self.diagnostics_publisher = node.create_publisher(
            JointTrajectory, baxter.TOPIC_CONTROLLER_DIAGNOSTICS, qos.STREAM_PUBLISHER)
        self._reference_batch = SampleBatchWriter(
            list(baxter.RIGHT_ARM_JOINTS), ("positions", "velocities", "accelerations"), batch)
        self._diagnostics_batch = SampleBatchWriter(
            baxter.CONTROLLER_DIAGNOSTIC_CHANNELS, ("positions",), batch)
        self._batch_task_start_ns: int | None = None
        self._channels = np.zeros(len(baxter.CONTROLLER_DIAGNOSTIC_CHANNELS))

    def add(self, answer: Command, task_start_ns: int, error: np.ndarray,
            compute_ns: int) -> None:
        """The answer's reference sample and channels into their batches (sent when full)."""
        sample, out, t = answer.reference, answer.law, answer.task_time_s
        if task_start_ns != self._batch_task_start_ns:  # a new task: its own batches
            self.flush()
            self._batch_task_start_ns = task_start_ns
        task_ns = answer.stamp_ns - task_start_ns
        channels, scalars = self._channels, len(baxter.CONTROLLER_SCALAR_CHANNELS)
        channels[:scalars] = (t, out.mu1, math.sqrt(out.z @ out.z), math.sqrt(out.w @ out.w),
                              out.psi, compute_ns * 1e-9)
        channels[scalars:] = error
        reference = self._reference_batch.add(answer.stamp_ns, task_ns, sample.position,
                                              sample.velocity, sample.acceleration)
        diagnostics = self._diagnostics_batch.add(answer.stamp_ns, task_ns, channels)
        if reference is not None:
            self.reference_publisher.publish(reference)
        if diagnostics is not None:
            self.diagnostics_publisher.publish(diagnostics)

    def flush(self) -> None:
        """Send the reference samples and channels not sent yet (a part batch)."""
        for batch, publisher in ((self._reference_batch, self.reference_publisher),
                                 (self._diagnostics_batch, self.diagnostics_publisher)):
            data = batch.flush()
            if data is not None:
                publisher.publish(data)
