"""The suite's bags: the recording layout, opening, bulk decoding and reading a run."""

from ptc_msgs_util.bag.run import lost_messages, read_run
from ptc_msgs_util.bag.source import BagReadError

__all__ = ["BagReadError", "lost_messages", "read_run"]
