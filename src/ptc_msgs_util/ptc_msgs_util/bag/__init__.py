"""The suite's bags: the recording layout, writing, opening, bulk decoding and reading a run."""

from ptc_msgs_util.bag.run import lost_messages, read_run
from ptc_msgs_util.bag.source import BagReadError
from ptc_msgs_util.bag.writer import BagWriter, write_offline_bag

__all__ = ["BagReadError", "BagWriter", "lost_messages", "read_run", "write_offline_bag"]
