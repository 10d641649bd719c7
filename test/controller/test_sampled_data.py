"""How far zeta can go at a control rate (issue 10, part 3): ``ptc check-rate``.

The mode's spectral radius against the closed-form characteristic polynomial; the predicted
limit against offline runs at two rates (100 Hz and 800 Hz, one tick of delay: just below it
the run converges, just above it the torques chatter at their limits); the command line; and
pt_controller's start-up warning.
"""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from ros_harness import ros_args

from ptc_bringup.cli import main
from ptc_bringup.offline_loop import Scenario, run_offline
from ptc_controller.law import PrescribedTimeParams
from ptc_controller.sampled_data import clipped_gains, spectral_radius, zeta_limit
from ptc_msgs_util.metrics import law_times, summarize

PAPER = PrescribedTimeParams()


@pytest.mark.parametrize(("kp", "kd", "h"), [(50.0, 10.0, 0.01), (400.0, 60.0, 0.01),
                                             (2000.0, 300.0, 0.001)])
def test_without_delay_the_radius_is_that_of_the_characteristic_polynomial(kp, kd, h):
    # z^2 + (h^2 kp / 2 + h kd - 2) z + (1 - h kd + h^2 kp / 2) = 0 for the ZOH PD
    roots = np.roots([1.0, h * h * kp / 2 + h * kd - 2.0, 1.0 - h * kd + h * h * kp / 2])
    assert spectral_radius(kp, kd, h, 0) == pytest.approx(np.abs(roots).max(), rel=1e-9)


def test_the_gains_past_zeta_t():
    kp, kd = clipped_gains(PAPER, 0.4)
    mu1 = 1 / 0.6
    assert kd == pytest.approx(5.005 * mu1 ** 2)
    assert kp == pytest.approx(kd * (2.0 + 2.0 * mu1 / 6.0))


def test_the_limit_rises_with_the_rate_and_falls_with_the_delay():
    limits = [zeta_limit(PAPER, h, 1) for h in (0.01, 0.005, 0.00125, 0.001)]
    assert limits == sorted(limits)
    assert zeta_limit(PAPER, 0.01, 0) > zeta_limit(PAPER, 0.01, 1) > zeta_limit(PAPER, 0.01, 2)
    assert zeta_limit(PAPER, 0.01, 1, scales=(1.25,)) < zeta_limit(PAPER, 0.01, 1)
    with pytest.raises(ValueError, match="period"):
        zeta_limit(PAPER, 0.0)


def _run(zeta: float, period_s: float) -> tuple[float, float]:
    """Max |e| after T (deg) and the largest saturated fraction of an offline run."""
    scenario = Scenario(law=PrescribedTimeParams(zeta=zeta), dt_s=period_s, delay_ticks=1,
                        duration_s=12.0)
    run = run_offline(scenario).run
    summary = summarize(run, *law_times(run))
    return max(summary.max_abs_error_after_t_deg), max(summary.saturated_fraction)


@pytest.mark.parametrize("period_s", [0.01, 0.00125])
def test_the_predicted_limit_matches_where_simulation_diverges(period_s):
    limit = zeta_limit(PAPER, period_s, 1)
    margin = 0.01 * limit  # "within a few %": 1 % either side
    error_below, saturated_below = _run(limit - margin, period_s)
    error_above, saturated_above = _run(limit + margin, period_s)
    assert saturated_below == 0.0 and error_below < 1.0, (limit, error_below, saturated_below)
    assert saturated_above > 0.05, (limit, error_above, saturated_above)


def test_check_rate_command(tmp_path, capsys):
    out = tmp_path / "rate.json"
    assert main(["check-rate", "--period", "0.01", "--period", "0.00125", "--json",
                 str(out)]) == 0
    limits = {entry["rate_hz"]: entry["zeta_limit"]
              for entry in json.loads(out.read_text())["limits"]}
    assert limits[100.0] == pytest.approx(zeta_limit(PAPER, 0.01, 1))
    assert limits[800.0] == pytest.approx(zeta_limit(PAPER, 0.00125, 1))
    assert "100.0 Hz" in capsys.readouterr().out
    assert main(["check-rate", "--period", "-1"]) == 2


@pytest.mark.ros
def test_pt_controller_warns_when_zeta_is_past_the_limit_for_its_rate(ros):
    ros.nodes.start("pt_controller", "pt_controller", *ros_args(zeta=0.9, state_period_s=0.01))
    deadline = time.monotonic() + 30.0
    while "sampled-data limit" not in ros.nodes.log("pt_controller"):
        assert time.monotonic() < deadline, ros.nodes.log("pt_controller")
        time.sleep(0.2)
    assert "0.7742" in ros.nodes.log("pt_controller")
