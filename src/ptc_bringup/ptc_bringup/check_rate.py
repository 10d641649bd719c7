"""``ptc check-rate``: the largest zeta whose clipped gain stays stable at a control rate.

Past zeta T the law is a PD whose gains grow with mu1_max = 1/(1 - zeta); sampled every
``--period`` seconds with ``--delay-ticks`` periods between a state and its command, that
loop loses stability past some zeta (``ptc_controller.sampled_data``).  The arm's inertia
enters through the eigenvalues of M^-1 M_hat, sampled over the joint space when the plant
differs from the estimate (``--mass-scale``, ``--rotor-inertia``); with an exact model they
are all 1 and the limit does not depend on the configuration.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from ptc_bringup.scenario_args import add_gain_arguments, flag_error, gain_params
from ptc_controller.sampled_data import zeta_limit
from ptc_msgs_util.arm_model import ArmModel, ModelMismatch


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--period", type=float, action="append", metavar="S",
                        help="control period, s (repeat for several; default 0.001, 0.00125 "
                             "and 0.01: 1 kHz, the real robot's 800 Hz and its default 100 Hz)")
    parser.add_argument("--delay-ticks", type=int, default=1,
                        help="periods between a state and its command taking effect (default "
                             "%(default)s, as on the real loop)")
    law = parser.add_argument_group("law")
    add_gain_arguments(law)
    mismatch = parser.add_argument_group("the plant's difference from the estimate")
    mismatch.add_argument("--mass-scale", type=float, default=1.0)
    mismatch.add_argument("--rotor-inertia", type=float, default=0.0, metavar="KG_M2")
    mismatch.add_argument("--samples", type=int, default=500,
                          help="configurations sampled for M^-1 M_hat's eigenvalues")
    parser.add_argument("--json", metavar="FILE", help="write the limits as JSON")


def inertia_scales(mismatch: ModelMismatch, samples: int, seed: int = 0) -> np.ndarray:
    """The eigenvalues of M^-1(q) M_hat(q) over sampled configurations (1 if exact)."""
    if mismatch.is_exact:
        return np.ones(1)
    estimate = ArmModel()
    plant = estimate.with_mismatch(mismatch)
    rng = np.random.default_rng(seed)
    values = [np.linalg.eigvals(np.linalg.solve(plant.mass_matrix(q), estimate.mass_matrix(q)))
              for q in rng.uniform(estimate.position_lower, estimate.position_upper,
                                   (samples, estimate.nv))]
    return np.unique(np.real(np.concatenate(values)))


def run(args: argparse.Namespace) -> int:
    periods = args.period or [0.001, 0.00125, 0.01]
    for period in periods:
        if not 0.0 < period < float("inf"):
            print(f"ptc check-rate: error: --period {period:g}: must be > 0 (s)", file=sys.stderr)
            return 2
    try:
        params = gain_params(args)
        scales = inertia_scales(ModelMismatch(args.mass_scale, args.rotor_inertia),
                                args.samples)
        limits = {period: zeta_limit(params, period, args.delay_ticks,
                                     (float(scales.min()), float(scales.max())))
                  for period in periods}
    except ValueError as error:
        print(f"ptc check-rate: error: {flag_error(error, args)}", file=sys.stderr)
        return 2
    print(f"k + theta = {params.k_plus_theta:g}, alpha = {params.alpha:g}, "
          f"T = {params.terminal_time_s:g} s, delay {args.delay_ticks} tick(s); M^-1 M_hat "
          f"eigenvalues {scales.min():.3f}..{scales.max():.3f}")
    for period, limit in limits.items():
        print(f"  {1.0 / period:7.1f} Hz ({period * 1e3:g} ms): zeta < {limit:.4f} "
              f"(mu1_max < {1.0 / (1.0 - limit) if limit < 1 else float('inf'):.2f})")
    print("  past that the clipped PD is unstable as sampled (Coriolis, friction and the "
          "disturbance left out)")
    if args.json:
        document = {"delay_ticks": args.delay_ticks,
                    "limits": [{"period_s": p, "rate_hz": 1.0 / p, "zeta_limit": z}
                               for p, z in limits.items()],
                    "inertia_scales": [float(scales.min()), float(scales.max())],
                    "params": {"terminal_time_s": params.terminal_time_s,
                               "k_plus_theta": params.k_plus_theta, "eta": params.eta,
                               "alpha": params.alpha}}
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
        print(f"result: {args.json}")
    return 0
