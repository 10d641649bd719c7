"""The paper's claims in its own words: each row's quote, where it is, and how it is read.

:data:`CLAIMS` (id -> :class:`Claim`): the quote, its section or figure, the predicate
"reproduced" needs, and the weaker form of the same statement a caveat needs.  The
thresholds the predicates name are here too; the rules that judge them are
:mod:`ptc_bringup.paper.claims`.
"""

from __future__ import annotations

from dataclasses import dataclass

#: The paper's Sec. 6: its T, and the time from which it reports "< 0.2 deg".
PAPER_TERMINAL_TIME_S = 6.0
PAPER_RESIDUAL_FROM_S = 2.5
#: The paper's "acceptably small value of less than 0.2 deg" (Sec. 6): its "small".
PAPER_RESIDUAL_DEG = 0.2
#: The second disturbance case's bias, Nm (the paper's Fig. 7).
PAPER_BIAS_NM = 0.05

#: The weaker form of "converge to a small neighbourhood of zero": each joint's |e_i(T)| at
#: most this share of its own |e_i(0)| (a neighbourhood, not the paper's small one).
NEIGHBOURHOOD_RATIO = 0.05
#: "Nearly identical behaviour" (Fig. 7): the biased run's figures within this factor of the
#: zero-mean run's.
SAME_FACTOR = 1.5
#: "Significantly lower than the maximum torque": a peak at most this share of the limit.
SIGNIFICANTLY_LOWER_SHARE = 0.5
#: "Smooth ... no chattering": the largest tick-to-tick step at most this share of the limit.
SMOOTH_STEP_SHARE = 0.01
#: A zeta "sufficiently close to 1" (Sec. 5) needs a stable zeta at least this large.
ZETA_NEAR_ONE = 0.99
#: An unknown payload carried well (the suite's rule): the error while carrying at most this
#: many times the run's residual after zeta T without it.
PAYLOAD_RESIDUAL_FACTOR = 2.0
#: The Monte Carlo's weaker form: the error at T "independent of the initial conditions":
#: its correlation with the offset's size below this.
INDEPENDENT_R = 0.5
#: The paper's "as low as 2.78" (Sec. 6): mu1_bar^2 at its two decimals.
PAPER_MU_BAR_SQUARED = 2.78
#: "closely match" D's amplitude (Sec. 6, Fig. 6): within this share of it.
CLOSELY_MATCH_SHARE = 0.25
#: Table 1 against the URDF: agreement within these, mm and deg.
DH_AGREES_MM = 1.0
DH_AGREES_DEG = 0.1
#: ROS lock-step against the offline loop, deg (measured < 0.001; the suite's tolerance).
LOCKSTEP_AGREES_DEG = 0.01
LOCKSTEP_CLOSE_DEG = 0.1


@dataclass(frozen=True)
class Claim:
    """A claim as the paper words it, and how it is read.

    Attributes:
        quote: the paper's words.
        where: its section / figure.
        predicate: the measurable statement "reproduced" needs.
        weaker: the weaker form of the same statement a caveat needs ("": none).
    """

    quote: str
    where: str
    predicate: str
    weaker: str = ""


#: Every row's claim (id -> :class:`Claim`).  The suite's own findings quote what of the
#: paper they test.
CLAIMS = {
    "convergence_by_T": Claim(
        "convergence of the tracking errors to a small neighborhood of zero by the prescribed "
        "terminal time", "Sec. 1 and Sec. 6; 'small' is Sec. 6's 'less than 0.2 deg'",
        f"every joint's |e_i(T)| < {PAPER_RESIDUAL_DEG:g} deg in both disturbance cases",
        f"every joint's |e_i(T)| <= {100 * NEIGHBOURHOOD_RATIO:g} % of its |e_i(0)| (a "
        "neighbourhood of zero, not the paper's small one)"),
    "disturbances_rejected": Claim(
        "both the simulated and experimental tracking errors display nearly identical "
        "behavior ..., demonstrating that the convergence of the proposed method is not "
        "negatively effected by a disturbance torque with a nonzero mean", "Sec. 6, Fig. 7",
        f"with the bias, the largest |e_i(T)| and the largest residual after zeta T each "
        f"within {SAME_FACTOR:g}x the zero-mean run's",
        f"convergence not negatively affected, behaviour not identical: |e_i(T)| within "
        f"{SAME_FACTOR:g}x, the residual after zeta T not"),
    "torques_bounded_smooth": Claim(
        "these torques are significantly lower than the maximum torque output of Baxter's "
        "joints, which are 50 Nm for joints 1-4, and 15 Nm for joints 5-7 ... the simulated "
        "torques remain smooth throughout the procedure and do not display chattering",
        "Sec. 6, Fig. 6",
        f"every joint's peak |tau| <= {100 * SIGNIFICANTLY_LOWER_SHARE:g} % of its limit, "
        f"never saturated, every tick-to-tick step <= {100 * SMOOTH_STEP_SHARE:g} % of the "
        "limit",
        f"bounded and smooth but not significantly lower: never saturated, steps <= "
        f"{100 * SMOOTH_STEP_SHARE:g} %, a peak above {100 * SIGNIFICANTLY_LOWER_SHARE:g} %"),
    "residual_below_0.2deg": Claim(
        "From 2.5 s onward, the residual tracking errors, mostly resulting from the "
        "sinusoidal torque disturbance, are attenuated to an acceptably small value of less "
        "than 0.2 deg", "Sec. 6, Fig. 5",
        f"every joint's max |e_i| from 2.5 s on (T-scaled) < {PAPER_RESIDUAL_DEG:g} deg",
        f"the same bound reached later: every joint < {PAPER_RESIDUAL_DEG:g} deg from T on"),
    "theorem1_gains": Claim(
        "if the gains satisfy (23)-(24), then the closed-loop system (7) with (21) is "
        "FT-ISS+C and the joint torques remain bounded over [0, T]; the experiment uses "
        "T = 6, k + theta = 5, eta = 0.005, alpha = 2", "Theorem 1, Sec. 6",
        "the experiment's gains satisfy (23)-(24) for the plant's lambda_M"),
    "model_error_robustness": Claim(
        "This formulation yields convergence of the tracking errors to the origin within "
        "the prescribed terminal time, even in the presence of model uncertainties",
        "Sec. 1; Assumption 1, Theorem 1 (FT-ISS)",
        f"with the plant's links scaled, every joint's |e_i(T)| < {PAPER_RESIDUAL_DEG:g} deg, "
        "never saturated",
        f"input-to-state: every |e_i(T)| <= {100 * NEIGHBOURHOOD_RATIO:g} % of |e_i(0)|, never "
        "saturated (a neighbourhood that grows with the mismatch)"),
    "mu1_bar_squared_2.78": Claim(
        "Note that mu1_bar^2, which is employed in lieu of mu1^2 in (42), which would without "
        "clipping go to infinity, is as low as 2.78", "Sec. 6; eqs. (13), (45), (46)",
        f"the run's largest mu1^2 is {PAPER_MU_BAR_SQUARED:g} at two decimals and equals "
        "(1 / (1 - zeta))^2 of (45)"),
    "joint7_torque_oscillation": Claim(
        "oscillation can be observed throughout the procedure, which is most noticeable in "
        "joint 7. Both the peak-to-peak difference in this observed oscillation, as well as "
        "its frequency closely match that of the applied torque disturbance D(t) = 0.1 "
        "sin(5t)", "Sec. 6, Fig. 6",
        f"after zeta T, joint 7's torque at D's frequency has D's amplitude within "
        f"{100 * CLOSELY_MATCH_SHARE:g} %, and more than at the neighbouring frequencies",
        "the frequency matches (the largest component is at D's), the amplitude does not"),
    "table1_matches_urdf": Claim(
        "(the suite's) Denavit-Hartenberg parameters are shown in Table 1 provided by the "
        "manufacturer: the plant's URDF has the same kinematics", "Sec. 2, Table 1",
        f"every a, d within {DH_AGREES_MM:g} mm and every alpha, theta offset within "
        f"{DH_AGREES_DEG:g} deg",
        "all but the tool offset d7 (where the hand's frame is put)"),
    "sampled_data_zeta": Claim(
        "Employing a zeta that is sufficiently close to 1 can ensure that this neighborhood "
        "is negligible", "Sec. 5 (gain clipping, 'a finite controller frequency')",
        f"zeta = 0.4 and a zeta >= {ZETA_NEAR_ONE:g} are stable at every control rate tried",
        "the zeta used is stable at every rate, no zeta near 1 is"),
    "unknown_payload": Claim(
        "(not tested in the paper) Assumption 1's bounded model error covers a payload the "
        "estimate lacks", "Assumption 1",
        f"the error while carrying <= {PAYLOAD_RESIDUAL_FACTOR:g}x the run's residual after "
        "zeta T without it, never saturated",
        f"bounded within the convergence neighbourhood: <= {100 * NEIGHBOURHOOD_RATIO:g} % of "
        "the initial offset, never saturated"),
    "monte_carlo_T": Claim(
        "the settling time is independent of the initial conditions and of the reference "
        "signal", "Abstract",
        f"every run, whatever its T, offset (size and direction) and disturbance phase, "
        f"has every |e_i(T)| < {PAPER_RESIDUAL_DEG:g} deg",
        f"independent of the start, not small: the largest |e_i(T)| does not grow with the "
        f"offset (|r| < {INDEPENDENT_R:g}) and stays within {100 * NEIGHBOURHOOD_RATIO:g} % "
        "of the largest offset"),
    "ros_lockstep_matches_offline": Claim(
        "(the suite's) the ROS 2 loop in lock-step gives the offline loop's numbers",
        "the paper's results come from a simulation and the robot",
        f"largest per-joint difference <= {LOCKSTEP_AGREES_DEG:g} deg",
        f"within {LOCKSTEP_CLOSE_DEG:g} deg"),
}
