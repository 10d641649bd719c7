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

from ptc_bringup.paper import claims
from ptc_bringup.paper.claims import CAVEAT, NOT_REPRODUCED, REPRODUCED, VERDICTS
from ptc_bringup.paper.table import CLAIM_KEYS

PTC = str(Path(sys.executable).parent / "ptc")
#: The issue's budget for ``--quick`` on this 2-core machine.
QUICK_BUDGET_S = 60.0
#: Measured on the paper's scenario (full 17 s runs; docs/law.md, docs/paper-report.md).
RATIO_ZERO_MEAN, RATIO_BIASED = 0.0133, 0.0359
RESIDUAL_ZERO_MEAN_DEG, RESIDUAL_BIASED_DEG, RESIDUAL_D0_DEG = 2.51, 4.90, 0.58
RATE_LIMITS = {100.0: 0.7742, 800.0: 0.9207, 1000.0: 0.9291}


def _flips(verdict: claims.Verdict, doctored: claims.Verdict) -> None:
    assert verdict.verdict in VERDICTS and doctored.verdict in VERDICTS
    assert verdict.verdict != doctored.verdict, (verdict, doctored)


def test_convergence_follows_the_ratio_and_its_threshold():
    ratios = {"zero mean": RATIO_ZERO_MEAN, "biased": RATIO_BIASED}
    assert claims.convergence(ratios).verdict == REPRODUCED
    _flips(claims.convergence(ratios), claims.convergence(ratios, converged=0.02))
    assert claims.convergence(ratios, converged=0.02).verdict == CAVEAT
    assert claims.convergence(ratios, converged=0.01, bounded=0.02).verdict == NOT_REPRODUCED


def test_disturbance_rejection_follows_the_residuals():
    judged = claims.disturbance_rejection(RATIO_ZERO_MEAN, RATIO_BIASED,
                                          RESIDUAL_ZERO_MEAN_DEG, RESIDUAL_BIASED_DEG)
    assert judged.verdict == CAVEAT and "1.95x" in judged.why
    _flips(judged, claims.disturbance_rejection(RATIO_ZERO_MEAN, RATIO_BIASED,
                                                RESIDUAL_ZERO_MEAN_DEG, RESIDUAL_BIASED_DEG,
                                                same_factor=2.0))
    assert claims.disturbance_rejection(RATIO_ZERO_MEAN, RATIO_BIASED, 2.51, 4.90,
                                        converged=0.03).verdict == NOT_REPRODUCED


def test_the_residual_claim_follows_the_band():
    judged = claims.residual(RESIDUAL_ZERO_MEAN_DEG, "right_w2", RESIDUAL_D0_DEG)
    assert judged.verdict == NOT_REPRODUCED and "0.58 deg" in judged.why
    assert claims.residual(2.51, "right_w2", 0.58, band_deg=3.0).verdict == REPRODUCED
    assert claims.residual(2.51, "right_w2", 0.58, caveat_factor=15.0).verdict == CAVEAT


def test_torques_follow_saturation_and_steps():
    judged = claims.torques(0.756, 0.0, 0.0008)
    assert judged.verdict == REPRODUCED
    _flips(judged, claims.torques(0.756, 0.0, 0.0008, smooth=0.0005))
    assert claims.torques(1.0, 0.2, 0.0008).verdict == NOT_REPRODUCED


def test_theorem_gains_follow_the_bound_and_the_run():
    judged = claims.theorem_gains(False, 5.0, 5.361, RATIO_ZERO_MEAN)
    assert judged.verdict == CAVEAT
    _flips(judged, claims.theorem_gains(False, 5.0, 5.361, RATIO_ZERO_MEAN, converged=0.01))
    assert claims.theorem_gains(True, 6.0, 5.361, RATIO_ZERO_MEAN).verdict == REPRODUCED


def test_sampled_zeta_follows_the_limits():
    judged = claims.sampled_zeta(0.4, RATE_LIMITS, 1000.0)
    assert judged.verdict == CAVEAT  # nothing above 0.93 is stable: not "close to 1"
    _flips(judged, claims.sampled_zeta(0.4, RATE_LIMITS, 1000.0, near_one=0.9))
    assert claims.sampled_zeta(0.8, RATE_LIMITS, 1000.0).verdict == CAVEAT  # not at 100 Hz
    assert claims.sampled_zeta(0.95, RATE_LIMITS, 1000.0).verdict == NOT_REPRODUCED


def test_model_error_payload_spread_and_lockstep_follow_their_thresholds():
    mismatch = claims.model_error(1.1, 0.0917, 6.29, 2.51, 0.0)
    assert mismatch.verdict == CAVEAT
    _flips(mismatch, claims.model_error(1.1, 0.0917, 6.29, 2.51, 0.0, converged=0.1))
    payload = claims.payload(1.0, 12.21, 2.51, 0.0, 20.0)
    assert payload.verdict == CAVEAT
    _flips(payload, claims.payload(1.0, 12.21, 2.51, 0.0, 20.0, factor=5.0))
    ratios = [0.013, 0.021, 0.025, 0.046, 0.047]
    assert claims.monte_carlo(ratios).verdict == REPRODUCED
    assert claims.monte_carlo(ratios, converged=0.03).verdict == CAVEAT
    assert claims.monte_carlo(ratios, converged=0.01).verdict == NOT_REPRODUCED
    assert claims.lockstep(3e-5).verdict == REPRODUCED
    assert claims.lockstep(3e-5, agrees=1e-5).verdict == CAVEAT
    assert claims.lockstep(float("nan")).verdict == NOT_REPRODUCED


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
    assert {"convergence_by_T", "disturbances_rejected", "torques_bounded_smooth",
            "residual_below_0.2deg", "theorem1_gains", "model_error_robustness",
            "sampled_data_zeta", "unknown_payload", "monte_carlo_T",
            "ros_lockstep_matches_offline"} <= ids
    html = (out / "report.html").read_text()
    assert "http://" not in html and "https://" not in html  # self-contained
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
