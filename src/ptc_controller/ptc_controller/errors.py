"""``ptc_controller``'s errors, under :class:`ptc_msgs_util.errors.PtcError`."""

from __future__ import annotations

from ptc_msgs_util.errors import PtcError


class ControllerError(PtcError):
    """Base of ``ptc_controller``'s errors."""


class LawParameterError(ControllerError, ValueError):
    """Parameters the prescribed-time law is not defined for (Sec. 3, eq. 46)."""


class PrescribedTimeExpired(ControllerError, RuntimeError):
    """The unclipped law (eq. 9) was asked for a torque at or after the terminal time T."""


class TaskTimeError(ControllerError, ValueError):
    """A task time mu1 (eq. 9) is not defined at: before the start (t < 0) or not finite."""


class GainCheckError(ControllerError, ValueError):
    """A sample count or lambda_M the gain conditions (23)-(24) cannot be checked with."""


class SampledDataError(ControllerError, ValueError):
    """A control period or delay the sampled-data analysis (``ptc check-rate``) refuses."""
