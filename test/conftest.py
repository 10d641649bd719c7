"""Shared fixtures: one arm model per session (loading the URDF takes ~50 ms)."""

from __future__ import annotations

import numpy as np
import pytest

from ptc_msgs_util.arm_model import ArmModel


@pytest.fixture(scope="session")
def model() -> ArmModel:
    return ArmModel()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


def random_configuration(model: ArmModel, rng: np.random.Generator) -> np.ndarray:
    """A configuration drawn uniformly inside the position limits."""
    return rng.uniform(model.position_lower, model.position_upper)


@pytest.fixture(scope="session")
def baxter_msgs_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """Environment for subprocesses that use `baxter_core_msgs` (built once per session, ~6 s).

    A full os.environ copy with the fixture package from test/fixtures/ built by colcon and
    its install/setup.bash applied; run `sys.executable` with it.
    """
    from baxter_msgs_fixture import build_baxter_core_msgs

    return build_baxter_core_msgs(tmp_path_factory.mktemp("baxter_core_msgs_ws"))
