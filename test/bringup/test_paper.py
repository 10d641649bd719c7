"""``ptc paper``: verdicts follow the numbers, ``--quick`` runs in a minute, the report renders.

The verdict rules (``ptc_bringup.paper.claims``) are fed measured numbers (the paper's
scenario, ``ptc simulate``, docs/law.md) and a doctored threshold: the verdict must flip.
``ptc paper --quick`` runs once for the module (its lock-step ROS run on the harness's
isolated domain), and the report opens in Debian's headless chromium: a screenshot with
something on it, and every <img> decoded (its naturalWidth written into the DOM).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ptc_bringup.paper import claims, figure_claims
from ptc_bringup.paper.claims import (
    CAVEAT,
    NOT_MEASURED,
    NOT_REPRODUCED,
    REPRODUCED,
    VERDICTS,
)
from ptc_bringup.paper.table import CLAIM_KEYS

PTC = str(Path(sys.executable).parent / "ptc")
#: The issue's budget for ``--quick`` on this 2-core machine.
QUICK_BUDGET_S = 60.0
#: Measured on the paper's scenario (quick 8 s runs of ``ptc paper --quick``, 2026-12-22).
JOINTS = ("right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2")
INITIAL = (20.0,) * 7
AT_T_ZERO_MEAN = (0.05, 0.04, 0.10, 0.08, 0.12, 0.30, 0.604)
AT_T_BIASED = (0.09, 0.06, 0.25, 0.20, 0.40, 0.90, 1.651)
RESIDUAL_ZERO_MEAN_DEG, RESIDUAL_BIASED_DEG = 2.32, 4.57
RATE_LIMITS = {100.0: 0.7742, 800.0: 0.9207, 1000.0: 0.9291}
NAN = float("nan")


def _errors(at, case="case", initial=INITIAL) -> claims.JointErrors:
    return claims.JointErrors(case, JOINTS, tuple(at), tuple(initial))


def _flips(verdict: claims.Verdict, doctored: claims.Verdict) -> None:
    assert verdict.verdict in VERDICTS and doctored.verdict in VERDICTS
    assert verdict.verdict != doctored.verdict, (verdict, doctored)


def test_every_row_quotes_the_paper_and_names_its_predicate():
    for id_, claim in claims.CLAIMS.items():
        assert claim.quote and claim.where and claim.predicate, id_


def test_convergence_is_the_papers_small_per_joint_then_a_named_neighbourhood():
    cases = [_errors(AT_T_ZERO_MEAN, "zero mean"), _errors(AT_T_BIASED, "biased")]
    judged = claims.convergence(cases)  # right_w2 1.651 deg = 8.3 % of its 20 deg
    assert judged.verdict == NOT_REPRODUCED and "right_w2" in judged.why and "biased" in judged.why
    assert claims.convergence(cases, neighbourhood=0.1).verdict == CAVEAT
    assert claims.convergence(cases, small_deg=2.0).verdict == REPRODUCED
    assert claims.convergence([_errors((0.1,) * 7)]).verdict == REPRODUCED
    assert claims.convergence([_errors((NAN,) * 7)]).verdict == NOT_MEASURED
    assert claims.convergence([]).verdict == NOT_MEASURED


def test_the_bias_is_judged_by_both_halves_of_its_claim():
    judged = claims.disturbance_rejection(0.604, 1.651, RESIDUAL_ZERO_MEAN_DEG,
                                          RESIDUAL_BIASED_DEG, 0.05, -2.17, "right_w2")
    assert judged.verdict == NOT_REPRODUCED and "2.73x" in judged.why
    assert "right_w2" in judged.why and "integral" in judged.why  # the cause the numbers show
    caveat = claims.disturbance_rejection(0.604, 0.7, RESIDUAL_ZERO_MEAN_DEG,
                                          RESIDUAL_BIASED_DEG, 0.05, -2.17, "right_w2")
    assert caveat.verdict == CAVEAT  # |e(T)| alike, the residual after zeta T not
    same = claims.disturbance_rejection(0.604, 0.7, 2.32, 2.5, 0.05, 0.1, "right_w2")
    assert same.verdict == REPRODUCED and "integral" not in same.why  # no offset: no cause
    _flips(judged, claims.disturbance_rejection(0.604, 1.651, 2.32, 4.57, 0.05, -2.17,
                                                "right_w2", same_factor=3.0))
    assert claims.disturbance_rejection(NAN, 1.651, 2.32, 4.57, 0, 0, "x").verdict == \
        NOT_MEASURED


def test_the_residual_claim_is_from_2_5_s_then_from_t():
    judged = claims.residual(2.317, "right_w2", 2.207, "right_w2", 0.254, 2.5)
    assert judged.verdict == NOT_REPRODUCED and "89.0 %" in judged.why
    assert claims.residual(2.317, "right_w2", 0.15, "right_w2", 0.254, 2.5).verdict == CAVEAT
    assert claims.residual(0.15, "right_w2", 0.1, "right_w2", 0.05, 2.5).verdict == REPRODUCED
    _flips(judged, claims.residual(2.317, "right_w2", 2.207, "right_w2", 0.254, 2.5,
                                   band_deg=3.0))
    assert claims.residual(NAN, "none", NAN, "none", 0.254, 2.5).verdict == NOT_MEASURED


def test_torques_must_be_significantly_lower_never_saturated_and_smooth():
    paper = claims.TorqueFigures(0.756, "right_s1", 0.0, "right_s0", 0.0008, "right_s0")
    judged = claims.torques(paper)
    assert judged.verdict == CAVEAT and "right_s1" in judged.why  # bounded, not "significantly"
    assert claims.torques(paper, lower=0.8).verdict == REPRODUCED
    _flips(judged, claims.torques(paper, smooth=0.0005))
    saturated = claims.TorqueFigures(1.0, "right_s1", 0.2, "right_s1", 0.0008, "right_s0")
    assert claims.torques(saturated).verdict == NOT_REPRODUCED
    assert claims.torques(claims.TorqueFigures(NAN, "none", NAN, "none", NAN, "none")
                          ).verdict == NOT_MEASURED


def test_theorem_gains_below_the_bound_are_not_reproduced_whatever_the_run():
    judged = claims.theorem_gains(False, 5.0, 5.361, 0.0133)
    assert judged.verdict == NOT_REPRODUCED and "sufficient, not necessary" in judged.why
    assert "sufficient" not in claims.theorem_gains(False, 5.0, 5.361, 0.3).why
    assert claims.theorem_gains(True, 6.0, 5.361, 0.0133).verdict == REPRODUCED
    assert claims.theorem_gains(None, 5.0, NAN, 0.0133).verdict == NOT_MEASURED


def test_sampled_zeta_follows_the_limits():
    judged = claims.sampled_zeta(0.4, RATE_LIMITS, 1000.0)
    assert judged.verdict == CAVEAT  # nothing above 0.93 is stable: not "close to 1"
    _flips(judged, claims.sampled_zeta(0.4, RATE_LIMITS, 1000.0, near_one=0.9))
    assert claims.sampled_zeta(0.8, RATE_LIMITS, 1000.0).verdict == NOT_REPRODUCED  # 100 Hz
    assert claims.sampled_zeta(0.95, RATE_LIMITS, 1000.0).verdict == NOT_REPRODUCED
    assert claims.sampled_zeta(0.4, {}, 1000.0).verdict == NOT_MEASURED


def test_model_error_is_the_convergence_claim_under_a_mismatch():
    exact = _errors(AT_T_ZERO_MEAN)
    mismatched = _errors((0.1, 3.625, 0.2, 0.2, 0.3, 0.5, 0.9))
    judged = claims.model_error(1.1, mismatched, exact, 0.0)
    assert judged.verdict == NOT_REPRODUCED and "right_s1" in judged.why
    assert claims.model_error(1.1, mismatched, exact, 0.0, neighbourhood=0.2).verdict == CAVEAT
    assert claims.model_error(1.1, _errors((0.1,) * 7), exact, 0.0).verdict == REPRODUCED
    assert claims.model_error(1.1, _errors((0.1,) * 7), exact, 0.01).verdict == NOT_REPRODUCED
    assert claims.model_error(1.1, _errors((NAN,) * 7), exact, 0.0).verdict == NOT_MEASURED


def test_payload_spread_and_lockstep_follow_their_thresholds():
    payload = claims.payload(1.0, 12.01, 2.32, 0.0, 20.0)
    assert payload.verdict == NOT_REPRODUCED and "5.2x" in payload.why
    assert claims.payload(1.0, 0.9, 0.2, 0.0, 20.0).verdict == CAVEAT  # <= 1 deg of 20
    assert claims.payload(1.0, 0.3, 0.2, 0.0, 20.0).verdict == REPRODUCED
    assert claims.payload(1.0, NAN, 0.2, 0.0, 20.0).verdict == NOT_MEASURED
    assert claims.lockstep(3e-5).verdict == REPRODUCED
    assert claims.lockstep(3e-5, agrees=1e-5).verdict == CAVEAT
    assert claims.lockstep(0.5).verdict == NOT_REPRODUCED
    assert claims.lockstep(NAN).verdict == NOT_MEASURED


def test_mu1_joint7_and_table1_rules_follow_their_figures():
    assert figure_claims.mu1_value(2.7778, 2.7778).verdict == REPRODUCED
    assert figure_claims.mu1_value(2.0408, 2.0408).verdict == NOT_REPRODUCED  # zeta = 0.3
    assert figure_claims.mu1_value(NAN, 2.7778).verdict == NOT_MEASURED
    judged = figure_claims.joint7_oscillation(0.062, 0.1, (0.002, 0.001), "right_w2")
    assert judged.verdict == CAVEAT and "62.4 %" not in judged.why and "62.0 %" in judged.why
    oscillation = figure_claims.joint7_oscillation
    assert oscillation(0.09, 0.1, (0.002,), "right_w2").verdict == REPRODUCED
    _flips(judged, oscillation(0.062, 0.1, (0.002,), "right_w2", closely=0.5))
    assert oscillation(0.01, 0.1, (0.05,), "right_w2").verdict == NOT_REPRODUCED
    assert figure_claims.joint7_oscillation(NAN, 0.1, (0.05,), "x").verdict == NOT_MEASURED
    lengths = {"a1": 0.0, "d3": 0.07, "d7": -7.275}
    angles = {"alpha1": 0.0, "theta_offset2": 0.0}
    assert figure_claims.table1(lengths, angles).verdict == CAVEAT
    assert figure_claims.table1({**lengths, "d7": 0.2}, angles).verdict == REPRODUCED
    assert figure_claims.table1({**lengths, "a3": 5.0}, angles).verdict == NOT_REPRODUCED
    assert figure_claims.table1(lengths, {**angles, "alpha4": 1.0}).verdict == NOT_REPRODUCED
    assert figure_claims.table1({}, angles).verdict == NOT_MEASURED


def test_a_baseline_comparison_says_what_the_law_buys_or_that_it_buys_nothing():
    from ptc_bringup.paper.baselines import LawFigures, comparison

    ours = LawFigures("clipped", 0.6, "right_w2", 2.5, 0.76, 0.0008, 0.0)
    worse = LawFigures("held gains (PD)", 1.2, "right_w2", 2.5, 0.9, 0.001, 0.0)
    said = comparison(ours, worse)
    assert "0.50x the error at T" in said and "the same residual" in said
    assert "buys a smaller error" in said
    same = LawFigures("computed torque", 0.6, "right_w2", 2.45, 0.7, 0.001, 0.01)
    said = comparison(ours, same)
    assert "buys nothing in error here" in said and "saturates 1.00 %" in said
    unmeasured = LawFigures("x", NAN, "none", NAN, NAN, NAN, 0.0)
    assert "not measured" in comparison(ours, unmeasured)


DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_the_docs_table_is_the_stored_full_run_and_quotes_the_rules():
    stored = json.loads((DOCS / "paper-claims.json").read_text())
    table = {}
    for line in (DOCS / "paper-report.md").read_text().split(
            "## What it says for the paper's parameters", 1)[1].splitlines():
        cells = re.match(r"\| `([\w.]+)` \| ([a-z ]+) \| (.*) \|$", line)
        if cells:
            table[cells.group(1)] = (cells.group(2), cells.group(3).replace("\\|", "|"))
    assert table == {row["id"]: (row["verdict"], row["measured"].split(" Verdict: ", 1)[1])
                     for row in stored}
    for row in stored:  # each stored row quotes the paper's words of its rule
        assert claims.CLAIMS[row["id"]].quote in row["paper"], row["id"]
    # The verdicts for the paper's parameters, from the full run's own numbers.
    verdicts = {row["id"]: row["verdict"] for row in stored}
    assert verdicts["theorem1_gains"] == NOT_REPRODUCED
    assert verdicts["residual_below_0.2deg"] == NOT_REPRODUCED
    assert verdicts["disturbances_rejected"] == NOT_REPRODUCED


def test_thresholds_that_depend_on_t_scale_with_it():
    assert claims.residual_start_s(6.0) == pytest.approx(2.5)
    assert claims.residual_start_s(3.0) == pytest.approx(1.25)


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    """``ptc paper --quick`` once, its ROS run on an isolated domain (the harness's)."""
    from ros_harness import isolated_env

    env = isolated_env()
    out = tmp_path_factory.mktemp("paper") / "report"
    started = time.monotonic()
    result = subprocess.run([PTC, "paper", "--quick", "-o", str(out), "--domain-id",
                             env["ROS_DOMAIN_ID"]], env=env, capture_output=True, text=True,
                            timeout=300)
    elapsed = time.monotonic() - started
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return out, elapsed, result.stdout


@pytest.mark.ros
def test_quick_runs_within_a_minute_and_writes_the_three_files(quick_report):
    out, elapsed, stdout = quick_report
    assert elapsed < QUICK_BUDGET_S, f"ptc paper --quick took {elapsed:.0f} s"
    for name in ("report.html", "report.md", "claims.json"):
        assert (out / name).stat().st_size > 1000, name
    assert "paper: [1/" in stdout and "ROS 2 lock-step" in stdout  # progress lines


@pytest.mark.ros
def test_claims_json_has_the_schema_and_computed_verdicts(quick_report):
    out, _, _ = quick_report
    rows = json.loads((out / "claims.json").read_text())
    assert isinstance(rows, list) and len(rows) >= 10
    for row in rows:
        assert tuple(row) == CLAIM_KEYS, row
        assert row["verdict"] in VERDICTS, row
        assert row["command"].startswith("ptc "), row
        assert all(isinstance(row[key], str) and row[key] for key in CLAIM_KEYS)
    ids = {row["id"] for row in rows}
    stored = json.loads((DOCS / "paper-claims.json").read_text())
    assert [row["id"] for row in rows] == [row["id"] for row in stored]  # the same rows
    # The cheaper run's verdicts are the full run's (docs/paper-claims.json): the rules are
    # fed the same kinds of figures from the same runs; a change that parts them shows here.
    assert {row["id"]: row["verdict"] for row in rows} == \
        {row["id"]: row["verdict"] for row in stored}
    for row in rows:  # each row judged by its own claim's rule
        assert claims.CLAIMS[row["id"]].quote in row["paper"], row["id"]
    assert {"convergence_by_T", "disturbances_rejected", "torques_bounded_smooth",
            "residual_below_0.2deg", "theorem1_gains", "model_error_robustness",
            "sampled_data_zeta", "unknown_payload", "monte_carlo_T",
            "ros_lockstep_matches_offline"} <= ids
    html = (out / "report.html").read_text()
    assert "http://" not in html and "https://" not in html  # self-contained
    for title in ("Against the controllers it should beat", "DH parameters) against the URDF",
                  "Per joint (the paper", "end-effector path (Fig. 3)",
                  "joint trajectories (Fig. 4)", "command torques (Fig. 6)"):
        assert title in html, title  # the baselines' table and Table 1's, with their rows
    assert html.count("computed torque") >= 2 and html.count("right_w2") >= 2
    assert html.count("data:image/png;base64,") >= 4


#: Written into a copy of the report: each image's decoded width, once the page loaded.
_PROBE = """<script>
window.addEventListener('load', () => {
  for (const img of document.images) img.setAttribute('data-natural-width', img.naturalWidth);
  document.body.setAttribute('data-images', document.images.length);
});
</script>"""


@pytest.fixture
def browser() -> str:
    """Debian's chromium; the test is skipped, saying why, where it is not installed."""
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    if not found:
        pytest.skip("chromium is not installed (apt-get install chromium; .ci/run does)")
    return found


@pytest.mark.ros
def test_the_report_renders_in_a_headless_browser(browser, quick_report, tmp_path):
    out, _, _ = quick_report
    shot = tmp_path / "report.png"
    flags = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    subprocess.run([*flags, f"--screenshot={shot}", "--window-size=1280,2400",
                    (out / "report.html").as_uri()], capture_output=True, timeout=120,
                   check=True)
    from PIL import Image

    with Image.open(shot) as image:
        assert image.size == (1280, 2400)
        pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
    colours = np.unique(pixels[::97], axis=0)
    assert len(colours) > 200, f"a near-blank screenshot ({len(colours)} colours)"
    assert (pixels.min(axis=1) < 128).mean() > 0.005  # text and plot lines, not a white page

    probed = tmp_path / "probed.html"
    probed.write_text((out / "report.html").read_text().replace("</body>", _PROBE + "</body>"))
    dom = subprocess.run([*flags, "--virtual-time-budget=10000", "--dump-dom",
                          probed.as_uri()], capture_output=True, text=True, timeout=120,
                         check=True).stdout
    widths = [int(w) for w in re.findall(r'data-natural-width="(\d+)"', dom)]
    images = re.search(r'data-images="(\d+)"', dom)
    assert images and int(images.group(1)) == len(widths) >= 4, dom[-500:]
    assert all(width > 100 for width in widths), widths  # every figure decoded


def test_the_monte_carlo_judges_settling_whatever_the_start():
    offsets = [5.0, 10.0, 20.0, 40.0]
    assert claims.monte_carlo([0.1, 0.15, 0.12, 0.18], offsets).verdict == REPRODUCED
    flat = claims.monte_carlo([1.5, 0.9, 1.6, 1.2], offsets)  # r ~ 0: does not grow
    assert flat.verdict == CAVEAT and "independent of the start" in flat.why
    grows = claims.monte_carlo([0.3, 0.6, 1.2, 1.9], offsets)
    assert grows.verdict == NOT_REPRODUCED and "grows with the start" in grows.why
    large = claims.monte_carlo([2.5, 2.1, 2.6, 2.2], offsets)  # above 5 % of 40 deg
    assert large.verdict == NOT_REPRODUCED and "2.00 deg" in large.why
    assert claims.monte_carlo([1.5, NAN, 1.6, 1.2], offsets).verdict == NOT_MEASURED
    assert claims.monte_carlo([], []).verdict == NOT_MEASURED
