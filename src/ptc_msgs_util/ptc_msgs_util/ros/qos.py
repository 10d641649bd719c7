"""QoS profiles of the suite, chosen so that the loop stays fast and the recorder loses nothing.

- Stream publishers (states, commands, reference samples, diagnostics): RELIABLE, KEEP_LAST
  with a deep history (5 s at 1 kHz).  A slow reliable reader (the recorder) gets every
  sample it can take within that second; the publisher never blocks (KEEP_ALL would).
- Loop readers (the controller's state input, the robot's command input): RELIABLE (lock-step
  needs delivery to be guaranteed) and a history of LOOP_READER_DEPTH.  They act on the
  newest valid sample only, but the history is shared by every writer of the topic: with
  depth 1, a second publisher (a flood of malformed messages, a foreign commander) would
  overwrite the loop's own sample before the loop takes it.
- The recorder: RELIABLE, deep KEEP_LAST, to take everything.
- Latched topics (the reference trajectory, the run description): RELIABLE,
  TRANSIENT_LOCAL, depth 1, so late joiners get the last one.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ptc_msgs_util.baxter import STREAM_HISTORY_DEPTH

STREAM_PUBLISHER = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=STREAM_HISTORY_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

#: Samples a loop reader holds between two takes: room for a burst of other writers'.
LOOP_READER_DEPTH = 64

LOOP_READER = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=LOOP_READER_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

RECORDER_READER = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=STREAM_HISTORY_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: Control topics of the real robot (timeout, enable, suppression, rate): small and reliable.
CONTROL = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
#: The live view's readers of the streams: BEST_EFFORT, depth 1.  It shows the newest sample
#: at its own rate and never asks the loop's publishers for a repair or an acknowledgement.
LIVE_VIEW_READER = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
