"""The rules of the paper's own figures and tables: 2.78, joint 7's torque, Table 1.

As :mod:`ptc_bringup.paper.claims`: numbers in, a :class:`~.claims.Verdict` out, its
sentence computed; the figures come from :mod:`ptc_bringup.paper.checks`.
"""

from __future__ import annotations

import math

from ptc_bringup.paper.claim_words import (
    CLOSELY_MATCH_SHARE,
    DH_AGREES_DEG,
    DH_AGREES_MM,
    PAPER_MU_BAR_SQUARED,
)
from ptc_bringup.paper.claims import (
    CAVEAT,
    NOT_REPRODUCED,
    REPRODUCED,
    Verdict,
    _pct,
    _unmeasured,
)


def mu1_value(peak_mu: float, analytic_mu: float, paper_value: float = PAPER_MU_BAR_SQUARED
              ) -> Verdict:
    """The paper's "mu1_bar^2 ... as low as 2.78": the run's largest mu1^2 and (45)'s."""
    if missing := _unmeasured(peak_mu1_squared=peak_mu, analytic=analytic_mu):
        return missing
    figures = (f"the run's largest mu1^2 is {peak_mu:.4f}, (1 / (1 - zeta))^2 is "
               f"{analytic_mu:.4f}, the paper's {paper_value:g}")
    if round(peak_mu, 2) == round(paper_value, 2) and math.isclose(peak_mu, analytic_mu,
                                                                   rel_tol=1e-6):
        return Verdict(REPRODUCED, f"{figures} (rule: equal at two decimals)")
    return Verdict(NOT_REPRODUCED, f"{figures}: they differ")


def joint7_oscillation(amplitude_nm: float, disturbance_nm: float,
                       neighbour_amplitudes_nm: tuple[float, ...], joint: str,
                       closely: float = CLOSELY_MATCH_SHARE) -> Verdict:
    """Joint 7's torque oscillates like D: its amplitude at D's frequency, and the neighbours'."""
    if missing := _unmeasured(amplitude=amplitude_nm, disturbance=disturbance_nm,
                              neighbours=list(neighbour_amplitudes_nm)):
        return missing
    share = amplitude_nm / disturbance_nm if disturbance_nm > 0 else math.inf
    largest_other = max(neighbour_amplitudes_nm)
    figures = (f"{joint}'s torque after zeta T: {amplitude_nm:.3f} Nm at D's frequency "
               f"({_pct(share)} of D's {disturbance_nm:g} Nm; peak to peak "
               f"{2 * amplitude_nm:.3f} Nm), at most {largest_other:.3f} Nm at the "
               "neighbouring frequencies")
    dominant = amplitude_nm > largest_other
    if dominant and abs(share - 1.0) <= closely:
        return Verdict(REPRODUCED, f"{figures} (rule: within {_pct(closely)} of D's)")
    if dominant:
        return Verdict(CAVEAT, f"{figures}: the frequency is D's, the amplitude is not "
                               f"within {_pct(closely)} of it")
    return Verdict(NOT_REPRODUCED, f"{figures}: no oscillation at D's frequency stands out")


def table1(length_diffs_mm: dict[str, float], angle_diffs_deg: dict[str, float],
           tool: str = "d7", mm: float = DH_AGREES_MM, deg: float = DH_AGREES_DEG
           ) -> Verdict:
    """Table 1 against the URDF: per parameter (``a1``, ``d7``, ``alpha3``, ...) |difference|."""
    if missing := _unmeasured(lengths=length_diffs_mm, angles=angle_diffs_deg):
        return missing
    off = {**{n: v for n, v in length_diffs_mm.items() if abs(v) > mm},
           **{n: v for n, v in angle_diffs_deg.items() if abs(v) > deg}}
    worst_length = max(length_diffs_mm, key=lambda n: abs(length_diffs_mm[n]))
    figures = (f"largest length difference {length_diffs_mm[worst_length]:+.3f} mm "
               f"({worst_length}), largest angle difference "
               f"{max(abs(v) for v in angle_diffs_deg.values()):.3f} deg")
    if not off:
        return Verdict(REPRODUCED, f"{figures} (rule: <= {mm:g} mm, {deg:g} deg)")
    if set(off) == {tool}:
        rest = max((abs(v) for n, v in length_diffs_mm.items() if n != tool), default=0.0)
        return Verdict(CAVEAT, f"{figures}: only the tool offset {tool} differs (the hand's "
                               f"frame); every other length within {rest:.2f} mm")
    return Verdict(NOT_REPRODUCED, f"{figures}: " + ", ".join(
        f"{n} {v:+.3f}" for n, v in sorted(off.items())))
