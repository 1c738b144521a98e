"""``shipcast predict``: RMS prediction error against horizon and the horizon at a threshold (chapter 5).

Curves are normalised by the RMS motion. "perfect": known state, P(0) = 0 (eq 80a);
"kalman": the filter's estimate, P(0) = P (eq 80b). With ``--truth-*`` parameters the design
model predicts a different truth (eqs 81–86): "perfect" then knows the truth's state
(Figs 5.12–5.14) and "kalman" starts from the mismatched filter's estimate.

``--json`` prints exactly ``{"horizon_s": {"perfect": {output: s}, "kalman": {output: s}},
"tau_s": [...], "curve": {"perfect": {output: [...]}, "kalman": {output: [...]}}}`` (SI; a
horizon beyond the grid is null).
"""

from __future__ import annotations

import json
import math

import numpy as np

from ...estimation import ContinuousFilter, mismatch_prediction_curve, prediction_error_curve
from ...units import parse_duration, parse_quantity
from ...conventions import ShipcastError
from ..checks import check_range
from .filter import _MOTIONS, add_filter_args, filter_setup_from_args, one_line_errors, sensitivity
from ..help import HelpFormatter, description_of

#: bounds of the horizon grid: the longest horizon (the scenarios' tmax cap), the finest step and the most
#: points (each point is an n×n matrix exponential and covariance)
MAX_TMAX_S = 600.0
MIN_DTAU_S = 1e-3
MAX_HORIZON_POINTS = 100_000


def _nan_to_none(d: dict) -> dict:
    return {k: (None if (isinstance(v, float) and not math.isfinite(v)) else v) for k, v in d.items()}


def _run(args) -> int:
    setup = filter_setup_from_args(args)
    threshold = parse_quantity(args.threshold, "dimensionless", name="--threshold")
    if not 0 < threshold:
        raise ValueError(f"--threshold must be > 0 (fraction of the RMS motion), got {args.threshold!r}")
    tmax = check_range(parse_duration(args.tmax, name="--tmax"), name="--tmax", raw=args.tmax, lo=0.0,
                       hi=MAX_TMAX_S, unit="s", lo_open=True)
    dtau = check_range(parse_duration(args.dtau, name="--dtau"), name="--dtau", raw=args.dtau, lo=MIN_DTAU_S,
                       hi=tmax, unit="s")
    if tmax / dtau > MAX_HORIZON_POINTS:
        raise ShipcastError(f"--tmax/--dtau: {args.tmax!r}/{args.dtau!r} is a grid of {tmax / dtau:.0f} horizons; "
                            f"at most {MAX_HORIZON_POINTS} (raise --dtau)")
    tau = np.linspace(0.0, tmax, int(round(tmax / dtau)) + 1)
    outputs = tuple(nm for nm in _MOTIONS if nm in setup.model.output_names)
    P0 = setup.filt.P if isinstance(setup.filt, ContinuousFilter) else setup.filt.P_post
    exact = {
        "perfect": prediction_error_curve(setup.model, tau=tau, outputs=outputs),
        "kalman": prediction_error_curve(setup.model, tau=tau, outputs=outputs, P0=P0),
    }
    if setup.mismatched and setup.truth is not setup.model:
        # the design model predicts a different truth (eqs 81-86): "perfect" knows the truth's state,
        # "kalman" starts from the mismatched filter's estimate (joint stationary covariance)
        sens = sensitivity(setup)
        n_t = setup.truth.n_states
        J = sens.joint  # order [x_truth; x_hat]; the predictor starts from x_hat
        joint0 = np.block([[J[n_t:, n_t:], J[n_t:, :n_t]], [J[:n_t, n_t:], J[:n_t, :n_t]]])
        curves = {
            "perfect": mismatch_prediction_curve(truth=setup.truth, predictor=setup.model, tau=tau, outputs=outputs),
            "kalman": mismatch_prediction_curve(truth=setup.truth, predictor=setup.model, tau=tau, outputs=outputs,
                                                joint0=joint0),
        }
    else:
        curves = exact
    horizons = {k: _nan_to_none(c.horizon(threshold)) for k, c in curves.items()}
    if args.json:  # exactly the schema of issue 3 (a horizon beyond the grid is null)
        print(json.dumps({
            "horizon_s": horizons, "tau_s": tau.tolist(),
            "curve": {k: {nm: c.ratio[:, j].tolist() for j, nm in enumerate(c.outputs)} for k, c in curves.items()},
        }))
        return 0
    if curves is not exact:
        print(f"shipcast predict: predictor designed at {setup.params} evaluated against truth {setup.truth_params}")
        own = prediction_error_curve(setup.truth, tau=tau, outputs=outputs)  # the truth's own predictor, for reference
        horizons["perfect, truth's own model"] = _nan_to_none(own.horizon(threshold))
    print(f"shipcast predict: {args.group}, horizon where RMS error reaches {100 * threshold:g} % of RMS motion "
          f"(grid 0..{tmax:g} s, step {dtau:g} s; '-' = beyond the grid)")
    print(f"  {'':<28s}" + "".join(f"{nm:>9s}" for nm in outputs))
    for k, h in horizons.items():
        print(f"  {k:<28s}" + "".join(f"{'-' if h[nm] is None else f'{h[nm]:.2f} s':>9s}" for nm in outputs))
    print("  ratio at 2, 5, 10 s (perfect / kalman):")
    for t in (2.0, 5.0, 10.0):
        if t <= tmax:
            i = int(np.argmin(np.abs(tau - t)))
            cells = "".join(f"{curves['perfect'].ratio[i, j]:5.2f}/{curves['kalman'].ratio[i, j]:4.2f}"
                            for j in range(len(outputs)))
            print(f"  {t:>5.1f} s{'':<22s}{cells}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("predict", help="prediction error against horizon; horizon at a threshold",
                       description=description_of(__doc__), formatter_class=HelpFormatter)
    add_filter_args(p)
    p.add_argument("--threshold", default="0.25", help="RMS error / RMS motion defining the horizon")
    p.add_argument("--tmax", default="30s", help=f"longest horizon, e.g. 30s (at most {MAX_TMAX_S:g} s)")
    p.add_argument("--dtau", default="0.05s", help=f"horizon grid step (at least {MIN_DTAU_S:g} s)")
    p.add_argument("--json", action="store_true", help="one JSON object, SI units (schema in the description)")
    one_line_errors(p)
    p.set_defaults(func=_run)
