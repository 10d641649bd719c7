"""Whether a run failed: it left the joint range, diverged or saturated; and a short run.

One rule, :func:`run_problems`, for ``ptc simulate`` (a note in its table, exit 1 unless
``--allow-divergence``), ``ptc demo`` (the same) and ``ptc sweep`` (each row's ``problems``;
a sweep does not fail for one run).  A run fails when

* the arm left its joint range: a step of the plant ended on a joint stop
  (``plant_limit_hits`` above :data:`ALLOWED_PLANT_LIMIT_HITS`; the reference itself is
  checked to stay inside the range, so only the tracking error can take the arm there);
* it diverged: the largest joint error from zeta T on is larger than the largest initial
  joint error *and* than :data:`DIVERGENCE_BOUND_DEG` (past zeta T the law's gain no longer
  grows and the error should have shrunk, not grown);
* it saturated: some joint's commanded torque was at its limit in more than
  :data:`SATURATION_SHARE_BOUND` of the commands.

Measured (``ptc simulate``, 17 s; ``sweep_paper.yaml``'s 120 runs of 8 s): every run that
stays bounded leaves at most 28.2 deg after zeta T (the fixed-gain baseline with links 20 %
lighter, or with an unknown 1 kg payload) and never saturates; every run that diverges
(the baseline with links 20 % heavier, the unclipped law past T, an unknown 0.5 kg on a
posture that needs 99 % of right_s1's torque) reaches 160-185 deg, hits the stops and
saturates 4.9-57 % of its commands.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence

import numpy as np

from ptc_msgs_util.metrics import TrackingSummary
from ptc_msgs_util.run_data import RunData

#: Steps on a joint stop a run may have (none: the reference stays inside the range).
ALLOWED_PLANT_LIMIT_HITS = 0
#: Max |e| after zeta T above the initial error and above this is divergence, deg.  Well
#: above the 28.2 deg of the worst bounded run measured (module docstring) and well below
#: the 160 deg of the least diverged; an error this large after zeta T fails any task.
DIVERGENCE_BOUND_DEG = 45.0
#: A joint's share of commands at its torque limit above this is saturation.  The law's
#: guarantees assume the torque it asks for is applied; no bounded run measured saturated
#: at all, every diverged one 4.9 % (the unclipped law, also diverged) to 57 %.
SATURATION_SHARE_BOUND = 0.05
#: The flag that accepts a failed run (exit 0; the note stays).
ALLOW_FLAG = "--allow-divergence"


def initial_error_deg(run: RunData) -> float | None:
    """The largest joint's |e| at the run's first sample, deg (None: not known)."""
    if not run.num_samples:
        return None
    first = np.abs(run.error[0])
    return float(np.degrees(np.nanmax(first))) if np.isfinite(first).any() else None


def run_problems(joints: Sequence[str], max_error_after_zeta_t_deg: Sequence[float | None],
                 saturated_fraction: Sequence[float], initial_error: float | None,
                 plant_limit_hits: int | None) -> list[str]:
    """Why the run failed (see the module's docstring); empty when it did not.

    Args:
        joints: the joints' names.
        max_error_after_zeta_t_deg: per joint, max |e| from zeta T on (None: no sample).
        saturated_fraction: per joint, the share of commands at the torque limit.
        initial_error: the largest joint's |e(0)|, deg (None: unknown; the bound alone).
        plant_limit_hits: steps that ended on a joint stop (None: not reported).
    """
    problems = []
    if plant_limit_hits is not None and plant_limit_hits > ALLOWED_PLANT_LIMIT_HITS:
        problems.append(f"the arm left its joint range: {plant_limit_hits} step(s) ended on a "
                        "joint stop (plant_limit_hits)")
    errors = [math.nan if e is None else float(e) for e in max_error_after_zeta_t_deg]
    if any(math.isfinite(e) for e in errors):
        worst = int(np.nanargmax(errors))
        bound = max(DIVERGENCE_BOUND_DEG, initial_error or 0.0)
        if errors[worst] > bound:
            initial = "unknown" if initial_error is None else f"{initial_error:.1f} deg"
            problems.append(f"diverged: max |e| after zeta T is {errors[worst]:.1f} deg on "
                            f"{joints[worst]}, above the initial error ({initial}) and the "
                            f"{DIVERGENCE_BOUND_DEG:g} deg bound")
    shares = [math.nan if s is None else float(s) for s in saturated_fraction]
    if any(math.isfinite(s) for s in shares):
        worst = int(np.nanargmax(shares))
        if shares[worst] > SATURATION_SHARE_BOUND:
            problems.append(f"saturated: {joints[worst]}'s torque was at its limit in "
                            f"{100 * shares[worst]:.1f} % of the commands (bound "
                            f"{100 * SATURATION_SHARE_BOUND:g} %)")
    return problems


def tracking_problems(tracking: TrackingSummary, run: RunData,
                      plant_limit_hits: int | None) -> list[str]:
    """:func:`run_problems` of a summarised run."""
    return run_problems(tracking.joints, tracking.max_abs_error_after_zeta_t_deg,
                        tracking.saturated_fraction, initial_error_deg(run), plant_limit_hits)


def add_allow_argument(group) -> None:
    """``--allow-divergence`` on a parser or an argument group."""
    group.add_argument(ALLOW_FLAG, action="store_true",
                       help="exit 0 although the run left the joint range, diverged or "
                            "saturated (the note is printed all the same; default: exit 1)")


def failed_exit_code(problems: list[str], allow: bool, command: str) -> int:
    """1 for a failed run (saying so on stderr), unless ``allow``; 0 otherwise."""
    if not problems or allow:
        return 0
    print(f"ptc {command}: error: the run failed (see the note{'s' if len(problems) > 1 else ''}"
          f" above); {ALLOW_FLAG} accepts it", file=sys.stderr)
    return 1


def short_run_warning(run_end_s: float, task_end_s: float, terminal_time_s: float,
                      clip_time_s: float) -> str | None:
    """The warning for a run that ends before T (None: it does not).

    Its after-T figures have no sample (``n/a`` in the table, None in ``--json``, NaN in a
    sweep's row); before zeta T also the after-zeta-T ones.
    """
    if run_end_s >= terminal_time_s:
        return None
    length = f"{run_end_s:g} s long" + ("" if math.isclose(run_end_s, task_end_s) else
                                         f" (the task is {task_end_s:g} s)")
    columns = "after-T and after-zeta-T columns" if run_end_s < clip_time_s else \
        "after-T columns"
    return (f"the run is {length}, shorter than T = {terminal_time_s:g} s: its {columns} "
            f"will be empty (n/a)")
