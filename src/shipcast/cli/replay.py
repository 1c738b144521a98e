"""``shipcast replay``: filter and predict a recorded motion log, scored against the log's own future.

    shipcast replay LOG.csv --columns t=time,roll=ROLL,pitch=PITCH --units t=s,roll=deg,pitch=deg \\
        --estimator identified --fit-until 30min --score-from 30min --horizons 2s,5s,10s --out DIR

writes ``DIR/summary.json`` (``scores.prediction[H][channel].normalised_error`` and ``.coverage95``,
``scores.horizon_at_25_s``, ``scores.estimation.nis_mean``), ``DIR/timeseries.npz`` and the error-curve
figure; ``--json`` prints the summary.  ``--fit-until`` and ``--refit-every`` are shorthands for the
estimator's ``fit_until`` and ``refit_every`` parameters.  A bad log or option is one line on stderr,
exit status 2, and nothing is written.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..estimation import registry
from ..io.logs import parse_mapping, read_log
from ..io.results import to_jsonable, write_summary, write_timeseries
from ..testbench.replay import log_context, replay_log
from ..units import parse_duration
from .stream import _value


def register(sub) -> None:
    p = sub.add_parser("replay", help="filter and predict a recorded motion log, scored on its own future",
                       description=__doc__.splitlines()[0])
    p.add_argument("log", help="CSV or Parquet motion log")
    p.add_argument("--columns", required=True, help="shipcast name=file column, with t for time")
    p.add_argument("--units", default=None, help="name=unit per column (default SI; t: s, ms, min, h, unix, utc)")
    p.add_argument("--frames", default=None, help="name=shipcast|ned per channel, *=ned for all")
    p.add_argument("--lever-arm", default=None, metavar="X,Y,Z", help="heave/sway sensor position, m, shipcast axes")
    p.add_argument("--truth-columns", default=None, help="name=file column of truth to score against instead")
    p.add_argument("--estimator", default="identified", help="a registered name (identified, report-kf, ar, …), 'package.module:Class' or 'file.py:Class'")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE", help="an estimator parameter")
    p.add_argument("--fit-until", default=None, help="shorthand for --param fit_until=…")
    p.add_argument("--refit-every", default=None, help="shorthand for --param refit_every=…")
    p.add_argument("--score-from", default=None, help="first forecast time scored (default: --fit-until, else 0)")
    p.add_argument("--noise", default=None, help="name=per-sample sensor-noise variance, SI² (for coverage95)")
    p.add_argument("--horizons", default="2s,5s,10s")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="output folder (default out/replay-<log name>)")
    p.add_argument("--json", action="store_true", help="print summary.json to stdout")
    p.add_argument("--no-figures", action="store_true")
    p.set_defaults(func=_run)


def _run(args) -> int:
    params = {}
    for item in args.param:
        k, sep, v = item.partition("=")
        if not sep:
            raise ValueError(f"--param {item!r} is not KEY=VALUE")
        params[k.strip()] = _value(v.strip())
    if args.fit_until is not None:
        params["fit_until"] = parse_duration(args.fit_until, name="--fit-until")
    if args.refit_every is not None:
        params["refit_every"] = parse_duration(args.refit_every, name="--refit-every")
    horizons = np.array([parse_duration(h, name="--horizons") for h in args.horizons.split(",") if h.strip()])
    lever = None
    if args.lever_arm:
        lever = [float(v) for v in args.lever_arm.split(",")]
    log = read_log(args.log, columns=args.columns, units=args.units, frames=args.frames, lever_arm_m=lever,
                   truth_columns=args.truth_columns)
    noise = {k: float(v) for k, v in parse_mapping(args.noise, name="--noise").items()}
    if args.score_from is not None:
        score_from = parse_duration(args.score_from, name="--score-from")
    else:
        default_fit = 1800.0 if args.estimator == "identified" else 0.0  # IdentifiedEstimator's default
        score_from = float(log.t[0]) + parse_duration(params.get("fit_until", default_fit), name="fit_until")
    est = registry.load(args.estimator, params)
    ctx = log_context(log, noise_variance=noise, params=params)
    res = replay_log(log, est, horizons_s=horizons, score_from_s=score_from, ctx=ctx,
                     truth_columns=bool(args.truth_columns), rng=np.random.default_rng(args.seed))
    summary = {"command": "replay", "log": res.meta, "estimator": {"spec": args.estimator, "name": res.info.name,
                                                                    "version": res.info.version, "params": params},
               "horizons_s": horizons.tolist(), "scores": res.scores}
    out = Path(args.out) if args.out else Path("out") / f"replay-{Path(args.log).stem}"
    arrays, extra = res.timeseries()
    write_timeseries(out, arrays, extra=extra)
    if not args.no_figures:
        from ..viz.prediction_figs import plot_prediction_curves  # matplotlib only when figures are asked for
        plot_prediction_curves([res.prediction_curve()], title=f"replay {Path(args.log).name}: {res.info.name}",
                               path=out / "prediction_error.png")
    write_summary(out, summary)
    if args.json:
        print(json.dumps(to_jsonable(summary), indent=2))
    else:
        for h, per in res.scores["prediction"].items():
            print(f"{h:>6}: " + "  ".join(f"{c} err {v['normalised_error']:.3f} cov95 "
                                          f"{'-' if v['coverage95'] is None else format(v['coverage95'], '.3f')}"
                                          for c, v in per.items()))
        print(f"horizon at 25 %: {res.scores['horizon_at_25_s']}; wrote {out}", file=sys.stdout)
    return 0
