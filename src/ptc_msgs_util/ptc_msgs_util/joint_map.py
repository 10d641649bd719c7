"""Name/value lists (as in ``sensor_msgs/JointState``) to arrays in kinematic order, by name.

A message's ``name[i]`` owns ``position[i]``, ``velocity[i]``, ``effort[i]``; the order of the
names is the sender's business (Baxter publishes alphabetically).  These helpers never map by
index: they validate the names once per distinct name list (cached) and then gather values.
Every fault raises :class:`JointMapError` with a message that says what is wrong.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence

import numpy as np

from ptc_msgs_util.baxter import BAXTER_JOINT_STATE_ORDER, RIGHT_ARM_JOINTS
from ptc_msgs_util.boundary import InputRejected


class JointMapError(InputRejected):
    """A name/value list that cannot be mapped onto the arm's joints."""

    kind = "joints"


class JointMap:
    """Maps name/value lists onto ``joint_names`` (kinematic order).

    Args:
        joint_names: the joints wanted, in the order of the returned arrays.
        accepted_names: every name a message may carry (the wanted ones included); a name
            outside this set is unknown and rejected.  Defaults to ``joint_names`` only.
    """

    def __init__(
        self,
        joint_names: Sequence[str] = RIGHT_ARM_JOINTS,
        accepted_names: Iterable[str] | None = None,
    ) -> None:
        self.joint_names = tuple(joint_names)
        self.accepted_names = frozenset(accepted_names or ()) | frozenset(self.joint_names)
        self._index_cache: dict[tuple[str, ...], np.ndarray] = {}

    def indices(self, names: Sequence[str]) -> np.ndarray:
        """Index into the message's value lists of each wanted joint, in kinematic order."""
        key = tuple(names)
        cached = self._index_cache.get(key)
        if cached is not None:
            return cached
        if len(set(key)) != len(key):  # one pass: a stranger's list may be long
            duplicates = sorted(name for name, count in Counter(key).items() if count > 1)
            raise JointMapError(f"duplicate joint names {duplicates[:7]}"
                                f"{' ...' if len(duplicates) > 7 else ''}")
        unknown = [name for name in key if name not in self.accepted_names]
        if unknown:
            raise JointMapError(f"unknown joint names {[n[:40] for n in unknown[:7]]}"
                                f"{' ...' if len(unknown) > 7 else ''}")
        missing = [name for name in self.joint_names if name not in key]
        if missing:
            raise JointMapError(f"missing joints {missing}")
        position_of = {name: i for i, name in enumerate(key)}
        result = np.array([position_of[name] for name in self.joint_names], dtype=np.intp)
        if len(self._index_cache) < 64:  # a sender uses one or two orders; bound the cache
            self._index_cache[key] = result
        return result

    #: The error this map raises (for readers that validate on its behalf).
    error = JointMapError

    def gather(self, names: Sequence[str], values: Sequence[float], field: str) -> np.ndarray:
        """Values of ``field`` (a label for errors) in kinematic order, validated.

        Raises:
            JointMapError: bad names, ``len(values) != len(names)``, or a non-finite value
                on a wanted joint.
        """
        index = self.indices(names)
        if len(values) != len(names):
            raise JointMapError(
                f"{field} has {len(values)} values for {len(names)} names"
            )
        result = np.asarray(values, dtype=float)[index]
        if not np.all(np.isfinite(result)):
            bad = [self.joint_names[i] for i in np.flatnonzero(~np.isfinite(result))]
            raise JointMapError(f"non-finite {field} on {bad}")
        return result


def arm_state_map() -> JointMap:
    """Map for ``/robot/joint_states``: any Baxter joint accepted, the right arm extracted."""
    return JointMap(RIGHT_ARM_JOINTS, BAXTER_JOINT_STATE_ORDER)


def arm_command_map() -> JointMap:
    """Map for right-arm commands: only right-arm joint names accepted."""
    return JointMap(RIGHT_ARM_JOINTS)
