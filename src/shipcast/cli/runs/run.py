"""Run a validation scenario: MuJoCo truth, sensors, Kalman filter, predictor and scores.

shipcast run [SCENARIO] [--out DIR] [--rerun FILE.rrd] [--video FILE.mp4] [--export-log FILE.csv] [--json]
runs one scenario (a TOML file, or the name of a shipped one in bench/scenarios; default: the DD-963
sway-roll-yaw sea-state-5 case, model-consistent) through truth, filter, predictor and scores.
``--export-log`` also writes the sensor stream, truth and set-up as a log ``shipcast replay`` reads back.

Output: DIR (default out/<scenario name>) is a link to the run's own folder DIR.runs/<run id>/, which
holds summary.json, timeseries.npz (with the arrays config_hash and seed, equal to the summary's) and the
PNG figures.  The link is swapped in one atomic step when the run is complete, so DIR always shows one
complete result set; a second run to the same DIR is refused while one is writing.  Before simulating, the
run checks the output paths can be written and the memory it needs fits --memory-budget.

Progress: a bar on a terminal, a line every 10 % otherwise.  Ctrl-C writes what was done as a result
marked partial ("partial": true and the reason in summary.json) and exits with status 130; it becomes
DIR when there is no complete result yet, and DIR.partial otherwise (the last complete result stays).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from ...conventions import ShipcastError
from ..help import HelpFormatter, description_of
from ..progress import ProgressReporter

# Headless rendering: mujoco reads MUJOCO_GL when it is first imported, so choose EGL before
# anything imports it (a user's own MUJOCO_GL wins).
os.environ.setdefault("MUJOCO_GL", "egl")

#: the longest video, s of sea time (about 6.8 MB of memory per second of video was kept in memory before
#: frames were streamed; 600 s at the pose rate is 6000 frames, minutes of rendering)
MAX_VIDEO_SECONDS = 600.0
#: environment variable with the default of --memory-budget
MEMORY_BUDGET_ENV = "SHIPCAST_MEMORY_BUDGET"
DEFAULT_MEMORY_BUDGET = "4GB"


def register(subparsers) -> None:
    p = subparsers.add_parser("run", help="run a validation scenario: truth, filter, predictor, scores",
                              description=description_of(__doc__), formatter_class=HelpFormatter)
    p.add_argument("scenario", nargs="?", default=None,
                   help="scenario TOML file or shipped name (default: dd963_sry_ss5_model)")
    p.add_argument("--out", default=None, help="result set: a link to this run's folder (default: out/<scenario name>)")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also write a rerun recording")
    p.add_argument("--export-log", default=None, metavar="FILE.csv",
                   help="also write the run's sensor stream as a motion log that `shipcast replay` reads: 17 "
                        "significant digits, the design point and the estimator's set-up in the header, the truth "
                        "in truth.* columns (read only with --truth-columns)")
    p.add_argument("--video", default=None, metavar="FILE.mp4", help="also render an MP4 video (headless, EGL)")
    p.add_argument("--video-seconds", default="60s",
                   help=f"sea time in the video from the scoring start (0 < T ≤ {MAX_VIDEO_SECONDS:g} s)")
    p.add_argument("--json", action="store_true", help="print summary.json to stdout instead of the table")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--engine", choices=("mujoco", "linear"), default="mujoco",
                   help="truth engine: the MuJoCo simulator, or exact samples of the linear model "
                        "(a pipeline self-check, model-consistent scenarios only)")
    p.add_argument("--duration", default=None, help="override the truth duration, e.g. 600s (at most 24 h)")
    p.add_argument("--seed", default=None, help="override the truth seed (an integer ≥ 0)")
    p.add_argument("--estimator", default=None, metavar="KIND",
                   help="the estimator to score instead of the scenario's [estimator] kind: a built-in name "
                        "(report-kf, oracle, ...) or a plugin 'module:Class' (its params: the scenario's "
                        "[estimator] params)")
    p.add_argument("--memory-budget", default=os.environ.get(MEMORY_BUDGET_ENV, DEFAULT_MEMORY_BUDGET),
                   help=f"refuse a run estimated to need more memory, e.g. 2GB (env {MEMORY_BUDGET_ENV})")
    p.add_argument("--keep", type=int, default=3, help="run folders kept in DIR.runs (older ones are deleted)")
    p.set_defaults(func=main)


def _number(v) -> bool:
    """A finite score (an estimator without σ leaves its ratios None, or NaN in memory)."""
    return v is not None and math.isfinite(v)


def _table(result) -> str:
    s = {} if result.scores is None else result.scores.to_dict()
    dofs = [d for d in result.dofs if d in s.get("estimation", {})]
    desc = result.scenario.description.strip()
    lines = [f"scenario {result.scenario.name}" + (f": {desc}" if desc else "")]
    if result.partial:
        lines.append(f"PARTIAL RESULT: {result.partial_reason}")
    for f in result.meta.get("motion_check") or ():
        lines.append(f"IMPLAUSIBLE TRUTH: {f['message']}")
    if not dofs:
        return "\n".join(lines)
    # a motion the filter model holds still at this heading (σ exactly 0: a symmetric hull's pitch in beam seas)
    # has no ratio; it does not make the table fall back to RMS errors for the others
    still = [d for d in dofs if s["estimation"][d].get("sigma") == 0.0 and not _number(s["estimation"][d].get("ratio"))]
    for d in still:
        lines.append(f"{d}: not excited in the filter model at this heading (σ 0; truth RMS "
                     f"{s['estimation'][d]['truth_rms']:.3g}): its errors are against the RMS motion")
    # errors against the estimator's own σ; where it gives none, against the RMS motion (its RMS errors)
    has_sigma = all(_number(s["estimation"][d].get("ratio")) for d in dofs if d not in still)
    pred_key = "ratio" if has_sigma else "normalised_error"
    if not has_sigma:
        lines.append("the estimator gives no σ: its RMS errors / the RMS motion")
    hdr = (["", "est err/σ" if has_sigma else "est err/RMS"]
           + [f"pred {h} err/{'bound' if has_sigma else 'RMS'}" for h in s.get("prediction", {})] + ["horizon 25 % (s)"])
    lines.append("  ".join(f"{h:>18}" for h in hdr))
    for d in dofs:
        e = s["estimation"][d]
        sig = has_sigma and d not in still
        est = e["ratio"] if sig else e["rms_error"] / e["truth_rms"]
        row = [d, f"{est:.3f}"]
        key = pred_key if sig else "normalised_error"
        row += [f"{s['prediction'][h][d][key]:.3f}" if d in s["prediction"][h] else "-"
                for h in s.get("prediction", {})]
        hz = s["horizon_s"][d]["empirical"]
        row.append("∞" if math.isinf(hz) else f"{hz:.2f}")
        lines.append("  ".join(f"{c:>18}" for c in row))
    c = s.get("consistency", {})
    for k in ("nees", "nis"):
        if k in c:
            v = c[k]
            lines.append(f"{k.upper()} mean {v['mean']:.3f} (dof {v['dof']:.0f}), 95 % band of the mean "
                         f"[{v['band'][0]:.3f}, {v['band'][1]:.3f}] -> {'in band' if v['in_band'] else 'OUT OF BAND'}")
    if "deck" in s:
        d = s["deck"]
        lines.append(f"landing window (|deck| < {d['threshold_m']:g} m for {d['window_s']:g} s, flag safe where "
                     f"|prediction| + {d['margin_sigma']:g} sigma is under it): right {100 * d['accuracy']:.1f} % "
                     f"of the time, false 'safe' {100 * d['false_safe']:.1f} %, called safe "
                     f"{100 * d['predicted_safe_rate']:.1f} % (truly safe {100 * d['true_safe_rate']:.1f} %)")
        if "by_margin" in d:
            lines.append("  by margin: " + "; ".join(f"{k} sigma: false 'safe' {100 * v['false_safe']:.1f} %, "
                                                     f"called safe {100 * v['predicted_safe_rate']:.1f} %"
                                                     for k, v in d["by_margin"].items()))
    rtf = result.meta.get("real_time_factor")
    if rtf:
        lines.append(f"real-time factor {rtf:.0f}x")
    return "\n".join(lines)


def _simulate(scn, engine: str, progress, estimator=None, sink=None):
    """(Result, interrupted): the run; a Ctrl-C anywhere (the truth reports progress and keeps what it
    simulated from inside its stepping loop) gives the partial Result.  ``sink``: where its series go."""
    from ...testbench.run.runner import Interrupted, run_scenario

    try:
        result = run_scenario(scn, engine=engine, progress=progress, estimator=estimator,
                              estimator_params=dict(scn.estimator.params) if estimator else None, sink=sink)
    except Interrupted as exc:
        result = exc.result
        return result, True
    return result, False


def main(args: argparse.Namespace) -> int:
    from ...io.resultset import ResultSet, check_writable_file
    from ...io.results import result_summary, to_jsonable, write_result_timeseries, write_summary
    from ...io.spool import SPOOL_NAME, NpySpool, npz_store
    from ...testbench.scenario.resources import disk_estimate_bytes, memory_estimate_bytes
    from ...testbench.scenario.overrides import with_overrides
    from ...testbench.scenario.schema import default_scenario_path, load_scenario
    from ...units import format_bytes, parse_bytes, parse_duration

    scn = load_scenario(args.scenario or default_scenario_path())
    scn = with_overrides(scn, duration=args.duration, seed=args.seed)
    video_s = parse_duration(args.video_seconds, name="--video-seconds")
    if not 0 < video_s <= MAX_VIDEO_SECONDS:
        raise ShipcastError(f"--video-seconds: {args.video_seconds!r} must be > 0 s and ≤ {MAX_VIDEO_SECONDS:g} s")
    budget = parse_bytes(args.memory_budget, name="--memory-budget")
    need = memory_estimate_bytes(scn, engine=args.engine)
    if need > budget:
        raise ShipcastError(f"{scn.source}: this run would need about {format_bytes(need)} of memory, over the budget "
                            f"of {format_bytes(budget)} (--memory-budget or {MEMORY_BUDGET_ENV}); shorten "
                            "[truth] duration or raise the budget")
    if args.out is not None and not args.out.strip():
        raise ShipcastError("--out: empty path; give a folder name")
    out = Path(args.out) if args.out is not None else Path("out") / scn.name
    if args.keep < 1:
        raise ShipcastError(f"--keep: {args.keep} must be ≥ 1")
    rs = ResultSet(out, config_hash=scn.config_hash(), seed=scn.truth.seed,
                   need_bytes=disk_estimate_bytes(scn), keep=args.keep)
    with rs:  # writability probe and lock, before anything is simulated
        if args.rerun:
            check_writable_file(args.rerun, name="--rerun")
        if args.video:
            check_writable_file(args.video, name="--video")
        if args.export_log:
            if Path(args.export_log).suffix.lower() in (".parquet", ".pq"):
                raise ShipcastError(f"--export-log {args.export_log}: the exported log is CSV; name it FILE.csv")
            check_writable_file(args.export_log, name="--export-log", need_bytes=export_log_bytes(scn))
        reporter = ProgressReporter()
        # the series go to disk as they are made (memory independent of the duration), and are read back from
        # timeseries.npz once it is written; the spool folder lives inside the run's incoming folder
        spool = NpySpool(rs.path / SPOOL_NAME, n_rows=int(round(scn.truth.duration_s / scn.sensors.period_s)))
        try:
            try:
                result, interrupted = _simulate(scn, args.engine, reporter, estimator=args.estimator, sink=spool)
            finally:
                reporter.close()
            prov = {"config_hash": scn.config_hash(), "seed": scn.truth.seed}
            ts_path = write_result_timeseries(rs.path, result, provenance=prov)
            result.store = npz_store(result.store, ts_path)
        except KeyboardInterrupt:
            print(f"shipcast run: interrupted while writing the result set; nothing published, {out} unchanged",
                  file=sys.stderr)
            return 130
        finally:
            spool.close()
        try:
            if not args.no_figures and not result.partial:
                from ...viz.figures import write_figures

                try:
                    write_figures(result, rs.path)
                except KeyboardInterrupt:
                    result.partial, interrupted = True, True
                    result.partial_reason = ("interrupted (Ctrl-C) while writing the figures: scores and time series "
                                             "are complete, some figures are missing")
            write_summary(rs.path, result_summary(result), partial=result.partial, reason=result.partial_reason)
        except KeyboardInterrupt:
            print(f"shipcast run: interrupted while writing the result set; nothing published, {out} unchanged",
                  file=sys.stderr)
            return 130
        shown = rs.publish(partial=result.partial)
    if interrupted:
        if args.json:
            print(json.dumps(to_jsonable(result_summary(result)), indent=2))
        print(f"shipcast run: interrupted; partial result written to {shown} ({result.partial_reason})",
              file=sys.stderr)
        return 130
    if args.rerun:
        from ...viz.recording import write_recording

        write_recording(result, args.rerun)
    if args.export_log:
        _export_log(result, args.export_log, engine=args.engine)
    if args.video:
        _video(result, args.video, video_s)
    if args.json:
        print(json.dumps(to_jsonable(result_summary(result)), indent=2))
    else:
        print(_table(result))
        print(f"results in {shown}/")
    return 0


def export_log_bytes(scn) -> int:
    """Upper bound of an exported log's size: 24 characters per value (17 digits, sign, exponent, comma),
    time + channels + truth series (the group's DOFs, the deck outputs, the wave elevation) per sample."""
    n = int(round(scn.truth.duration_s / scn.sensors.period_s)) + 1
    cols = 1 + len(scn.sensors.channels) + len(scn.vessel.dofs) + 3
    return 24 * cols * n + 4096


def _export_log(result, path: str, *, engine: str) -> None:
    """Write the run's sensor stream and truth as a motion log (:mod:`shipcast.testbench.replay.log_export`)."""
    from ...io.logs import truth_columns, write_log
    from ...testbench.replay.log_export import export_columns, export_header

    t, meas, truth = export_columns(result)
    write_log(path, t, meas, truth=truth, header=export_header(result.scenario, engine=engine,
                                                                   truth_columns=truth_columns(truth)))


def _video(result, path: str, seconds: float) -> None:
    """Render ``seconds`` of sea time from the scoring start (see :mod:`shipcast.viz.video`)."""
    from ...viz import video

    if result.model_factory is None or result.series("truth_aux", "pose.qpos") is None:
        raise ShipcastError("--video needs the MuJoCo truth (engine 'mujoco'): this run has no hull poses")
    video.write_result_video(result, path, seconds=seconds)

