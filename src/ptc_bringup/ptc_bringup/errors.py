"""``ptc_bringup``'s errors, under :class:`ptc_msgs_util.errors.PtcError`."""

from __future__ import annotations

from ptc_msgs_util.errors import PtcError


class BringupError(PtcError):
    """Base of ``ptc_bringup``'s errors."""


class SpecError(BringupError, ValueError):
    """A sweep spec that does not describe runs; the message names the field."""


class ScenarioError(BringupError, ValueError):
    """A scenario the offline loop cannot run (step, delay, length, offset, payload)."""


class BatchError(BringupError, ValueError):
    """Runs that cannot share one batched loop, or a batch size below one."""


class NoFinishedRunsError(BringupError, FileNotFoundError):
    """A sweep's output directory with no finished run to make the table of."""


class ExecutableNotFoundError(BringupError, FileNotFoundError):
    """A node's executable that neither the workspace, the venv nor ``PATH`` has."""


class LaunchArgumentError(BringupError, ValueError):
    """A launch argument that means nothing, or a bag directory that exists (the launch file)."""


class PaperCheckError(BringupError, ValueError):
    """A check of ``ptc paper`` asked for what the run or the model does not have."""
