"""At exit: the readers of the robot's last messages (a recorder) get time to acknowledge them."""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.publisher import Publisher

from ptc_msgs_util import baxter

#: At exit: time the readers (the recorder) get to acknowledge the last messages.
FINAL_ACK_TIMEOUT = Duration(seconds=2)
#: At exit, the joint states: a recorder starved of CPU can be seconds behind (seen in
#: company on 2 cores: 3.5 s, its last 1.4 s lost when the robot left after 2 s); the writer
#: keeps STREAM_HISTORY_DEPTH (5 s) of them to repair from, so it waits as long, saying so.
FINAL_STATE_ACK_TIMEOUT_S = 5.0
#: ... and says what it waits for once it has waited this long.
FINAL_ACK_NOTICE_S = 1.0


def wait_for_states_acked(publisher: Publisher, logger,
                          timeout_s: float = FINAL_STATE_ACK_TIMEOUT_S) -> None:
    """Let every reliable reader of the joint states (a recorder) get the last of them.

    At most ``timeout_s`` (a robot asked to stop has its shutdown budget's rest only).
    """
    notice_s = min(FINAL_ACK_NOTICE_S, timeout_s)
    if publisher.wait_for_all_acked(Duration(nanoseconds=int(notice_s * 1e9))):
        return
    rest = timeout_s - notice_s
    if rest <= 0:
        logger.warning(f"a reader of {baxter.TOPIC_JOINT_STATES} did not acknowledge the last "
                       "states before the shutdown's budget ran out")
        return
    logger.info(
        f"waiting up to {rest:g} s more for the {publisher.get_subscription_count()} "
        f"reader(s) of {baxter.TOPIC_JOINT_STATES} to acknowledge the last states "
        "(a recorder behind)")
    if not publisher.wait_for_all_acked(Duration(seconds=rest)):
        logger.warning(
            f"a reader of {baxter.TOPIC_JOINT_STATES} did not acknowledge the last states "
            f"within {timeout_s:g} s: its recording may lack the last ones")
