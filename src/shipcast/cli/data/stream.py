"""``shipcast stream``: estimate and predict online from newline-delimited CSV or JSON on stdin.

One JSON line per input line on stdout, flushed, with the keys ``t`` (s, the input's time; seconds
after the first sample for UTC or unix stamps), ``age_s`` (the age of the newest sample used: 0 when
the line held a value), each channel's estimate ``<name>`` and ``<name>.sigma``, each forecast
``pred.<name>.<H>`` and ``pred.<name>.<H>.sigma`` (H as given, e.g. ``2s``), ``nis``, and ``integrity``
where the estimator has one; SI, null where not available (before the estimator is ready).
A malformed line (wrong number of fields, text where a number belongs, a time stamp missing or not
after the previous one, a JSON line that does not parse) is reported on stderr with its line number
and skipped: the stream goes on.  A bad sample (a value that is not finite, or implausible for its unit) is
taken as a dropout (the default: that channel is missing from the line, counted) or, with
``--bad-samples refuse``, the line is refused: reported on stderr with the channel, time and value, and
skipped.  At its end, where any sample was bad, one stderr line counts the dropouts per channel and the
refused lines.

    sensor-reader | shipcast stream --estimator identified --param fit_until=10min --param swap_after=30s \\
        --columns t=time,roll=ROLL,pitch=PITCH --units t=s,roll=deg,pitch=deg --horizons 2s,5s,10s

(``swap_after``: the identified model is fitted in a background thread and takes effect 30 s of stream time
after the fit's request, so the stream does not stall for the fit; see ``shipcast.estimation.identify.identified``.)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from datetime import datetime
from typing import Any, Callable, TextIO

import numpy as np

from ...conventions import DOFS, GROUP_DOFS
from ...estimation import registry
from ...estimation.plugin_guard import printable
from ...estimation.protocol import EstimatorContext, EstimatorError
from ...testbench.run.drive import Driver
from ...testbench.run.samples import BadSampleError, bad_sample_counts, bad_sample_line
from ...io.logs import (NED_SIGNS, FRAMES, TIME_UNITS, LogError, channel_unit_si, check_channel_names, parse_mapping,
                        unit_factor)
from ...units import parse_duration, parse_speed
from ..checks import parse_params


def register(sub) -> None:
    p = sub.add_parser("stream", help="estimate and predict online from CSV or JSON lines on stdin",
                       description=__doc__.splitlines()[0])
    add_stream_args(p)
    p.set_defaults(func=_run)


def add_stream_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--estimator", default="default", help="a registered name (default, identified, report-kf, ar, …), 'package.module:Class' or 'file.py:Class'")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="an estimator parameter (repeatable), e.g. fit_until=10min")
    p.add_argument("--columns", required=True, help="shipcast name=input column, with t for time: t=time,roll=ROLL")
    p.add_argument("--units", default=None, help="name=unit per column: t=s,roll=deg,heave=0.01m (default SI)")
    p.add_argument("--frames", default=None, help="name=shipcast|ned per channel, *=ned for all (default shipcast)")
    p.add_argument("--lever-arm", default=None, metavar="X,Y,Z",
                   help="sensor position from the reference point, m, shipcast axes (x fwd, y port, z up)")
    p.add_argument("--horizons", default="2s,5s,10s", help="prediction horizons, e.g. 2s,5s,10s")
    p.add_argument("--format", choices=("csv", "json"), default="csv",
                   help="input lines: CSV with a header line, or one JSON object per line")
    p.add_argument("--dt", default="0.1s", help="nominal sample period (default 0.1 s)")
    p.add_argument("--speed", default="0", help="ship speed, for estimators that use it (default 0 m/s)")
    p.add_argument("--seed", type=int, default=0, help="seed of the generator passed to the estimator")
    p.add_argument("--bad-samples", choices=("dropout", "refuse"), default="dropout",
                   help="a non-finite or implausible sample: a counted dropout (default), or its line refused "
                        "(reported on stderr and skipped)")


def _group_of(channels) -> str:
    dofs = {c.split(".")[0] for c in channels} & set(DOFS)
    for g in ("heave-pitch", "sway-roll-yaw"):
        if dofs and dofs <= set(GROUP_DOFS[g]):
            return g
    return "five-dof"


def _time_parser(unit: str) -> Callable[[Any], float]:
    if unit == "utc":
        def parse(v):
            return datetime.fromisoformat(str(v).replace("Z", "+00:00")).timestamp()
        return parse
    scale = {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0, "unix": 1.0}[unit]
    return lambda v: float(v) * scale


class StreamSetup:
    """The parsed options: channel names, their input columns, SI factors (with frame signs), time parser."""

    def __init__(self, args):
        columns = parse_mapping(args.columns, name="--columns")
        units = parse_mapping(args.units, name="--units")
        frames = parse_mapping(args.frames, name="--frames")
        if "t" not in columns:
            raise LogError("--columns must map the time column, e.g. t=time")
        self.channels = tuple(c for c in columns if c != "t")
        if not self.channels:
            raise LogError("--columns maps no channel besides t")
        check_channel_names(self.channels, option="--columns")
        for k, v in frames.items():
            if v not in FRAMES:
                raise LogError(f"--frames {k}={v}: unknown frame; known: {', '.join(FRAMES)}")
        t_unit = units.get("t", "s")
        if t_unit not in TIME_UNITS:
            raise LogError(f"--units t={t_unit}: unknown time unit; known: {', '.join(TIME_UNITS)}")
        self.absolute_time = t_unit in ("utc", "unix")
        self.parse_time = _time_parser(t_unit)
        self.t_col = columns["t"]
        self.cols = [columns[c] for c in self.channels]
        fac = []
        for c in self.channels:
            f = unit_factor(units.get(c, channel_unit_si(c)), channel=c, path="<stdin>")
            if frames.get(c, frames.get("*", "shipcast")) == "ned":
                f *= NED_SIGNS.get(c.split(".")[0], 1.0)
            fac.append(f)
        self.factor = np.array(fac)
        self.lever = None
        if args.lever_arm:
            try:
                self.lever = [float(v) for v in args.lever_arm.split(",")]
            except ValueError:
                raise LogError(f"--lever-arm must be X,Y,Z in m, got {args.lever_arm!r}") from None
            if len(self.lever) != 3:
                raise LogError(f"--lever-arm must be X,Y,Z in m, got {args.lever_arm!r}")
            self._lever_rows = self._lever_matrix()
        self.horizon_labels = [h.strip() for h in args.horizons.split(",") if h.strip()]
        self.horizons_s = np.array([parse_duration(h, name="--horizons") for h in self.horizon_labels])

    def _lever_matrix(self) -> np.ndarray:
        """(p, p) matrix taking sensor-point channels to the reference point (see io.logs.to_reference_point)."""
        x, y, z = self.lever
        idx = {c: i for i, c in enumerate(self.channels)}
        M = np.eye(len(self.channels))
        for dof, terms in {"heave": [("roll", -y), ("pitch", x)], "sway": [("roll", z), ("yaw", -x)]}.items():
            if dof not in idx:
                continue
            for ang, c in terms:
                if c == 0.0:
                    continue
                if ang not in idx:
                    raise LogError(f"--lever-arm moves {dof} to the reference point with {ang}, which --columns "
                                   "does not map")
                M[idx[dof], idx[ang]] += c
        return M

    def to_si(self, raw: np.ndarray) -> np.ndarray:
        z = raw * self.factor
        if self.lever is not None:
            z = self._lever_rows @ z  # a NaN angle makes the corrected channel NaN, as in read_log
        return z


class LineFormat:
    """One output line's JSON text from its values, the keys fixed at start.

    The text is what ``json.dumps(record, separators=(",", ":"))`` gives for the record of keys ``t``, ``age_s``,
    ``<ch>``, ``<ch>.sigma``, ``pred.<ch>.<H>``, ``pred.<ch>.<H>.sigma``, ``nis`` (and ``integrity`` where
    given): floats by ``repr``, non-finite values and a missing σ as ``null``.  Built from precomputed key
    prefixes, without a dict and the encoder per line (they were a third of the loop's time per line).
    """

    def __init__(self, channels, labels):
        keys = ["t", "age_s"] + [k for c in channels for k in (c, f"{c}.sigma")]
        keys += [k for h in labels for c in channels for k in (f"pred.{c}.{h}", f"pred.{c}.{h}.sigma")]
        keys.append("nis")
        self._prefixes = [json.dumps(k) + ":" for k in keys]
        self._k, self._H = len(channels), len(labels)
        self._vals = np.empty(len(keys))
        self._integrity = json.dumps("integrity") + ":"

    def line(self, t: float, age_s: float, mean, sigma, fmean, fsigma, nis, integrity) -> str:
        """``mean``, ``sigma`` (k,) or None; ``fmean``, ``fsigma`` (H, k) or None; ``nis``, ``integrity`` or None."""
        k, H, v = self._k, self._H, self._vals
        v[0], v[1] = t, age_s
        v[2:2 + 2 * k:2] = mean
        v[3:2 + 2 * k:2] = np.nan if sigma is None else sigma
        pred = v[2 + 2 * k:2 + 2 * k + 2 * H * k].reshape(H, k, 2)
        pred[..., 0] = np.nan if fmean is None else fmean
        pred[..., 1] = np.nan if fsigma is None else fsigma
        v[-1] = np.nan if nis is None else nis
        ok = np.isfinite(v).tolist()
        text = ",".join([p + (repr(x) if f else "null") for p, x, f in zip(self._prefixes, v.tolist(), ok)])
        if integrity is not None:
            text += "," + self._integrity + (repr(float(integrity)) if math.isfinite(integrity) else "null")
        return "{" + text + "}\n"


def stream(args, stdin: TextIO, stdout: TextIO, stderr: TextIO) -> int:
    """Run the stream loop (the command's body; separate so tests drive it with StringIO)."""
    setup = StreamSetup(args)
    params = parse_params(args.param)
    est = registry.load(args.estimator, params)
    dt_s = parse_duration(args.dt, name="--dt")
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise LogError(f"--dt {args.dt}: the sample period must be a finite time > 0 s")
    speed = parse_speed(args.speed, name="--speed")
    if not (math.isfinite(speed) and speed >= 0):
        raise LogError(f"--speed {args.speed}: the ship's speed must be finite and >= 0 m/s "
                       "(a ship going astern is not modelled)")
    ctx = EstimatorContext(channels=setup.channels, channel_units={c: channel_unit_si(c) for c in setup.channels},
                           noise_variance={}, dt_s=dt_s, outputs=setup.channels,
                           group=_group_of(setup.channels), speed_m_s=speed, params=params)
    horizons = setup.horizons_s
    if horizons.ndim != 1 or horizons.size == 0 or not np.all(np.isfinite(horizons)) or np.any(horizons < 0):
        raise EstimatorError(f"--horizons must be a non-empty list of finite times >= 0 s, got {args.horizons!r}")
    info = est.start(ctx, rng=np.random.default_rng(args.seed))
    driver = Driver.online(est, info, ctx.outputs, channels=ctx.channels, channel_units=dict(ctx.channel_units),
                           bad_samples=args.bad_samples)  # the run's estimator calls and checks, one sample at a time
    t_data = None  # the time of the newest sample that held a value (for age_s)
    fmt = LineFormat(setup.channels, setup.horizon_labels)
    p = len(setup.channels)
    col_idx = None
    checked_keys = False
    t0 = None
    t_prev = None
    n_bad = 0
    n_refused = 0
    write, flush = stdout.write, stdout.flush

    def bad(lineno: int, msg: str, *, malformed: bool = True) -> None:
        nonlocal n_bad
        n_bad += malformed
        stderr.write(f"shipcast stream: line {lineno}: {printable(msg, limit=300)}; skipped\n")
        stderr.flush()

    for lineno, line in enumerate(stdin, start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if args.format == "csv":
            fields = line.split(",")
            if col_idx is None:
                names = [f.strip() for f in fields]
                missing = [c for c in [setup.t_col] + setup.cols if c not in names]
                if missing:
                    raise LogError(f"<stdin> line {lineno}: the header has no column {missing[0]!r}; "
                                   f"it has {', '.join(names)}")
                col_idx = [names.index(setup.t_col)] + [names.index(c) for c in setup.cols]
                n_fields = len(names)
                continue
            if len(fields) != n_fields:
                bad(lineno, f"{len(fields)} fields, the header has {n_fields}")
                continue
            t_raw = fields[col_idx[0]].strip()
            vals = [fields[i].strip() for i in col_idx[1:]]
        else:
            try:
                obj = json.loads(line)
            except json.JSONDecodeError as exc:
                bad(lineno, f"not JSON ({exc.msg})")
                continue
            if not isinstance(obj, dict):
                bad(lineno, "not a JSON object")
                continue
            if not checked_keys:  # the first object is the stream's header: every mapped column must be in it
                missing = [c for c in [setup.t_col] + setup.cols if c not in obj]
                if missing:
                    raise LogError(f"<stdin> line {lineno}: the first JSON object has no key {missing[0]!r} "
                                   f"(mapped by --columns); it has {', '.join(map(str, obj)) or 'no key'}")
                checked_keys = True
            t_raw = obj.get(setup.t_col)
            vals = [obj.get(c) for c in setup.cols]
        if t_raw is None or t_raw == "":
            bad(lineno, f"no time stamp in column {setup.t_col!r}")
            continue
        try:
            t_abs = setup.parse_time(t_raw)
        except (ValueError, TypeError):
            bad(lineno, f"time stamp {t_raw!r} is not a time")
            continue
        raw = np.empty(p)
        ok = True
        for j, v in enumerate(vals):
            if isinstance(v, (bool, dict, list)):  # JSON true/false/objects are not numbers (float(True) is 1.0)
                bad(lineno, f"column {setup.cols[j]!r}: {json.dumps(v)} is not a number")
                ok = False
                break
            if v is None or v == "" or v in ("nan", "NaN", "NA", "null"):
                raw[j] = np.nan
                continue
            try:
                raw[j] = float(v)
            except (ValueError, TypeError):
                bad(lineno, f"column {setup.cols[j]!r}: {v!r} is not a number")
                ok = False
                break
        if not ok:
            continue
        if not math.isfinite(t_abs):
            bad(lineno, f"time stamp {t_raw!r} is not finite")
            continue
        if t0 is None:
            t0 = t_abs if setup.absolute_time else 0.0
        t = t_abs - t0
        if t_prev is not None and not t > t_prev:
            bad(lineno, f"time stamp {t:.9g} s is not after the previous one ({t_prev:.9g} s)")
            continue
        z = setup.to_si(raw)
        try:
            mean, sigma, fmean, fsigma, extras = driver.step(t, z, horizons)
        except BadSampleError as exc:  # --bad-samples refuse: the line is refused, the stream goes on
            n_refused += 1
            bad(lineno, str(exc), malformed=False)
            continue
        except EstimatorError as exc:
            bad(lineno, str(exc))
            continue
        t_prev = t
        if not np.isnan(z).all():
            t_data = t
        age = math.nan if t_data is None else t - t_data
        integ = extras.get("integrity")
        write(fmt.line(t, age, mean, sigma, fmean, fsigma, extras.get("nis"),
                       None if integ is None else float(integ)))
        flush()
    if n_bad:
        stderr.write(f"shipcast stream: {n_bad} malformed line(s) skipped\n")
    counts = bad_sample_counts(driver.screen, refused=n_refused)
    if counts["dropouts"] or counts["refused"]:
        stderr.write(f"shipcast stream: {bad_sample_line(counts)}\n")
    return 0


def _run(args) -> int:
    return stream(args, sys.stdin, sys.stdout, sys.stderr)
