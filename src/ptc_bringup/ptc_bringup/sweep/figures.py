"""The figures of a sweep's table (PNG, matplotlib's Agg backend).

1. ``error_ratios.png``: |e(zeta T)| / |e(0)| and |e(T)| / |e(0)| as distributions (log x),
   one histogram per gain schedule: does the prescribed time hold across the sweep?
2. ``settling.png``: when |e(t)| stays inside the band, against |e(0)|, per schedule, with
   the runs' T marked: the paper's claim is a settling time independent of the offset.
3. ``torque.png``: peak |tau| / limit and the saturated share of ticks against |e(0)|.
4. ``baseline.png``: the prescribed-time law (clipped) beside the fixed-gain baseline on
   the same runs (rows equal in every input but the schedule): max |e| after zeta T of each.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ptc_bringup.sweep.engine import floats  # noqa: E402

#: Inputs that identify "the same run" apart from the schedule (for the baseline figure).
_SCHEDULE = "gain_schedule"


def _columns(table) -> dict[str, np.ndarray]:
    return {name: np.asarray(table.column(name).to_pylist(), dtype=object)
            for name in table.column_names}


def write_sweep_figures(table, out_dir: str | Path) -> list[Path]:
    """Write the four figures of the table (``runs.parquet``'s); returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    columns = _columns(table)
    schedules = columns[_SCHEDULE]
    kinds = [s for s in ("clipped", "unclipped", "fixed") if (schedules == s).any()]
    initial = floats(columns["e_norm_0_deg"])
    files = []

    figure, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for axis, column, title in ((axes[0], "e_zeta_T_ratio", "|e(zeta T)| / |e(0)|"),
                                (axes[1], "e_T_ratio", "|e(T)| / |e(0)|")):
        ratios = floats(columns[column])
        finite = ratios[np.isfinite(ratios) & (ratios > 0)]
        if finite.size:
            bins = np.logspace(np.log10(finite.min()) - 0.1, np.log10(finite.max()) + 0.1, 30)
            for kind in kinds:
                values = ratios[(schedules == kind) & np.isfinite(ratios) & (ratios > 0)]
                axis.hist(values, bins=bins, alpha=0.6, label=f"{kind} ({values.size})")
            axis.set_xscale("log")
            axis.legend()
        else:
            axis.text(0.5, 0.5, "no run reached this time", ha="center",
                      transform=axis.transAxes)
        axis.set_title(title)
        axis.set_xlabel("ratio")
    axes[0].set_ylabel("runs")
    files.append(_save(figure, out / "error_ratios.png"))

    figure, axis = plt.subplots(figsize=(7, 4.5))
    settling = floats(columns["settling_time_norm_s"])
    for kind in kinds:
        chosen = schedules == kind
        axis.scatter(initial[chosen], settling[chosen], s=12, label=kind)
        never = chosen & ~np.isfinite(settling)
        if never.any():
            axis.scatter(initial[never], np.full(never.sum(), np.nanmax(
                floats(columns["duration_s"]))), marker="x", label=f"{kind}: never settled")
    for terminal in np.unique(floats(columns["terminal_time_s"])):
        axis.axhline(terminal, color="grey", linestyle=":", linewidth=1)
    axis.set_xlabel("|e(0)|, deg")
    axis.set_ylabel("settling time of |e(t)|, s")
    axis.set_title("settling time against the initial offset (dotted: T)")
    axis.legend()
    files.append(_save(figure, out / "settling.png"))

    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for axis, column, label in ((axes[0], "peak_torque_ratio", "peak |tau| / limit"),
                                (axes[1], "saturated_fraction", "saturated share of ticks")):
        values = floats(columns[column])
        for kind in kinds:
            chosen = schedules == kind
            axis.scatter(initial[chosen], values[chosen], s=12, label=kind)
        axis.set_xlabel("|e(0)|, deg")
        axis.set_ylabel(label)
        axis.legend()
    axes[0].axhline(1.0, color="grey", linestyle=":")
    files.append(_save(figure, out / "torque.png"))

    figure, axis = plt.subplots(figsize=(5.5, 5))
    pairs = [(law, fixed) for law, fixed in baseline_pairs(table)
             if np.isfinite(law) and np.isfinite(fixed)]
    if pairs:
        law, baseline = np.array(pairs).T
        axis.scatter(baseline, law, s=12)
        top = max(law.max(), baseline.max())
        axis.plot([0, top], [0, top], color="grey", linestyle=":", label="equal")
        axis.legend()
    else:
        axis.text(0.5, 0.5, "no run has both schedules past zeta T", ha="center",
                  transform=axis.transAxes)
    axis.set_xlabel("fixed-gain baseline: max |e| after zeta T, deg")
    axis.set_ylabel("prescribed-time law: max |e| after zeta T, deg")
    axis.set_title(f"the same runs, {len(pairs)} pairs")
    files.append(_save(figure, out / "baseline.png"))
    return files


def baseline_pairs(table) -> list[tuple[float, float]]:
    """(clipped law, fixed baseline) max |e| after zeta T of runs equal in all other inputs."""
    columns = _columns(table)
    inputs = [name for name in table.column_names
              if name not in (_SCHEDULE, "run", "run_key") and not _is_output(name)]
    by_inputs: dict[tuple, dict[str, float]] = {}
    for i in range(table.num_rows):
        key = tuple(repr(columns[name][i]) for name in inputs)
        by_inputs.setdefault(key, {})[columns[_SCHEDULE][i]] = \
            float(columns["max_abs_error_after_zeta_T_deg"][i])
    return [(runs["clipped"], runs["fixed"]) for runs in by_inputs.values()
            if "clipped" in runs and "fixed" in runs]


#: Columns of a row that are results, not inputs.
OUTPUT_PREFIXES = ("e_norm_", "e_zeta_T", "e_T_", "e_joint_", "max_abs_error", "settling", "peak_",
                   "saturated", "max_torque", "plant_limit", "command_timeouts", "expired")


def _is_output(name: str) -> bool:
    return name.startswith(OUTPUT_PREFIXES)


def _save(figure, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path
