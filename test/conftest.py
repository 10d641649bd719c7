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
