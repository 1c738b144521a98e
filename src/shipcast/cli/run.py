"""Run a validation scenario: MuJoCo truth, sensors, Kalman filter, predictor and scores.

``shipcast run [SCENARIO] [--out DIR] [--rerun FILE.rrd] [--video FILE.mp4] [--json]`` runs one scenario (a TOML file, or the name of a shipped one in ``bench/scenarios``; default: the
DD-963 sway-roll-yaw sea-state-5 case, model-consistent) through truth → filter → predictor → scores,
and writes ``DIR/summary.json``, ``DIR/timeseries.npz`` and the PNG figures in ``DIR`` (default
``out/<scenario name>``); optionally a rerun recording and an MP4 video.  A progress bar is shown
on a terminal.  Ctrl-C writes a partial result that says it is partial, and exits with status 130.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

# Headless rendering: mujoco reads MUJOCO_GL when it is first imported, so choose EGL before
# anything imports it (a user's own MUJOCO_GL wins).
os.environ.setdefault("MUJOCO_GL", "egl")


def register(subparsers) -> None:
    p = subparsers.add_parser("run", help="run a validation scenario: truth, filter, predictor, scores",
                              description=__doc__.splitlines()[0])
    p.add_argument("scenario", nargs="?", default=None,
                   help="scenario TOML file or shipped name (default: dd963_sry_ss5_model)")
    p.add_argument("--out", default=None, help="output folder (default out/<scenario name>)")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also write a rerun recording")
    p.add_argument("--video", default=None, metavar="FILE.mp4", help="also render an MP4 video (EGL)")
    p.add_argument("--video-seconds", type=float, default=60.0,
                   help="length of sea time in the video, from the scoring start (default %(default)s s)")
    p.add_argument("--json", action="store_true", help="print summary.json to stdout instead of the table")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--engine", choices=("mujoco", "linear"), default="mujoco",
                   help="truth engine: the MuJoCo simulator (default) or exact samples of the linear model "
                        "(a pipeline self-check, model-consistent scenarios only)")
    p.add_argument("--duration", default=None, help="override the truth duration, e.g. 600s")
    p.add_argument("--seed", type=int, default=None, help="override the truth seed")
    p.add_argument("--estimator", default=None, metavar="KIND",
                   help="the estimator to score instead of the scenario's [estimator] kind: a built-in name "
                        "(report-kf, oracle, ...) or a plugin 'module:Class' (its params: the scenario's "
                        "[estimator] params)")
    p.set_defaults(func=main)


def _progress_bar():
    """A progress callback drawing tqdm bars on a terminal, or None."""
    if not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bars: dict[str, tqdm] = {}

    def cb(stage: str, done: int, total: int) -> None:
        bar = bars.get(stage)
        if bar is None:
            bar = bars[stage] = tqdm(total=total, desc=f"{stage:>7}", unit="step", leave=False, file=sys.stderr)
        bar.n = done
        bar.refresh()

    def close():
        for b in bars.values():
            b.close()

    return cb, close


def _table(result) -> str:
    s = result.scores
    dofs = [d for d in result.dofs if d in s.get("estimation", {})]
    lines = [f"scenario {result.scenario.name}: {result.scenario.description}"]
    if result.partial:
        lines.append(f"PARTIAL RESULT: {result.partial_reason}")
    hdr = ["", "est err/σ"] + [f"pred {h} err/bound" for h in s.get("prediction", {})] + ["horizon 25 % (s)"]
    lines.append("  ".join(f"{h:>18}" for h in hdr))
    for d in dofs:
        row = [d, f"{s['estimation'][d]['ratio']:.3f}"]
        row += [f"{s['prediction'][h][d]['ratio']:.3f}" if d in s["prediction"][h] else "-"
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


def main(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from ..testbench.runner import Interrupted, run_scenario
    from ..testbench.scenario import default_scenario_path, load_scenario
    from ..io.results import write_summary, write_timeseries
    from ..units import parse_duration

    scn = load_scenario(args.scenario or default_scenario_path())
    if args.duration is not None or args.seed is not None:
        truth = scn.truth
        if args.duration is not None:
            truth = replace(truth, duration_s=parse_duration(args.duration, name="--duration"))
        if args.seed is not None:
            truth = replace(truth, seed=int(args.seed))
        scn = replace(scn, truth=truth)
    out = Path(args.out) if args.out else Path("out") / scn.name
    cb, close = _progress_bar()
    interrupted = False
    try:
        result = run_scenario(scn, engine=args.engine, progress=cb, estimator=args.estimator,
                              estimator_params=dict(scn.estimator.params) if args.estimator else None)
    except Interrupted as exc:
        result = exc.result
        interrupted = True
    finally:
        close()
    write_timeseries(out, result.arrays, extra=result.extra, partial=result.partial)
    write_summary(out, result.summary(), partial=result.partial, reason=result.partial_reason)
    if interrupted:
        print(f"shipcast run: interrupted; partial result written to {out} ({result.partial_reason})",
              file=sys.stderr)
        return 130
    if not args.no_figures:
        from ..viz.figures import write_figures

        write_figures(result, out)
    if args.rerun:
        from ..viz.recording import write_recording

        write_recording(result, args.rerun)
    if args.video:
        _video(result, args.video, args.video_seconds)
    if args.json:
        from ..io.results import to_jsonable

        print(json.dumps(to_jsonable(result.summary()), indent=2))
    else:
        print(_table(result))
        print(f"results in {out}/")
    return 0


def _video(result, path: str, seconds: float) -> None:
    """Render the hull over ``seconds`` of sea time from the scoring start, at the pose rate."""
    import numpy as np

    from ..viz import video

    if result.model_factory is None or "pose.qpos" not in result.extra:
        raise ValueError("--video needs the MuJoCo truth (engine 'mujoco'): this run has no hull poses")
    pt = result.extra["pose.t"]
    t0 = result.scenario.scoring.skip_s
    sel = (pt >= t0) & (pt <= t0 + seconds)
    model = result.model_factory()
    qpos = result.extra["pose.qpos"][sel]
    hook = None
    if "truth.eta" in result.arrays:
        eta = np.interp(pt[sel], result.arrays["t"], result.arrays["truth.eta"])
        hook = video.sea_level_hook(model, eta, geom_name="sea_surface")
    cams = [model.camera(i).name for i in range(model.ncam)]
    frames = video.render_frames(model, qpos, width=640, height=360, camera="quarter" if "quarter" in cams else None,
                                 scene_hook=hook)
    fps = 1.0 / float(np.median(np.diff(pt))) if len(pt) > 1 else 10.0
    video.write_video(path, frames, fps=fps)
