"""The suite's bags, in layers; no rclpy anywhere in them (they run without ROS).

* :mod:`~ptc_msgs_util.bag.layout`: the recording layout (topics, types, latched topics);
* :mod:`~ptc_msgs_util.bag.metadata`: rosbag2 metadata.yaml (version 9), built and read;
* :mod:`~ptc_msgs_util.bag.writer`: :class:`BagWriter` (rosbag2 MCAP, crash-safe);
* :mod:`~ptc_msgs_util.bag.message_builders`: messages built with the ``rosbags`` type store;
* :mod:`~ptc_msgs_util.bag.source`: opening a rosbag2 (MCAP, sqlite3) or ROS 1 bag;
* :mod:`~ptc_msgs_util.bag.decode`: decoding a topic in bulk, layout by layout;
* :mod:`~ptc_msgs_util.bag.samples`: a topic's messages as per-message arrays, by joint name;
* :mod:`~ptc_msgs_util.bag.streams`: states, commands, channels, reference samples onto rows;
* :mod:`~ptc_msgs_util.bag.provenance`: run info, recorded parameters, the law's values;
* :mod:`~ptc_msgs_util.bag.losses`: losses per publisher, foreign messages;
* :mod:`~ptc_msgs_util.bag.run`: :func:`read_run`, the topics aligned into a ``RunData``;
* :mod:`~ptc_msgs_util.bag.check`: ``ptc bag check``: complete, truncated, repaired;
* :mod:`~ptc_msgs_util.bag.mcap_records`: an .mcap read record by record, scanned or copied;
* :mod:`~ptc_msgs_util.bag.rosbags_check`: ``ptc bag check`` of ROS 1 and sqlite3 bags;
* :mod:`~ptc_msgs_util.bag.scene`: ``/robot_description``, ``/tf_static``, ``/tf`` of a bag;
* :mod:`~ptc_msgs_util.bag.offline`: :func:`write_offline_bag`, the offline run's bag.
"""

from ptc_msgs_util.bag.check import BagReport, check_bag, repair_bag
from ptc_msgs_util.bag.losses import publisher_accounts, stamp_gaps
from ptc_msgs_util.bag.offline import write_offline_bag
from ptc_msgs_util.bag.run import read_run, rejected_messages
from ptc_msgs_util.bag.source import BagReadError, find_bag
from ptc_msgs_util.bag.writer import BagWriter

__all__ = ["BagReadError", "BagReport", "BagWriter", "check_bag", "find_bag",
           "publisher_accounts", "read_run", "rejected_messages", "repair_bag", "stamp_gaps",
           "write_offline_bag"]
