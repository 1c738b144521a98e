"""``shipcast replay``: filter and predict a recorded motion log, scored against the log's own future.

    shipcast replay LOG.csv --columns t=time,roll=ROLL,pitch=PITCH --units t=s,roll=deg,pitch=deg \\
        --estimator identified --fit-until 30min --score-from 30min --horizons 2s,5s,10s --out DIR

writes ``DIR/summary.json`` (``scores.prediction[H][channel].normalised_error`` and ``.coverage95``,
``scores.horizon_s[channel].empirical``, ``scores.consistency.nis``: the run's score layout; ``bad_samples``:
the samples not finite or implausible for their unit that were taken as dropouts, per channel, also printed
in one line where there were any; with ``--bad-samples refuse`` the first of them stops the replay instead),
``DIR/timeseries.npz`` and the error-curve figure; ``--json`` prints the summary.  ``--fit-until`` and ``--refit-every`` are shorthands for the
estimator's ``fit_until`` and ``refit_every`` parameters.  A bad log or option is one line on stderr,
exit status 2, and nothing is written.  ``--rerun FILE.rrd`` also writes a rerun recording, as ``run`` does.

A log written by ``shipcast run --export-log`` carries its columns and its run's set-up in its header, so
``--columns`` may be left out; with ``--truth-columns`` (alone: the header's truth columns) it is scored
against the truth by the runner's own scoring, on the run's own vessel, design point, sensors and scoring
window, so that ``report-kf`` reproduces the run's estimation and prediction scores:

    shipcast run dd963_sry_ss5_model --engine linear --duration 600s --export-log run.csv
    shipcast replay run.csv --estimator report-kf --truth-columns --out DIR
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ...conventions import horizon_label
from ...io.logs import LogError, parse_mapping, read_log, read_log_header
from ...io.resultset import check_writable_file
from ...io.series_names import replay_file_arrays
from ...io.results import result_summary, to_jsonable, write_result_timeseries, write_summary, write_timeseries
from ...testbench.replay.log_export import is_export_header, scenario_from_header, truth_data_from_log
from ...testbench.campaign.compare import comparison_to_dict
from ...testbench.replay.log_compare import compare_log, not_better_than, plan_fit
from ...testbench.replay.log_replay import horizons_on_clock, log_context
from ...testbench.run.samples import bad_sample_line
from ...units import parse_duration
from ..checks import parse_params
from ..progress import ProgressReporter

#: --horizons when neither the option nor an exported log's header gives them
DEFAULT_HORIZONS = "2s,5s,10s"
#: the baselines replayed beside the estimator (``--no-baselines`` skips them)
BASELINES = ("ar", "zero")
#: logs of at least this many samples show progress on stderr
PROGRESS_MIN_SAMPLES = 100_000


def register(sub) -> None:
    p = sub.add_parser("replay", help="filter and predict a recorded motion log, scored on its own future",
                       description=__doc__.splitlines()[0])
    p.add_argument("log", help="CSV or Parquet motion log")
    p.add_argument("--columns", default=None,
                   help="shipcast name=file column, with t for time (default: an exported log's header)")
    p.add_argument("--units", default=None, help="name=unit per column (default SI; t: s, ms, min, h, unix, utc)")
    p.add_argument("--frames", default=None, help="name=shipcast|ned per channel, *=ned for all")
    p.add_argument("--lever-arm", default=None, metavar="X,Y,Z", help="heave/sway sensor position, m, shipcast axes")
    p.add_argument("--truth-columns", nargs="?", const="header", default=None,
                   help="name=file column of truth to score against instead (alone: the exported log's truth "
                        "columns, scored by the runner's own scoring)")
    p.add_argument("--estimator", default="default", help="a registered name (default, identified, report-kf, ar, …), 'package.module:Class' or 'file.py:Class'")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE", help="an estimator parameter")
    p.add_argument("--fit-until", default=None, help="shorthand for --param fit_until=…")
    p.add_argument("--refit-every", default=None, help="shorthand for --param refit_every=…")
    p.add_argument("--inputs", default=None, metavar="NAME,…",
                   help="log channels that identified takes as exogenous inputs (a wave probe, a rudder): "
                        "regressors of its model, not forecast by it (with default: its identified component)")
    p.add_argument("--score-from", default=None, help="first forecast time scored (default: the first sample plus the longest fit window of the "
                        "estimator and the baselines: --fit-until, the AR's window_s)")
    p.add_argument("--noise", default=None, help="name=per-sample sensor-noise variance, SI² (for coverage95)")
    p.add_argument("--horizons", default=None,
                   help=f"scored horizons (default: an exported log's, else {DEFAULT_HORIZONS})")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--bad-samples", choices=("dropout", "refuse"), default="dropout",
                   help="a non-finite or implausible sample: a counted dropout (default) or a refusal")
    p.add_argument("--out", default=None, help="output folder (default out/replay-<log name>)")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also write a rerun recording")
    p.add_argument("--no-baselines", action="store_true",
                   help=f"do not replay the baselines ({', '.join(BASELINES)}) beside the estimator")
    p.add_argument("--json", action="store_true", help="print summary.json to stdout")
    p.add_argument("--no-figures", action="store_true")
    p.set_defaults(func=_run)


def with_inputs(kind: str, params: dict, inputs: str) -> dict:
    """``params`` with ``inputs`` ("wave,rudder") given to ``identified`` (or the default's identified component)."""
    names = [c.strip() for c in inputs.split(",") if c.strip()]
    if not names:
        raise ValueError(f"--inputs: give at least one channel name, got {inputs!r}")
    out = dict(params)
    if kind == "default":
        cp = dict(out.get("component_params", {}))
        cp["identified"] = dict(cp.get("identified", {}), inputs=names)
        out["component_params"] = cp
    elif kind == "identified":
        out["inputs"] = names
    else:
        raise ValueError(f"--inputs is for identified or default, not {kind!r}")
    return out


def _run(args) -> int:
    params = parse_params(args.param)
    if args.fit_until is not None:
        fit_until = parse_duration(args.fit_until, name="--fit-until")
        if args.estimator == "default":  # the combination's identified component is the one that fits first
            params.setdefault("component_params", {}).setdefault("identified", {})["fit_until"] = fit_until
        else:
            params["fit_until"] = fit_until
    if args.refit_every is not None:
        params["refit_every"] = parse_duration(args.refit_every, name="--refit-every")
    if args.inputs is not None:
        params = with_inputs(args.estimator, params, args.inputs)
    if args.rerun:
        check_writable_file(args.rerun, name="--rerun")
    header = read_log_header(args.log)
    exported = is_export_header(header)
    columns = args.columns if args.columns is not None else (header.get("columns") if exported else None)
    if columns is None:
        raise LogError(f"{args.log}: --columns is needed (the log has no shipcast export header to take them from)")
    truth_cols = args.truth_columns
    if truth_cols == "header":
        truth_cols = header.get("truth_columns") if exported else None
        if not truth_cols:
            raise LogError(f"{args.log}: --truth-columns without a mapping takes the header's 'truth_columns', "
                           "which this log has none of; give name=column,…")
    lever = None
    if args.lever_arm:
        lever = [float(v) for v in args.lever_arm.split(",")]
    log = read_log(args.log, columns=columns, units=args.units, frames=args.frames, lever_arm_m=lever,
                   truth_columns=truth_cols)
    out = Path(args.out) if args.out else Path("out") / f"replay-{Path(args.log).stem}"
    if truth_cols and exported:
        return _run_scored_as_run(args, log, header, params, out)
    if args.estimator == "report-kf":  # its model needs a vessel and a design point: only an exported header has them
        scenario_from_header(header, path=args.log)  # a header that cannot give them: the key it lacks
        raise LogError(f"{args.log}: --estimator report-kf on an exported log is scored with --truth-columns "
                       "(the runner's scoring); without truth use an estimator that needs no vessel model "
                       "(identified, ar, …)")
    horizons, moved = horizons_on_clock(log, _horizons(args.horizons or DEFAULT_HORIZONS))
    if moved:
        print(f"shipcast replay: {moved}", file=sys.stderr)
    noise = {k: float(v) for k, v in parse_mapping(args.noise, name="--noise").items()}
    score_from = parse_duration(args.score_from, name="--score-from") if args.score_from is not None else None
    baselines = [] if args.no_baselines else [b for b in BASELINES if b != args.estimator]
    plan = plan_fit(log, [args.estimator, *baselines], params={args.estimator: params}, score_from_s=score_from)
    if plan.note:
        print(f"shipcast replay: {plan.note}", file=sys.stderr)
    params = plan.params[args.estimator]
    ctx = log_context(log, noise_variance=noise, params=params)
    reporter = ProgressReporter(prefix="shipcast replay") if log.t.size >= PROGRESS_MIN_SAMPLES else None
    try:
        comp = compare_log(log, [args.estimator, *baselines], horizons_s=horizons, score_from_s=plan.score_from_s,
                           rng_seed=args.seed, params=plan.params, ctx=ctx,
                           truth_columns=bool(truth_cols), keep=[args.estimator], progress=reporter,
                           bad_samples=args.bad_samples)
    finally:
        if reporter is not None:
            reporter.close()
    res = comp.results[args.estimator]
    summary = {"command": "replay", "log": res.meta, "estimator": {"spec": args.estimator, "name": res.info.name,
                                                                    "version": res.info.version, "params": params},
               "horizons_s": horizons.tolist(), "clock": dict(res.clock), "bad_samples": dict(res.bad_samples),
               "scores": res.to_dict()}
    if baselines:
        summary["baselines"] = comparison_to_dict([comp], key="logs")["logs"][comp.name] | {
            "not_better_than_zero": {horizon_label(h): cs for h, cs in
                                     not_better_than(comp, args.estimator, "zero").items()} if "zero" in baselines
            else {}}
    arrays, extra = replay_file_arrays(res)
    write_timeseries(out, arrays, extra=extra)
    if not args.no_figures:
        from ...viz.prediction_figs import plot_prediction_curves  # matplotlib only when figures are asked for
        plot_prediction_curves([res.prediction_curve()], title=f"replay {Path(args.log).name}: {res.info.name}",
                               path=out / "prediction_error.png")
    write_summary(out, summary)
    if args.rerun:
        from ...viz.recording import write_recording  # rerun only when a recording is asked for

        view = SimpleNamespace(store=res.recording_store(), dofs=res.channels,
                               horizons=tuple(float(h) for h in horizons),
                               scenario=SimpleNamespace(name=f"replay-{Path(args.log).stem}"))
        write_recording(view, args.rerun)
    if args.json:
        print(json.dumps(to_jsonable(summary), indent=2))
    else:
        for h, per in res.scores.prediction.items():
            print(f"{horizon_label(h):>6}: " + "  ".join(
                f"{c} err {v.normalised_error:.3f} cov95 {'-' if v.coverage95 is None else format(v.coverage95, '.3f')}"
                for c, v in per.items()))
        at = ", ".join(f"{c} {v.empirical:.2f} s" for c, v in res.scores.horizon.items())
        print(f"horizon where the error reaches 25 % of the motion: {at}; wrote {out}", file=sys.stdout)
        if res.bad_samples.get("dropouts"):
            print(bad_sample_line(res.bad_samples))
        if baselines:
            print(baseline_table(comp, args.estimator))
    return 0


def baseline_table(comp, name: str) -> str:
    """The replayed estimator's normalised errors beside the baselines', one row each, with its paired
    difference to ``zero`` (± SE) and a ``!`` at every horizon and channel where it is not significantly better
    than ``zero`` (difference not below −2 SE)."""
    hs = list(comp.rows[name].prediction)
    cols = [(h, c) for h in hs for c in comp.channels]
    w = max(len(n) for n in comp.rows) + 2
    head = " " * w + "".join(f"{c + ' ' + horizon_label(h):>22}" for h, c in cols)
    lines = ["normalised prediction error (RMS error / RMS of the target), beside the baselines:", head]
    flagged = not_better_than(comp, name, "zero") if "zero" in comp.rows and name != "zero" else {}
    for row_name, row in comp.rows.items():
        cells = []
        for h, c in cols:
            v = row.prediction.get(h, {}).get(c, float("nan"))
            txt = f"{v:.3f}"
            if row_name == name and "zero" in comp.paired.get(name, {}):
                p = comp.paired[name]["zero"]["prediction"].get(h, {}).get(c)
                txt = (f"{v:.3f} ({p.diff:+.3f}±{p.se:.3f})" if p is not None else txt) \
                    + ("!" if c in flagged.get(h, []) else " ")
            cells.append(f"{txt:>22}")
        lines.append(f"{row_name:<{w}}" + "".join(cells))
    if flagged:
        where = ", ".join(f"{c} {horizon_label(h)}" for h, cs in flagged.items() for c in cs)
        lines.append(f"! {name} is not significantly better than zero (paired difference ≥ −2 SE) at: {where}")
    elif "zero" in comp.rows and name != "zero":
        lines.append(f"{name} beats zero by more than 2 paired SE at every horizon and channel "
                     "(in brackets: its difference to zero ± SE)")
    return "\n".join(lines)


def _horizons(text: str) -> np.ndarray:
    return np.array([parse_duration(h, name="--horizons") for h in text.split(",") if h.strip()])


def _run_scored_as_run(args, log, header: dict, params: dict, out: Path) -> int:
    """An exported log with truth columns: rebuild the run (:mod:`shipcast.testbench.replay.log_export`) and score
    it with the runner's own scoring (``run_scenario(scn, truth=…)``); the same outputs as ``run``."""
    from ...testbench.run.runner import run_scenario  # the runner's imports only on this path

    scn = scenario_from_header(header, path=args.log)
    if args.horizons is not None:
        scn = replace(scn, predictor=replace(scn.predictor, horizons_s=tuple(float(h) for h in _horizons(args.horizons))))
    if args.score_from is not None:
        scn = replace(scn, scoring=replace(scn.scoring, skip_s=parse_duration(args.score_from, name="--score-from")))
    td = truth_data_from_log(scn, t=log.t, channels=log.channels, truth=log.truth, path=args.log)
    same = args.estimator == scn.estimator.kind and not params  # the run's own estimator, with its params
    engine = header.get("engine") if header.get("engine") in ("mujoco", "linear") else "mujoco"
    result = run_scenario(scn, engine=engine, truth=td, estimator=None if same else args.estimator,
                          estimator_params=None if same else params)
    result.meta["replay"] = {"log": log.meta, "estimator": args.estimator, "params": params,
                             "target": "truth columns, the runner's scoring"}
    write_result_timeseries(out, result, provenance={"config_hash": scn.config_hash(), "seed": scn.truth.seed})
    if not args.no_figures:
        from ...viz.figures import write_figures  # matplotlib only when figures are asked for

        write_figures(result, out)
    summary = {"command": "replay"} | result_summary(result)
    write_summary(out, summary)
    if args.rerun:
        from ...viz.recording import write_recording

        write_recording(result, args.rerun)
    if args.json:
        print(json.dumps(to_jsonable(summary), indent=2))
    else:
        from ..runs.run import _table

        print(_table(result))
        print(f"wrote {out}")
    return 0
