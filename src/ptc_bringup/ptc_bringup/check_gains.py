"""``ptc check-gains``: are the law's gains covered by Theorem 1's conditions (23)-(24)?

Estimates lambda_M of (25) by sampling the joint space inside the limits (the plant with the
given mismatch against the controller's exact estimate), then reports whether some rho > 0
and some split of k + theta make (23) and (24) hold, the smallest k + theta for which they
can, the rho that attains it, and the margins (``ptc_controller.gain_conditions``).
lambda_M is a sampled estimate (the true minimum can only be lower), and (23)-(24) are
sufficient conditions, not necessary ones.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from ptc_bringup.scenario_args import add_gain_arguments, flag_error, gain_params
from ptc_controller.gain_conditions import check_gains, estimate_lambda_m
from ptc_msgs_util.arm_model import ArmModel, ModelMismatch


def add_arguments(parser: argparse.ArgumentParser) -> None:
    law = parser.add_argument_group("law (the controller's defaults: the paper's Sec. 6)")
    add_gain_arguments(law)
    mismatch = parser.add_argument_group("the estimate's mismatch (the plant differs by)")
    mismatch.add_argument("--mass-scale", type=float, default=1.0,
                          help="plant link masses and inertias x this")
    mismatch.add_argument("--rotor-inertia", type=float, default=0.0, metavar="KG_M2",
                          help="rotor inertia the plant has and the estimate lacks")
    mismatch.add_argument("--payload-kg", type=float, default=0.0,
                          help="a mass at the gripper the estimate lacks")
    sampling = parser.add_argument_group("sampling of (25)")
    sampling.add_argument("--samples", type=int, default=2000,
                          help="configurations drawn inside the joint limits (default "
                               "%(default)s)")
    sampling.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--json", metavar="FILE", help="write the result as JSON")


def run(args: argparse.Namespace) -> int:
    try:
        params = gain_params(args)
        estimate = ArmModel()
        plant = estimate.with_mismatch(ModelMismatch(args.mass_scale, args.rotor_inertia))
        if args.payload_kg:
            plant = plant.with_payload(args.payload_kg)
        sampled = estimate_lambda_m(plant, estimate, args.samples, args.seed)
        result = check_gains(params, sampled.lambda_m)
    except ValueError as error:
        print(f"ptc check-gains: error: {flag_error(error, args)}", file=sys.stderr)
        return 2
    print(f"lambda_M (25) = {sampled.lambda_m:.6f}: sampled over {sampled.samples} "
          f"configurations inside the joint limits (seed {sampled.seed}; the true minimum can "
          "only be lower)")
    print(f"k + theta = {params.k_plus_theta:g}, alpha = {params.alpha:g}, "
          f"T = {params.terminal_time_s:g} s, eta = {params.eta:g} (> 0: all (23)-(24) ask)")
    verdict = "hold" if result.conditions_hold else "cannot hold"
    if sampled.lambda_m <= 0.0:
        print(f"(23)-(24) cannot hold for any gains: lambda_M <= 0, the symmetric part of "
              f"M^-1 M_hat is not positive definite at q = "
              f"{[round(x, 3) for x in sampled.q_at_min]} (the mismatch is beyond the proof's "
              "step (28); Theorem 1 says nothing about it)")
    else:
        print(f"(23)-(24) {verdict} for these gains: they can for k + theta > "
              f"{result.min_k_plus_theta:.4f}, with k = {result.k:.4f} and rho = "
              f"{result.rho:.6f} at that bound")
    if result.rho_range:
        low, high = result.rho_range
        print(f"  here: k = {result.k:.4f}, theta = {result.theta:.4f}, any rho in "
              f"({low:.6f}, {high:.6f}]")
    if sampled.lambda_m > 0.0:
        print(f"  margins: (23) {result.margin_23:+.6f} (> 0 needed), (24) "
              f"{result.margin_24:+.6f} (>= 0 needed)")
    print("  (23)-(24) are sufficient, not necessary: gains below the bound may still converge")
    if args.json:
        finite = {key: (value if not isinstance(value, float) or math.isfinite(value)
                        else None) for key, value in result.to_dict().items()}
        document = {**finite, "lambda_M": result.lambda_m,
                    "samples": sampled.samples, "seed": sampled.seed,
                    "q_at_lambda_min": sampled.q_at_min,
                    "params": {"terminal_time_s": params.terminal_time_s,
                               "k_plus_theta": params.k_plus_theta, "eta": params.eta,
                               "alpha": params.alpha},
                    "mismatch": {"mass_scale": args.mass_scale,
                                 "rotor_inertia_kg_m2": args.rotor_inertia,
                                 "payload_kg": args.payload_kg},
                    "notes": ["lambda_M is a sampled estimate: the true minimum can only be "
                              "lower", "(23)-(24) are sufficient, not necessary"]}
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
        print(f"result: {args.json}")
    return 0
