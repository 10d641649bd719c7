"""From a topic's decoded groups to per-message arrays: stamps, values by joint name, matching.

The bag's messages arrive as groups of one layout (:mod:`~ptc_msgs_util.bag.decode`); here
they become arrays with one row per message (:class:`Samples`), joints mapped by name, and
the rows a node would reject counted in a :class:`~ptc_msgs_util.bag.decode.Skipped`.
Batched JointTrajectories give one row per point (:func:`point_samples`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ptc_msgs_util.bag.decode import Group, Skipped
from ptc_msgs_util.bag.source import BagReadError, RawBag
from ptc_msgs_util.cdr import batch_point_stamps
from ptc_msgs_util.joint_map import JointMap, JointMapError

NS_PER_S = 1_000_000_000


def stamps_of(groups: list[Group], count: int, prefix: str = "header.stamp") -> np.ndarray:
    """A stamp-like field of every message, ns, (count,): ``<prefix>.sec`` and ``.nanosec``.

    The header's stamp by default; ``points[k].time_from_start`` for a point's task time.
    """
    stamps = np.zeros(count, dtype=np.int64)
    for group in groups:
        stamps[group.rows] = (group.fields[prefix + ".sec"].astype(np.int64) * NS_PER_S
                              + group.fields[prefix + ".nanosec"])
    return stamps


class WrongLengths(BagReadError):
    """A message's values do not match its names (the other rejection: bad names)."""


def rejection_kind(error: BagReadError) -> str:
    return "wrong lengths" if isinstance(error, WrongLengths) else "bad names"


def values_by_name(bag: RawBag, topic: str, values: np.ndarray, index: np.ndarray, what: str,
             num_names: int) -> np.ndarray:
    """Columns ``index`` of ``values`` (n, num_names) as float; NaN if the field is empty."""
    if values.shape[1] == num_names:
        return values[:, index].astype(float)
    if values.shape[1] == 0:
        return np.full((values.shape[0], index.size), np.nan)
    raise WrongLengths(f"{bag.name}: {topic}: {what} has {values.shape[1]} values for "
                       f"{num_names} names")


def joint_map_indices(bag: RawBag, topic: str, joint_map: JointMap,
                       names: list[str]) -> np.ndarray:
    try:
        return joint_map.indices(names)
    except JointMapError as error:
        raise BagReadError(f"{bag.name}: {topic}: {error}") from None


@dataclass
class Samples:
    """Per-message arrays of a topic whose messages name joints or channels."""

    rows: np.ndarray  # which messages of the topic these are (log-time order)
    stamp_ns: np.ndarray
    values: dict[str, np.ndarray]  # field -> (n, J)


def joint_samples(bag: RawBag, topic: str, groups: list[Group], joint_map: JointMap,
                   names_field: str, value_fields: dict[str, str],
                   skip_foreign: bool = False, skipped: Skipped | None = None) -> Samples:
    """Stamps and named values of a JointState- or JointTrajectory-like topic.

    Args:
        bag: the bag.
        topic: the topic.
        groups: the topic's messages, decoded.
        joint_map: the joints wanted, in their order.
        names_field: attribute of the message holding the names.
        value_fields: output name -> numeric field path (in the order of the names).
        skip_foreign: drop messages naming none of the wanted joints (another device's).
        skipped: where to count the messages the nodes would reject (unknown or duplicate
            names, wrong lengths, non-finite values on a wanted joint), left out; None: they
            are an error.
    """
    count = len(bag.topics[topic].raw)
    stamps = stamps_of(groups, count)
    keep = np.zeros(count, dtype=bool)
    values = {name: np.full((count, len(joint_map.joint_names)), np.nan) for name in value_fields}
    for group in groups:
        names = list(getattr(group.message, names_field))
        if skip_foreign and not set(names) & set(joint_map.joint_names):
            if skipped is not None:
                skipped.add(topic, "another device's joints", group.rows.size,
                            f"names {names[:3]}...")
            continue
        if not all(path in group.fields for path in value_fields.values()):
            continue  # e.g. a trajectory without points
        try:
            index = joint_map_indices(bag, topic, joint_map, names)
            columns = {name: values_by_name(bag, topic, group.fields[path], index, path, len(names))
                       for name, path in value_fields.items()}
        except BagReadError as error:
            if skipped is None:
                raise
            skipped.add_error(topic, rejection_kind(error), group.rows.size, error)
            continue
        good = np.ones(group.rows.size, dtype=bool)
        if skipped is not None:  # a present field must be finite on the wanted joints
            for name, path in value_fields.items():
                if group.fields[path].shape[1]:
                    good &= np.isfinite(columns[name]).all(axis=1)
            skipped.add(topic, "non-finite values", int((~good).sum()),
                        f"non-finite {', '.join(value_fields.values())} on a right-arm joint")
        for name, column in columns.items():
            values[name][group.rows[good]] = column[good]
        keep[group.rows[good]] = True
    rows = np.flatnonzero(keep)
    return Samples(rows, stamps[rows], {name: v[rows] for name, v in values.items()})


def _last_per_row(rows: np.ndarray) -> np.ndarray:
    """Indices into ``rows`` of the last occurrence of each distinct row."""
    _, first_of_reversed = np.unique(rows[::-1], return_index=True)
    return rows.size - 1 - first_of_reversed


def scatter_rows(num_rows: int, rows: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values[i]`` into row ``rows[i]`` of a NaN array; of several on one row, the last."""
    out = np.full((num_rows, *values.shape[1:]), np.nan)
    last = _last_per_row(rows)
    out[rows[last]] = values[last]
    return out


def match_stamps(state_stamps: np.ndarray, stamps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(row, sample) pairs where a sample's stamp equals a state's (``state_stamps`` sorted)."""
    position = np.searchsorted(state_stamps, stamps)
    inside = position < state_stamps.size
    matched = np.zeros(stamps.size, dtype=bool)
    matched[inside] = state_stamps[position[inside]] == stamps[inside]
    return position[matched], np.flatnonzero(matched)


def point_samples(bag: RawBag, topic: str, groups: list[Group], joint_map: JointMap,
                   value_fields: dict[str, str],
                   skipped: Skipped) -> tuple[Samples, np.ndarray]:
    """Every point of a topic of batched JointTrajectories, and each point's task time, ns.

    ``/ptc/reference`` and ``/ptc/controller/diagnostics`` carry one point per answered state
    (:class:`~ptc_msgs_util.cdr.SampleBatchWriter`; one point a message in older bags): a
    point's stamp is the header's plus its ``time_from_start`` minus the first point's.
    ``value_fields``: output name -> the point's field (``positions``, ...).  A message the
    nodes would reject is counted once in ``skipped`` (by its first point).
    """
    count = len(bag.topics[topic].raw)
    header = stamps_of(groups, count)
    first = stamps_of([g for g in groups if "points[0].time_from_start.sec" in g.fields], count,
                    "points[0].time_from_start")
    parts, task_times = [], []
    for k in range(max((num_points(group) for group in groups), default=0)):
        with_point = [g for g in groups if num_points(g) > k]
        samples = joint_samples(
            bag, topic, with_point, joint_map, "joint_names",
            {name: f"points[{k}].{field}" for name, field in value_fields.items()},
            skipped=skipped if k == 0 else Skipped())
        task_ns = stamps_of(with_point, count, f"points[{k}].time_from_start")[samples.rows]
        samples.stamp_ns = batch_point_stamps(header[samples.rows], task_ns,
                                              first[samples.rows])
        parts.append(samples)
        task_times.append(task_ns)
    if not parts:
        return Samples(np.zeros(0, np.intp), np.zeros(0, np.int64),
                        {name: np.zeros((0, len(joint_map.joint_names)))
                         for name in value_fields}), np.zeros(0, np.int64)
    return (Samples(np.concatenate([part.rows for part in parts]),
                     np.concatenate([part.stamp_ns for part in parts]),
                     {name: np.concatenate([part.values[name] for part in parts])
                      for name in value_fields}),
            np.concatenate(task_times))


def num_points(group: Group) -> int:
    """How many points the messages of a JointTrajectory group hold."""
    return next(k for k in itertools.count()
                 if f"points[{k}].time_from_start.sec" not in group.fields)
