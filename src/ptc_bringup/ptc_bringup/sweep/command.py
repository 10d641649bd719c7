"""``ptc sweep SPEC.yaml``: many offline runs, batched and vectorised, on Ray.

Expands the spec (:mod:`ptc_bringup.sweep.spec`) into runs, groups them into batches that
share a loop, simulates each batch vectorised across its runs (:mod:`ptc_bringup.sweep.batch`:
the same maths as ``ptc simulate``), and writes one row per run (inputs and summary figures)
to ``OUT/runs.parquet`` and ``OUT/runs.csv``, with the figures in ``OUT/figures``.  By default
the batches are Ray tasks on an embedded local Ray instance over every core; ``--address``
sends them to a running Ray cluster; ``--workers 1`` runs them in this process (debugging).
Run it again on the same OUT to resume: finished runs are not redone.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from ptc_bringup.errors import SpecError
from ptc_bringup.offline_loop import TickGrid
from ptc_bringup.progress import progress_bar
from ptc_bringup.sweep.engine import SWEEP_SETTLING_BAND_DEG, collect, run_sweep
from ptc_bringup.sweep.spec import RunInputs, load_spec, load_task_cached

#: The progress bar: runs done of all, runs a second (on average), the real-time factor.
PROGRESS_LINE = ("{l_bar}{bar}| {n_fmt}/{total_fmt} runs "
                 "[{elapsed}<{remaining}, {rate_fmt}{postfix}]")

#: Runs per vectorised loop: from ~64 runs on numpy's per-call cost is ~10 % of the C++
#: calls' (measured: 21 us per run-tick at 16 runs, 13-14 at 64 and 128); 128 runs of the
#: 14 s pick-and-place keep ~0.5 GB of series.
DEFAULT_BATCH_SIZE = 128
#: Failed runs named in the note after the table (the ``problems`` column has them all).
NAMED_FAILED_RUNS = 10


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="the sweep's YAML spec (see ptc_bringup.sweep.spec)")
    parser.add_argument("--output", "-o", default=None, metavar="DIR",
                        help="results directory (default: sweeps/<spec name>)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="CPUs of the embedded Ray instance (default: every core); 1 runs "
                             "the batches in this process, without Ray")
    parser.add_argument("--address", default=None, metavar="ADDR",
                        help="an existing Ray cluster (e.g. 'auto' or 'ray://host:10001')")
    parser.add_argument("--batch-size", type=int, default=DEFAULT_BATCH_SIZE, metavar="N",
                        help="runs per vectorised batch (default %(default)s)")
    parser.add_argument("--settling-band-deg", type=float, default=SWEEP_SETTLING_BAND_DEG,
                        help="band of the settling times, deg (default %(default)s: above "
                             "the 2.2 deg the paper's scenario leaves in motion on right_w2)")
    parser.add_argument("--no-figures", action="store_true", help="table only")


def short_runs_warning(runs: list[RunInputs]) -> str | None:
    """One line for the runs that end before their T (None: none does).

    Their after-T columns have no sample: NaN (as ``ptc simulate``'s ``n/a``).
    """
    short: dict[tuple[float, float], int] = {}
    before_clip = False
    for run in runs:
        scenario = run.scenario()
        end = TickGrid.end_s(scenario, load_task_cached(run.values["waypoints"]).reference)
        if end < scenario.law.terminal_time_s:
            key = (end, scenario.law.terminal_time_s)
            short[key] = short.get(key, 0) + 1
            before_clip = before_clip or end < scenario.law.clip_time_s
    if not short:
        return None
    cases = ", ".join(f"{count} run{'s' if count > 1 else ''} of {end:g} s with T = {terminal:g} s"
                      for (end, terminal), count in sorted(short.items()))
    also = "; before zeta T also the after-zeta-T ones" if before_clip else ""
    return (f"{sum(short.values())} of {len(runs)} runs end before their T ({cases}): their "
            f"after-T columns (max_abs_error_after_T_deg*, e_norm_T_deg, e_T_ratio{also}) will "
            "be empty (NaN)")


def failed_runs_note(table) -> str | None:
    """One line naming the runs that failed (their ``problems``), or None."""
    if "problems" not in table.column_names:  # parts written before the column existed
        return None
    failed = [run for run, problems in zip(table.column("run").to_pylist(),
                                           table.column("problems").to_pylist(), strict=True)
              if problems]
    if not failed:
        return None
    named = ", ".join(str(run) for run in failed[:NAMED_FAILED_RUNS])
    more = f", ... ({len(failed) - NAMED_FAILED_RUNS} more)" if len(failed) > NAMED_FAILED_RUNS \
        else ""
    return (f"{len(failed)} of {table.num_rows} runs failed (left the joint range, diverged or "
            f"saturated): run{'s' if len(failed) > 1 else ''} {named}{more}; the 'problems' "
            "column says why")


def run(args: argparse.Namespace) -> int:
    spec = Path(args.spec)
    if args.workers is not None and args.workers < 1:
        print("ptc sweep: error: --workers must be >= 1", file=sys.stderr)
        return 2
    if args.batch_size < 1:
        print("ptc sweep: error: --batch-size must be >= 1", file=sys.stderr)
        return 2
    try:
        runs = load_spec(spec)
    except SpecError as error:
        print(f"ptc sweep: error: {error}", file=sys.stderr)
        return 2
    short = short_runs_warning(runs)
    if short:
        print(f"ptc sweep: warning: {short}", file=sys.stderr)
    output = Path(args.output) if args.output else Path("sweeps") / spec.stem
    output.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(spec, output / "spec.yaml")
    bar = None
    simulated_s = 0.0

    def started(todo: int, done: int) -> None:
        nonlocal bar
        cpus = args.workers or "all"
        engine = "in-process" if args.workers == 1 and not args.address else \
            f"Ray ({args.address or f'local, {cpus} CPUs'})"
        print(f"sweep: {len(runs)} runs, {done} already done, {todo} to run, batches of "
              f"<= {args.batch_size}, {engine}")
        if todo:  # every batch's progress on stderr, as it finishes
            bar = progress_bar(sys.stderr, total=len(runs), initial=done, desc="sweep",
                               unit=" runs", bar_format=PROGRESS_LINE, smoothing=0.0,
                               mininterval=0.0, miniters=1)

    def batch_done(count: int, batch_simulated_s: float) -> None:
        nonlocal simulated_s
        simulated_s += batch_simulated_s
        elapsed = max(bar.format_dict["elapsed"], 1e-9)
        bar.set_postfix_str(f"{simulated_s / elapsed:.0f}x real time", refresh=False)
        bar.update(count)

    try:
        stats = run_sweep(runs, output, args.batch_size, args.workers, args.address,
                          args.settling_band_deg, progress=batch_done, on_start=started)
    finally:
        if bar is not None:
            bar.close()
    table = collect(output, runs)
    if stats["wall_s"] > 0 and stats["runs"]:
        print(f"{stats['runs']} runs ({stats['simulated_s']:.0f} simulated s) in "
              f"{stats['wall_s']:.1f} s: {stats['runs'] / stats['wall_s']:.2f} runs/s, "
              f"{stats['simulated_s'] / stats['wall_s']:.0f}x real time")
    print(f"table: {output / 'runs.parquet'}, {output / 'runs.csv'} ({table.num_rows} runs)")
    failed = failed_runs_note(table)
    if failed:  # a sweep does not fail for its runs: it marks them
        print(f"note: {failed}")
    if not args.no_figures:
        from ptc_bringup.sweep.figures import write_sweep_figures

        files = write_sweep_figures(table, output / "figures")
        print(f"figures: {', '.join(str(f) for f in files)}")
    return 0
