"""One walker over ROS message definitions for serialised bytes, and the codecs built on it.

Definitions come in the form of rosbags' ``typestore.fielddefs``: message type ->
``(constants, fields)``, each field ``(name, (Nodetype, argument))``.  :func:`walk` goes through
a message's bytes once, by its definition, and returns its :class:`Layout`: where each numeric
field lies (path -> offset, dtype, count), which bytes fix the layout, the strings it passed
and where each sequence's element count is.  :func:`serialize` is the same walk writing a
message instead of reading one.  Paths join field names with '.', elements of message arrays
as ``points[0]``: ``header.stamp.sec``, ``position``, ``points[0].time_from_start.nanosec``.

The two formats:

* ROS 2 CDR (XCDR1): a 4-byte encapsulation header (``00 01`` little endian, ``00 00`` big
  endian, then two option bytes); every primitive aligned to its own size, counted from the
  byte after the header (padding bytes carry no meaning); a string is a uint32 length that
  counts its terminating NUL, then its bytes; a sequence is a uint32 element count, then the
  elements (an array of primitives aligned to its element size only if it is not empty); a
  fixed-size array has no count.
* ROS 1: little endian, no header, no alignment, strings without the NUL.

Two messages of one type and length whose structure bytes (encapsulation, every length and
count, the string bytes) are equal have the same layout; their padding may differ.

The modules:

* :mod:`~ptc_msgs_util.cdr.walker`: :func:`walk`, :func:`serialize`, :class:`Layout`;
* :mod:`~ptc_msgs_util.cdr.definitions`: the literal JointState and JointTrajectory
  definitions (so nothing of ROS or rosbags is imported);
* :mod:`~ptc_msgs_util.cdr.joint_state`: ``sensor_msgs/JointState`` (ROS 2 CDR, little
  endian) in the 1 kHz loop as bytes: :class:`JointStateWriter` fills a template in place,
  :class:`JointStateReader` reads the arrays as numpy views into the received bytes; both
  walk the layout (the slow path) only when the names or array lengths change;
* :mod:`~ptc_msgs_util.cdr.sample_batch`: the controller's batched samples
  (:class:`SampleBatchWriter`, :func:`batch_point_stamps`).

Their public names are importable from here.
"""


from ptc_msgs_util.cdr.definitions import (
    JOINT_STATE,
    JOINT_STATE_FIELDDEFS,
    JOINT_TRAJECTORY,
    JOINT_TRAJECTORY_FIELDDEFS,
)
from ptc_msgs_util.cdr.joint_state import (
    DecodedJointState,
    JointStateCdrError,
    JointStateReader,
    JointStateWriter,
    clock_message,
    encode_joint_state,
    header_stamp_ns,
)
from ptc_msgs_util.cdr.sample_batch import SampleBatchWriter, batch_point_stamps
from ptc_msgs_util.cdr.walker import (
    ENCAPSULATION_CDR_LE,
    NANOSECONDS,
    CdrError,
    Layout,
    Leaf,
    Nodetype,
    serialize,
    walk,
)

__all__ = ["CdrError", "DecodedJointState", "ENCAPSULATION_CDR_LE", "JOINT_STATE",
           "JOINT_STATE_FIELDDEFS", "JOINT_TRAJECTORY", "JOINT_TRAJECTORY_FIELDDEFS",
           "JointStateCdrError", "JointStateReader", "JointStateWriter", "Layout", "Leaf",
           "NANOSECONDS", "Nodetype", "SampleBatchWriter", "batch_point_stamps", "clock_message",
           "encode_joint_state", "header_stamp_ns", "serialize", "walk"]
