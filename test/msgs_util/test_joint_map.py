"""Name/value lists to arrays, strictly by name."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptc_msgs_util.baxter import BAXTER_JOINT_STATE_ORDER, RIGHT_ARM_JOINTS
from ptc_msgs_util.joint_map import JointMapError, arm_command_map, arm_state_map

ARM_VALUES = np.arange(1.0, 8.0)  # right_s0 -> 1.0 ... right_w2 -> 7.0


def _baxter_message() -> tuple[list[str], list[float]]:
    """All 17 joints in the real robot's order, arm joints valued by kinematic index."""
    values = [float(RIGHT_ARM_JOINTS.index(n) + 1) if n in RIGHT_ARM_JOINTS else -99.0
              for n in BAXTER_JOINT_STATE_ORDER]
    return list(BAXTER_JOINT_STATE_ORDER), values


def test_baxter_order_maps_to_kinematic_order():
    names, values = _baxter_message()
    np.testing.assert_array_equal(arm_state_map().gather(names, values, "position"), ARM_VALUES)


def test_any_shuffled_order_maps_the_same(rng):
    names, values = _baxter_message()
    mapping = arm_state_map()
    for _ in range(10):
        order = rng.permutation(len(names))
        shuffled = mapping.gather([names[i] for i in order], [values[i] for i in order], "p")
        np.testing.assert_array_equal(shuffled, ARM_VALUES)


@pytest.mark.parametrize("names, values, message", [
    (list(RIGHT_ARM_JOINTS) + ["left_x9"], list(ARM_VALUES) + [0.0], "unknown joint names"),
    (list(RIGHT_ARM_JOINTS) + ["right_s0"], list(ARM_VALUES) + [0.0], "duplicate joint names"),
    (list(RIGHT_ARM_JOINTS[:-1]), list(ARM_VALUES[:-1]), "missing joints .*right_w2"),
    (list(RIGHT_ARM_JOINTS), list(ARM_VALUES[:-1]), "6 values for 7 names"),
    (list(RIGHT_ARM_JOINTS), [1, 2, math.nan, 4, 5, 6, 7], "non-finite position on .*right_e0"),
    (list(RIGHT_ARM_JOINTS), [1, 2, 3, 4, 5, 6, math.inf], "non-finite position on .*right_w2"),
])
def test_bad_lists_are_rejected_with_a_reason(names, values, message):
    with pytest.raises(JointMapError, match=message):
        arm_state_map().gather(names, values, "position")


def test_commands_accept_only_right_arm_names():
    names = list(RIGHT_ARM_JOINTS) + ["left_s0"]
    with pytest.raises(JointMapError, match="unknown joint names .*left_s0"):
        arm_command_map().gather(names, list(ARM_VALUES) + [0.0], "effort")
    # The same list is fine for a joint state, which lists every joint.
    np.testing.assert_array_equal(
        arm_state_map().gather(names, list(ARM_VALUES) + [0.0], "position"), ARM_VALUES)


def test_a_rejected_list_is_not_cached_as_valid():
    mapping = arm_command_map()
    names = list(RIGHT_ARM_JOINTS) + ["right_s0"]
    for _ in range(2):
        with pytest.raises(JointMapError):
            mapping.gather(names, list(ARM_VALUES) + [0.0], "effort")
