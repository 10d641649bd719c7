"""The suite's error bases: one root, one base per package (this one for ``ptc_msgs_util``).

``except PtcError`` catches every error the suite raises on purpose; each package's errors
derive from that package's base (``ptc_controller.errors.ControllerError``,
``ptc_baxter_sim.errors.SimulatedRobotError``, ``ptc_trajectory.errors.TrajectoryError``,
``ptc_bringup.errors.BringupError``), and each is also the builtin it stands for: errors of
bad input are ``ValueError``, a missing file ``FileNotFoundError``, a failure of librcl
``RuntimeError`` or ``OSError``, so code that catches the builtin keeps working.  ``ptc``
reports one its command did not catch as ``ptc <command>: error: <message>``, one line, and
exits 2 (:func:`ptc_bringup.cli.main`).  This package's:

* :class:`ParameterError`: a node parameter or parameter file out of range or unreadable;
* :class:`ArmModelError`, :class:`UrdfNotFoundError`: an arm model that cannot be built;
* :class:`SplineError`: knots that do not make a reference;
* :class:`GripperEventError`: grips and releases that do not make a schedule;
* :class:`RecordedMessageError`: a recorded message that is not what its topic carries;
* :class:`TakeSetupError`, :class:`TakeError`: the publisher-GID take unavailable or failed;
* :class:`~ptc_msgs_util.joint_map.JointMapError`: names that do not map onto the arm;
* :class:`~ptc_msgs_util.cdr.CdrError`: bytes that are not the CDR message they claim;
* :class:`~ptc_msgs_util.gripper.GripperCommandError`: a gripper command refused;
* :class:`~ptc_msgs_util.bag.source.BagReadError`: a bag that cannot be read as a run.
"""

from __future__ import annotations


class PtcError(Exception):
    """Root of every error the suite raises on purpose.

    ``ptc`` answers one that reaches its ``main`` with ``ptc <command>: error: <message>`` on
    one line of stderr and exit status 2 (bad input), not a traceback.
    """


class MsgsUtilError(PtcError):
    """Base of ``ptc_msgs_util``'s errors."""


class ParameterError(MsgsUtilError, ValueError):
    """A node parameter or a parameter file that the node cannot start with."""


class ArmModelError(MsgsUtilError, ValueError):
    """A URDF, mismatch or payload the arm's model cannot be built from; a frame not in it."""


class UrdfNotFoundError(MsgsUtilError, FileNotFoundError):
    """No Baxter URDF where one was looked for (example-robot-data, or the path given)."""


class SplineError(MsgsUtilError, ValueError):
    """Knots that do not make a reference (too few, shapes, not finite, times not rising)."""


class GripperEventError(MsgsUtilError, ValueError):
    """A grip or release that is not one, or one out of order; the message names the event."""


class RecordedMessageError(MsgsUtilError, ValueError):
    """A recorded message (run info, recording sources) not what its topic carries; skipped."""


class TakeSetupError(MsgsUtilError, OSError):
    """The take with the publisher's GID cannot be set up (librcl's buffer not allocated)."""


class TakeError(MsgsUtilError, RuntimeError):
    """rcl failed a take for another reason than an empty queue."""
