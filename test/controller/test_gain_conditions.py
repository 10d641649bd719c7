"""Theorem 1's gain conditions (issue 10, part 2): ``ptc check-gains``.

A case worked by hand (the paper's T = 6, alpha = 2, exact model), the bound's minimality
against a brute-force search over k and rho, lambda_M of (25) where it is known exactly
(exact model: 1; every link twice as heavy: 1/2), and the command line.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ptc_bringup.cli import main
from ptc_controller.gain_conditions import check_gains, estimate_lambda_m, lambda_m_at
from ptc_controller.law import PrescribedTimeParams
from ptc_msgs_util.arm_model import ModelMismatch


def _holds(k: float, theta: float, rho: float, alpha: float, terminal: float,
           lambda_m: float) -> bool:
    """(23) and (24) as printed in the paper, for one choice of k, theta, rho."""
    eq23 = rho * k * alpha ** 2 > 1.0 / (4.0 * lambda_m ** 2)
    eq24 = theta >= (alpha + 4.0 / terminal) / lambda_m + rho * (
        alpha ** 2 + alpha * 4.0 / terminal + 2.0 / terminal ** 2) ** 2
    return eq23 and eq24


def test_the_paper_case_by_hand():
    # T = 6, alpha = 2, lambda_M = 1: A = 2 + 4/6 = 8/3, b = 4 + 8/6 + 2/36 = 97/18,
    # c = 1/16; k* = b/4 = 97/72, S_min = A + b/2 = 8/3 + 97/36 = 193/36 = 5.3611...
    result = check_gains(PrescribedTimeParams(k_plus_theta=5.0), lambda_m=1.0)
    assert result.min_k_plus_theta == pytest.approx(193 / 36, rel=1e-12)
    assert result.k == pytest.approx(97 / 72, rel=1e-12)
    assert result.rho == pytest.approx((1 / 16) / (97 / 72), rel=1e-12)
    assert not result.conditions_hold  # the paper's k + theta = 5 is below the bound
    assert result.margin_24 == pytest.approx(5.0 - 193 / 36, rel=1e-9)
    assert result.rho_range is None


def test_above_the_bound_the_reported_choice_satisfies_both_conditions():
    params = PrescribedTimeParams(k_plus_theta=6.0)
    result = check_gains(params, lambda_m=1.0)
    assert result.conditions_hold and result.margin_23 > 0 and result.margin_24 >= 0
    low, high = result.rho_range
    assert low < high
    for rho in np.linspace(low, high, 7)[1:]:
        assert _holds(result.k, result.theta, rho, 2.0, 6.0, 1.0)
    assert result.k + result.theta == pytest.approx(6.0)


@pytest.mark.parametrize(("alpha", "terminal", "lambda_m"), [(2.0, 6.0, 1.0), (1.0, 3.0, 0.7),
                                                             (5.0, 10.0, 0.4)])
def test_the_bound_is_the_smallest_sum_any_split_and_rho_can_reach(alpha, terminal, lambda_m):
    bound = check_gains(PrescribedTimeParams(terminal_time_s=terminal, alpha=alpha,
                                             k_plus_theta=1.0), lambda_m).min_k_plus_theta
    ks = np.geomspace(1e-3, 1e3, 600)

    def reachable(total: float) -> bool:
        for k in ks:
            rho = 1.0 / (4.0 * lambda_m ** 2 * alpha ** 2 * k) * (1 + 1e-9)  # just over (23)
            if _holds(k, total - k, rho, alpha, terminal, lambda_m):
                return True
        return False

    assert not reachable(bound * 0.995)
    assert reachable(bound * 1.005)


def test_lambda_m_is_one_for_an_exact_model_and_a_half_for_twice_the_mass(model):
    rng = np.random.default_rng(5)
    heavy = model.with_mismatch(ModelMismatch(mass_scale=2.0))
    for q in rng.uniform(model.position_lower, model.position_upper, (20, 7)):
        assert lambda_m_at(model, model, q) == pytest.approx(1.0, abs=1e-9)
        assert lambda_m_at(heavy, model, q) == pytest.approx(0.5, abs=1e-9)


def test_sampling_more_can_only_lower_the_estimate(model):
    plant = model.with_mismatch(ModelMismatch(rotor_inertia_kg_m2=0.05))
    few = estimate_lambda_m(plant, model, samples=50, seed=3)
    many = estimate_lambda_m(plant, model, samples=500, seed=3)  # the same first 50, and more
    assert many.lambda_m <= few.lambda_m < 1.0
    assert lambda_m_at(plant, model, np.array(many.q_at_min)) == pytest.approx(many.lambda_m)


def test_check_gains_command_writes_the_documented_keys(tmp_path, capsys):
    out = tmp_path / "gains.json"
    assert main(["check-gains", "--k-theta", "12", "--mass-scale", "2", "--samples", "50",
                 "--json", str(out)]) == 0
    document = json.loads(out.read_text())
    assert document["lambda_M"] == pytest.approx(0.5, abs=1e-9)
    assert document["conditions_hold"] is True
    assert document["min_k_plus_theta"] == pytest.approx(2 * 193 / 36, rel=1e-9)
    assert math.isfinite(document["rho"]) and document["rho"] > 0
    printed = capsys.readouterr().out
    assert "sampled" in printed and "sufficient, not necessary" in printed
    assert main(["check-gains", "--alpha", "0"]) == 2
    assert "error" in capsys.readouterr().err


def test_a_mismatch_beyond_the_proof_has_no_bound(tmp_path, capsys):
    # With 1 kg at the gripper unknown to the estimate, sym(M^-1 M_hat) is indefinite at some
    # configurations: (28) fails, and no gains satisfy the theorem's conditions.
    assert not check_gains(PrescribedTimeParams(k_plus_theta=100.0), -0.2).conditions_hold
    out = tmp_path / "gains.json"
    assert main(["check-gains", "--payload-kg", "1.0", "--samples", "400", "--json",
                 str(out)]) == 0
    document = json.loads(out.read_text())
    assert document["lambda_M"] < 0 and document["conditions_hold"] is False
    assert document["min_k_plus_theta"] is None
    assert "not positive definite" in capsys.readouterr().out
