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


@pytest.fixture
def ros(tmp_path):
    """An isolated ROS domain for one test: its env, a runner for nodes, a probe node.

    Every node started through ``ros.nodes`` is stopped by its PID at the end; a node that
    crashed (exit code other than 0, or -2/-9 from our own stop) fails the test.
    """
    from types import SimpleNamespace

    from ros_harness import NodeRunner, Probe, isolated_env

    env = isolated_env()
    runner = NodeRunner(env, tmp_path)
    probe = Probe(env)
    handle = SimpleNamespace(env=env, nodes=runner, probe=probe, tmp=tmp_path)
    try:
        yield handle
    finally:
        probe.close()
        codes = runner.close()
    crashed = {name: code for name, code in codes.items()
               if code not in (0, -2, -9) and name not in runner.expected_failures}
    assert not crashed, {name: runner.log(name)[-2000:] for name in crashed}
