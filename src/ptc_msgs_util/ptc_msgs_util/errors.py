"""The suite's error bases: one root, one base per package (this one for ``ptc_msgs_util``).

``except PtcError`` catches every error the suite raises on purpose; each package's errors
derive from that package's base (``ptc_controller.errors.ControllerError``,
``ptc_baxter_sim.errors.SimulatedRobotError``, ``ptc_trajectory.errors.TrajectoryError``,
``ptc_bringup.errors.BringupError``), and errors of bad input are also ``ValueError``, so
code that catches ``ValueError`` keeps working.  This package's:

* :class:`ParameterError`: a node parameter or parameter file out of range or unreadable;
* :class:`~ptc_msgs_util.joint_map.JointMapError`: names that do not map onto the arm;
* :class:`~ptc_msgs_util.cdr.CdrError`: bytes that are not the CDR message they claim;
* :class:`~ptc_msgs_util.gripper.GripperCommandError`: a gripper command refused;
* :class:`~ptc_msgs_util.bag.source.BagReadError`: a bag that cannot be read as a run.
"""

from __future__ import annotations


class PtcError(Exception):
    """Root of every error the suite raises on purpose."""


class MsgsUtilError(PtcError):
    """Base of ``ptc_msgs_util``'s errors."""


class ParameterError(MsgsUtilError, ValueError):
    """A node parameter or a parameter file that the node cannot start with."""
