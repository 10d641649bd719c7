"""A sweep spec (YAML): which offline runs ``ptc sweep`` does.

::

    seed: 7            # of the random draws (default 0)
    samples: 20        # draws of the ``random`` fields per grid point (default 1)
    duration_s: 10     # optional; a field like any other
    fixed:  {k_plus_theta: 5, disturbance_bias_nm: 0.05}
    grid:   {terminal_time_s: [4, 6], gain_schedule: [clipped, fixed]}
    random: {offset_deg: {uniform: [5, 40]}, offset_direction: random}

Runs: ``samples`` draws of the ``random`` fields, each crossed with the Cartesian product of
the ``grid`` lists (the same draw at every grid point, so runs that differ only in a grid field,
e.g. the law and its fixed-gain baseline, are the same runs otherwise), with the ``fixed``
values; every other field keeps ``ptc simulate``'s default (the paper's Sec. 6).
Distributions: ``{uniform: [lo, hi]}``, ``{log_uniform: [lo, hi]}``, ``{normal: [mean,
std]}``, ``{integers: [lo, hi]}`` (inclusive), ``{choice: [a, b, ...]}``.

The initial offset is ``offset_deg`` times ``offset_direction`` (seven numbers scaled to a
largest magnitude of 1; ``all``, the default, is +1 on every joint as in the paper;
``random`` draws a direction uniformly from the cube [-1, 1]^7 per run).  q(0) = q_r(0) +
offset must lie inside the joint limits: a fixed or grid value outside is an error, a
random draw outside is drawn again (the draws are conditioned on admissible starts).

Every error names the field (``grid.zeta[2]: zeta must be in (0, 1), got 1.5``).
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ptc_baxter_sim.plant import Disturbance
from ptc_bringup.errors import BatchError, SpecError
from ptc_bringup.offline_loop import Scenario
from ptc_controller.law import GainSchedule, PrescribedTimeParams
from ptc_msgs_util.arm_model import ArmModel, ModelMismatch
from ptc_trajectory.pick_and_place import pick_and_place_task
from ptc_trajectory.waypoints import Task, load_task

#: Field -> its default (``ptc simulate``'s) and kind.
FIELDS: dict[str, tuple[Any, str]] = {
    "offset_deg": (20.0, "float"),
    "offset_direction": ("all", "direction"),
    "terminal_time_s": (6.0, "float"),
    "k_plus_theta": (5.0, "float"),
    "eta": (0.005, "float"),
    "alpha": (2.0, "float"),
    "zeta": (0.4, "float"),
    "gain_schedule": ("clipped", "schedule"),
    "disturbance_amplitude_nm": (0.1, "float"),
    "disturbance_frequency_rad_s": (5.0, "float"),
    "disturbance_bias_nm": (0.0, "float"),
    "disturbance_phase_rad": (0.0, "float"),
    "mass_scale": (1.0, "float"),
    "rotor_inertia_kg_m2": (0.0, "float"),
    "coulomb_friction_nm": (0.0, "float"),
    "delay_ticks": (1, "int"),
    "dt_s": (1e-3, "float"),
    "waypoints": (None, "path"),
    "duration_s": (None, "duration"),
}
TOP_LEVEL = ("seed", "samples", "fixed", "grid", "random", *FIELDS)
DISTRIBUTIONS = ("uniform", "log_uniform", "normal", "integers", "choice")
#: Redraws of a random start before the spec is called unsatisfiable.
MAX_REDRAWS = 1000


@dataclass(frozen=True)
class RunInputs:
    """One run of a sweep, every field resolved (a row's input columns).

    ``values`` maps every name of :data:`FIELDS` to its value; ``offset_direction`` is
    seven floats, ``waypoints`` an absolute path or None (the built-in pick-and-place).
    """

    index: int
    values: dict[str, Any]

    @property
    def key(self) -> str:
        """Identity of the run: the hash of its inputs (what resuming skips on)."""
        text = json.dumps(self.values, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def offset_rad(self) -> np.ndarray:
        """q(0) - q_r(0), rad."""
        return np.radians(self.values["offset_deg"] * np.asarray(self.values["offset_direction"]))

    def scenario(self) -> Scenario:
        """The offline scenario (its gripper events are the task's: :mod:`.engine`)."""
        v = self.values
        return Scenario(
            law=PrescribedTimeParams(v["terminal_time_s"], v["k_plus_theta"], v["eta"],
                                     v["alpha"], v["zeta"], GainSchedule(v["gain_schedule"])),
            disturbance=Disturbance(v["disturbance_amplitude_nm"],
                                    v["disturbance_frequency_rad_s"], v["disturbance_bias_nm"],
                                    v["disturbance_phase_rad"]),
            mismatch=ModelMismatch(v["mass_scale"], v["rotor_inertia_kg_m2"],
                                   v["coulomb_friction_nm"]),
            initial_offset_deg=v["offset_deg"], dt_s=v["dt_s"], delay_ticks=v["delay_ticks"],
            duration_s=v["duration_s"])


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(f"{where}: a finite number is needed, got {value!r}")
    return float(value)


def _value(where: str, field: str, value: Any, base: Path) -> Any:
    """A field's value, converted and checked on its own."""
    kind = FIELDS[field][1]
    if kind == "float":
        return _number(where, value)
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise SpecError(f"{where}: an integer is needed, got {value!r}")
        return value
    if kind == "duration":
        return None if value is None else _number(where, value)
    if kind == "schedule":
        choices = [s.value for s in GainSchedule]
        if value not in choices:
            raise SpecError(f"{where}: one of {choices} is needed, got {value!r}")
        return value
    if kind == "path":
        if value is None or value == "pick-and-place":
            return None
        path = Path(str(value)).expanduser()
        path = path if path.is_absolute() else (base / path)
        if not path.is_file():
            raise SpecError(f"{where}: no waypoint file {path}")
        return str(path.resolve())
    # direction
    if value == "all":
        return [1.0] * 7
    if value == "random":
        return "random"
    if not isinstance(value, list) or len(value) != 7:
        raise SpecError(f"{where}: 'all', 'random' or 7 numbers are needed, got {value!r}")
    numbers = np.array([_number(f"{where}[{i}]", x) for i, x in enumerate(value)])
    largest = np.abs(numbers).max()
    if largest == 0.0:
        raise SpecError(f"{where}: a direction cannot be zero")
    return (numbers / largest).tolist()


def _random_direction(rng: np.random.Generator) -> list[float]:
    """An offset direction drawn uniformly from the cube [-1, 1]^7, scaled to max |d_i| = 1."""
    direction = rng.uniform(-1.0, 1.0, 7)
    return (direction / np.abs(direction).max()).tolist()


def _draw(where: str, field: str, distribution: Any, rng: np.random.Generator,
          base: Path) -> Any:
    """One draw of a ``random`` field."""
    if distribution == "random" and FIELDS[field][1] == "direction":
        return _random_direction(rng)
    if not (isinstance(distribution, dict) and len(distribution) == 1):
        raise SpecError(f"{where}: a distribution is one of {list(DISTRIBUTIONS)}, e.g. "
                        f"{{uniform: [0, 1]}}, got {distribution!r}")
    (name, args), = distribution.items()
    if name not in DISTRIBUTIONS:
        raise SpecError(f"{where}: unknown distribution {name!r}; known: {list(DISTRIBUTIONS)}")
    if name == "choice":
        if not isinstance(args, list) or not args:
            raise SpecError(f"{where}.choice: a non-empty list is needed")
        return _value(where, field, args[int(rng.integers(len(args)))], base)
    if not isinstance(args, list) or len(args) != 2:
        raise SpecError(f"{where}.{name}: two numbers are needed, got {args!r}")
    low, high = (_number(f"{where}.{name}[{i}]", x) for i, x in enumerate(args))
    if name == "normal":
        if high < 0:
            raise SpecError(f"{where}.normal: the standard deviation must be >= 0")
        return _value(where, field, float(rng.normal(low, high)), base)
    if high < low:
        raise SpecError(f"{where}.{name}: [lo, hi] with lo <= hi is needed, got {args!r}")
    if name == "integers":
        return _value(where, field, int(rng.integers(int(low), int(high) + 1)), base)
    if name == "log_uniform":
        if low <= 0:
            raise SpecError(f"{where}.log_uniform: bounds must be > 0")
        return _value(where, field, float(math.exp(rng.uniform(math.log(low), math.log(high)))),
                      base)
    return _value(where, field, float(rng.uniform(low, high)), base)


def _check_run(where: str, inputs: RunInputs, model: ArmModel, start: np.ndarray) -> str | None:
    """Why the run cannot be simulated (a field's message), or None."""
    try:
        inputs.scenario()  # the law's, the disturbance's, the mismatch's own checks
    except ValueError as error:
        return f"{where}: {error}"
    q0 = start + inputs.offset_rad
    outside = np.flatnonzero((q0 < model.position_lower) | (q0 > model.position_upper))
    if outside.size:
        joint = outside[0]
        return (f"{where}: offset_deg {inputs.values['offset_deg']:g} along offset_direction "
                f"puts {model.joint_names[joint]} at {math.degrees(q0[joint]):.1f} deg, "
                f"outside its limits [{math.degrees(model.position_lower[joint]):.1f}, "
                f"{math.degrees(model.position_upper[joint]):.1f}] deg")
    return None


def load_spec(path: str | Path, model: ArmModel | None = None,
              start_of: Any = None) -> list[RunInputs]:
    """The runs of the spec file at ``path``.

    Args:
        path: the YAML file (relative waypoint paths are relative to it).
        model: the arm (joint limits); the default URDF if None.
        start_of: waypoints path (or None) -> q_r(0), rad; by default the task's first knot.

    Raises:
        SpecError: unreadable YAML, unknown fields, bad values; the message names the field.
    """
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as error:
        raise SpecError(f"{path}: {error}") from error
    return expand_spec(document or {}, path.parent, model, start_of, str(path))


@functools.cache
def default_arm() -> ArmModel:
    """The default URDF's arm, once per process (a Ray worker runs many batches)."""
    return ArmModel()


@functools.lru_cache(maxsize=16)
def load_task_cached(waypoints: str | None) -> Task:
    """The task of a waypoint file (None: the built-in pick-and-place), once per process."""
    return load_task(waypoints, default_arm()) if waypoints else pick_and_place_task()


def _start_of(waypoints: str | None) -> np.ndarray:
    return load_task_cached(waypoints).reference.sample(0.0).position


def expand_spec(document: Any, base: Path, model: ArmModel | None = None, start_of: Any = None,
                name: str = "spec") -> list[RunInputs]:
    """The runs of a parsed spec (see the module's docstring); :class:`SpecError` if bad."""
    if not isinstance(document, dict):
        raise SpecError(f"{name}: a mapping of fields is needed")
    unknown = [key for key in document if key not in TOP_LEVEL]
    if unknown:
        raise SpecError(f"{name}: unknown field(s) {unknown}; known: {list(TOP_LEVEL)}")
    model = model or default_arm()
    start_of = start_of or _start_of
    seed = document.get("seed", 0)
    samples = document.get("samples", 1)
    for key, value in (("seed", seed), ("samples", samples)):
        if isinstance(value, bool) or not isinstance(value, int) or value < (key == "samples"):
            raise SpecError(f"{key}: an integer >= {int(key == 'samples')} is needed, "
                            f"got {value!r}")
    sections = {section: document.get(section) or {} for section in ("fixed", "grid", "random")}
    sections["fixed"] = {**sections["fixed"],
                         **{key: document[key] for key in FIELDS if key in document}}
    seen: dict[str, str] = {}
    for section, fields in sections.items():
        if not isinstance(fields, dict):
            raise SpecError(f"{section}: a mapping of fields is needed")
        for field in fields:
            if field not in FIELDS:
                raise SpecError(f"{section}.{field}: unknown field; known: {list(FIELDS)}")
            if field in seen:
                raise SpecError(f"{section}.{field}: already given in {seen[field]}")
            seen[field] = section
    fixed = {field: _value(f"fixed.{field}", field, value, base)
             for field, value in sections["fixed"].items()}
    axes = []
    for field, values in sections["grid"].items():
        if not isinstance(values, list) or not values:
            raise SpecError(f"grid.{field}: a non-empty list of values is needed")
        if "random" in values and FIELDS[field][1] == "direction":
            raise SpecError(f"grid.{field}: 'random' is drawn per sample: give it in fixed or "
                            "random, not in a grid")
        axes.append([(field, _value(f"grid.{field}[{i}]", field, value, base), i)
                     for i, value in enumerate(values)])
    defaults = {field: default for field, (default, _) in FIELDS.items()}
    defaults["offset_direction"] = [1.0] * 7
    rng = np.random.default_rng(seed)
    points = list(itertools.product(*axes))
    random_start = ("offset_deg" in sections["random"] or "offset_direction" in sections["random"]
                    or fixed.get("offset_direction") == "random")

    def draw() -> dict[str, Any]:
        values = {field: _draw(f"random.{field}", field, distribution, rng, base)
                  for field, distribution in sections["random"].items()}
        if fixed.get("offset_direction") == "random":
            values["offset_direction"] = _random_direction(rng)
        return values

    def problems(drawn: dict[str, Any], first_index: int) -> list[str]:
        found = []
        for offset, point in enumerate(points):
            values = {**defaults, **fixed, **{f: v for f, v, _ in point}, **drawn}
            where = ", ".join(f"grid.{f}[{i}]" for f, _, i in point) or "fixed"
            problem = _check_run(f"run {first_index + offset} ({where})",
                                 RunInputs(first_index + offset, values), model,
                                 start_of(values["waypoints"]))
            if problem:
                found.append(problem)
        return found

    # The same draws at every grid point: sample j of one point is sample j of the others,
    # so runs that differ in a grid field only (the law beside its baseline) are comparable.
    samples_drawn = []
    for sample in range(samples):
        for _attempt in range(MAX_REDRAWS):
            drawn = draw()
            found = problems(drawn, sample * len(points))
            if not found or not (random_start and all("outside its limits" in problem
                                                      for problem in found)):
                break
        else:
            raise SpecError(f"random: no admissible start in {MAX_REDRAWS} draws ({found[0]})")
        if found:
            raise SpecError(found[0])
        samples_drawn.append(drawn)
    runs: list[RunInputs] = []
    for drawn in samples_drawn:
        for point in points:
            values = {**defaults, **fixed, **{f: v for f, v, _ in point}, **drawn}
            runs.append(RunInputs(len(runs), values))
    return runs


#: Runs below which a batch is not split further to keep every CPU busy (below it numpy's
#: per-call cost outweighs the batched C++ calls).
MIN_SPLIT_BATCH = 16


def batch_groups(runs: list[RunInputs], batch_size: int, cpus: int = 1
                 ) -> list[list[RunInputs]]:
    """Runs grouped into batches that can share a loop, at most ``batch_size`` each.

    A batch shares the reference, mismatch, step, delay and length
    (:func:`~ptc_bringup.sweep.batch.batch_key`).  A group is cut into equal batches, at
    least ``cpus`` of them while each keeps :data:`MIN_SPLIT_BATCH` runs, so that a sweep
    smaller than ``cpus`` full batches still spreads over the cores.
    """
    if batch_size < 1:
        raise BatchError(f"batch size must be >= 1, got {batch_size}")
    shared = ("waypoints", "mass_scale", "rotor_inertia_kg_m2", "coulomb_friction_nm", "dt_s",
              "delay_ticks", "duration_s")
    groups: dict[tuple, list[RunInputs]] = {}
    for run in runs:
        groups.setdefault(tuple(json.dumps(run.values[f]) for f in shared), []).append(run)
    batches = []
    for group in groups.values():
        count = max(math.ceil(len(group) / batch_size),
                    min(cpus, len(group) // MIN_SPLIT_BATCH))
        size = math.ceil(len(group) / count)
        batches += [group[i:i + size] for i in range(0, len(group), size)]
    return batches
