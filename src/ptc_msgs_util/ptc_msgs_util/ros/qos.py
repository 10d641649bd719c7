"""QoS profiles of the suite, chosen so that the loop stays fast and the recorder loses nothing.

- Stream publishers (states, commands, reference samples, diagnostics): RELIABLE, KEEP_LAST
  with a deep history (1 s at 1 kHz).  A slow reliable reader (the recorder) gets every
  sample it can take within that second; the publisher never blocks (KEEP_ALL would).
- Loop readers (the controller's state input, the robot's command input): RELIABLE, depth 1:
  they act on the newest sample only, and lock-step needs delivery to be guaranteed.
- The recorder: RELIABLE, deep KEEP_LAST, to take everything.
- Latched topics (the reference trajectory, the run description): RELIABLE,
  TRANSIENT_LOCAL, depth 1, so late joiners get the last one.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Samples a stream publisher keeps for slow reliable readers (1 s at 1 kHz).
STREAM_HISTORY_DEPTH = 1000

STREAM_PUBLISHER = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=STREAM_HISTORY_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

LOOP_READER = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1,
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
