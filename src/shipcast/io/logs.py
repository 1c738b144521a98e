"""Motion logs on disk: read a recorded log (CSV or Parquet) into SI, write a simulated one.

Reading (:func:`read_log`) maps the file's columns to shipcast names explicitly and converts each
to SI and shipcast's conventions, in this order:

1. **columns**: ``{"t": "time", "roll": "ROLL_DEG", …}`` (shipcast name → file column);
2. **units**, one per column (``shipcast.units``, a numeric prefix for scaled integers:
   ``"0.01deg"``); for time ``s``/``ms``/``min`` (relative), ``unix`` (epoch seconds) or ``utc``
   (ISO 8601 strings or a Parquet timestamp); absolute times become seconds after the first sample
   and the first sample's UTC time goes into ``meta["t0_utc"]``; relative times are kept as written;
3. **frames**: ``"shipcast"`` (x forward, y port, z up; the default) or ``"ned"`` (a motion
   reference unit's x forward, y starboard, z down).  NED → shipcast flips sway, heave, pitch and yaw
   (and their rates), keeps surge and roll;
4. **lever arm** ``(x, y, z)`` m from the ship's reference point to the sensor (shipcast body axes):
   heave and sway measured at the sensor are moved to the reference point by the small-angle
   kinematics heave = heave_s − y·roll + x·pitch, sway = sway_s + z·roll − x·yaw (the log must hold
   the angles the correction needs).

Rows whose time stamp is missing are dropped (counted in ``meta["dropped_rows"]``); a missing or
empty value elsewhere is NaN (a dropout).  Bad logs raise :class:`LogError`, one line naming the
file, the line (CSV, counting from 1 with the header) or the column, and the problem: a missing
column, text in a numeric column, time stamps that are not increasing or repeat, an empty file, an
unknown unit, a column without a finite value.

Writing (:func:`write_log`): CSV, 17 significant digits (a float64 round-trips exactly), a
``# shipcast-log 1`` line and ``# header: {json}`` (the design point and anything else) before the
column names, truth in ``truth.<name>`` columns that readers ignore unless asked.
"""

from __future__ import annotations

import difflib
import io as _io
import json
import logging
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from ..conventions import ShipcastError
from ..estimation.plugin_guard import printable
from ..units import UnitError, _parse_unit
from .results import atomic_write_bytes, to_jsonable

LOG = logging.getLogger(__name__)

__all__ = ["LogError", "MotionLog", "read_log", "read_log_header", "write_log", "parse_mapping", "channel_unit_si", "unit_factor",
           "to_reference_point", "FRAMES",
           "NED_SIGNS", "TIME_UNITS", "LOG_MAGIC"]

LOG_MAGIC = "# shipcast-log 1"
FRAMES = ("shipcast", "ned")
#: sign of each motion (and its rate) when going from a NED body frame to shipcast's (x fwd, y port, z up)
NED_SIGNS = {"surge": 1.0, "sway": -1.0, "heave": -1.0, "roll": 1.0, "pitch": -1.0, "yaw": -1.0}
TIME_UNITS = ("s", "ms", "min", "h", "unix", "utc")
_NULLS = ["", "nan", "NaN", "NAN", "NA", "null", "None", "-"]
_ANGLES = ("roll", "pitch", "yaw")


class LogError(ShipcastError):
    """A motion log that cannot be read: the message names the file, the line or column, and the problem.

    The message is one printable line (:func:`~shipcast.estimation.plugin_guard.printable`): bytes of a
    garbage file quoted in it become escapes and a long quote is cut, so nothing binary reaches a terminal."""

    def __init__(self, message: object = ""):
        super().__init__(printable(message, limit=MESSAGE_LIMIT))


#: the longest message of a :class:`LogError` (characters)
MESSAGE_LIMIT = 400


#: what a log's channel may be: a motion (with ``.vel`` or ``.acc`` for its rate), the wave elevation, a deck motion
CHANNEL_NAMES = tuple(f"{base}{suffix}" for base in (*NED_SIGNS, "deck.vertical", "deck.lateral")
                      for suffix in ("", ".vel", ".acc")) + ("eta",)


def check_channel_names(names: Sequence[str], *, option: str) -> None:
    """Refuse a channel name that looks like a misspelt motion (``rolll`` for ``roll``), naming ``option`` and the
    name it is close to.  A name close to none (a buoy's ``north``, a basin's ``wave`` probe) is a channel of the
    log's own: the estimators that take any channel (``default``, ``ar``, ``identified``, …) forecast it."""
    for n in names:
        if n not in CHANNEL_NAMES:
            close = difflib.get_close_matches(n, CHANNEL_NAMES, n=1, cutoff=0.75)
            if close:
                raise LogError(f"{option}: {n!r} is not a channel shipcast knows (a motion {', '.join(NED_SIGNS)}, "
                               f"optionally .vel or .acc; eta; deck.vertical, deck.lateral); did you mean "
                               f"{close[0]!r}?")


@dataclass(frozen=True, eq=False)
class MotionLog:
    """A motion log in SI: ``t`` (N,) s increasing; ``channels`` {name: (N,)} SI, NaN = dropout, in
    shipcast's frame at the reference point; ``truth`` {name: (N,)} SI (only the columns asked for);
    ``units`` {name: SI unit}; ``meta`` (file, header, t0_utc, dropped_rows, the mapping used)."""

    t: np.ndarray
    channels: Mapping[str, np.ndarray]
    truth: Mapping[str, np.ndarray] = field(default_factory=dict)
    units: Mapping[str, str] = field(default_factory=dict)
    meta: Mapping[str, Any] = field(default_factory=dict)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.channels)

    def matrix(self, names: Sequence[str] | None = None) -> np.ndarray:
        """The channels as one (N, p) array, columns in ``names`` order (default all)."""
        names = self.names if names is None else tuple(names)
        return np.column_stack([self.channels[n] for n in names]) if names else np.empty((self.t.size, 0))


def parse_mapping(text: str | Mapping[str, str] | None, *, name: str) -> dict[str, str]:
    """``"t=time,roll=ROLL"`` → {"t": "time", "roll": "ROLL"}; a mapping passes through.

    ``name`` is the option in error messages (``--columns``)."""
    if text is None:
        return {}
    if isinstance(text, Mapping):
        return {str(k): str(v) for k, v in text.items()}
    out: dict[str, str] = {}
    for item in str(text).split(","):
        item = item.strip()
        if not item:
            continue
        key, sep, val = item.partition("=")
        if not sep or not key.strip() or not val.strip():
            raise LogError(f"{name}: {item!r} is not NAME=VALUE (example: t=time,roll=roll_deg)")
        if key.strip() in out:
            raise LogError(f"{name}: {key.strip()!r} is given twice")
        out[key.strip()] = val.strip()
    return out


def _dof_of(name: str) -> str:
    """The motion a channel measures: ``roll.vel`` → ``roll``."""
    return name.split(".")[0]


def channel_unit_si(name: str) -> str:
    """The SI unit shipcast uses for a channel named ``name`` (``roll`` rad, ``heave.vel`` m/s …)."""
    base = "rad" if _dof_of(name) in _ANGLES else "m"
    suffix = name.split(".")[1] if "." in name else ""
    return {"": base, "vel": f"{base}/s", "rate": f"{base}/s", "acc": f"{base}/s^2"}.get(suffix, base)


_SCALED = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*\*?\s*([^\d\s].*)$")


def unit_factor(unit: str, *, channel: str, path: str) -> float:
    """SI factor of ``unit`` for ``channel`` (``"0.01deg"`` = 0.01 × π/180), checked against its dimension."""
    scale = 1.0
    m = _SCALED.match(unit)
    if m:
        scale, unit = float(m.group(1)), m.group(2).strip()
    try:
        factor, dims = _parse_unit(unit)
    except UnitError as exc:
        raise LogError(f"{path}: --units {channel}={unit}: {exc}") from None
    _, want = _parse_unit(channel_unit_si(channel))
    if dims != want:
        raise LogError(f"{path}: --units {channel}={unit}: not a unit of {channel} (SI {channel_unit_si(channel)})")
    return scale * factor


def _header_lines(path: Path) -> tuple[int, dict]:
    """(number of leading '#' lines, the header JSON of a shipcast log, else {})."""
    n, header = 0, {}
    with open(path, "r", encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if not line.startswith("#"):
                break
            n += 1
            if line.startswith("# header:"):
                try:
                    header = json.loads(line[len("# header:"):])
                except json.JSONDecodeError as exc:
                    raise LogError(f"{path} line {n}: the '# header:' line is not JSON: {exc}") from None
    return n, header


def read_log_header(path: str | Path) -> dict:
    """The header JSON of a motion log (the ``# header:`` line of a CSV, the ``shipcast.header`` metadata of
    a Parquet file), {} when it has none; a missing file is a :class:`LogError`."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such file")
    if path.suffix.lower() in (".parquet", ".pq"):
        try:
            meta = pq.read_schema(path).metadata or {}
        except Exception as exc:  # noqa: BLE001 - pyarrow's errors for a bad file are many
            raise LogError(f"{path}: not a readable Parquet file: {exc}") from None
        return json.loads(meta[b"shipcast.header"]) if b"shipcast.header" in meta else {}
    return _header_lines(path)[1]


def _read_table(path: Path) -> tuple[pa.Table, int, dict]:
    """(table, number of file lines before the first data row, header)."""
    if not path.exists():
        raise LogError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise LogError(f"{path}: the file is empty")
    if path.suffix.lower() in (".parquet", ".pq"):
        try:
            table = pq.read_table(path)
        except Exception as exc:  # noqa: BLE001 - pyarrow's errors for a bad file are many
            raise LogError(f"{path}: not a readable Parquet file: {exc}") from None
        meta = table.schema.metadata or {}
        header = json.loads(meta[b"shipcast.header"]) if b"shipcast.header" in meta else {}
        return table, 0, header
    n_skip, header = _header_lines(path)
    try:
        table = pacsv.read_csv(path, read_options=pacsv.ReadOptions(skip_rows=n_skip),
                               convert_options=pacsv.ConvertOptions(strings_can_be_null=True, null_values=_NULLS,
                                                                    column_types=None, auto_dict_encode=False))
    except pa.ArrowInvalid as exc:
        msg = str(exc).splitlines()[0]
        if "Empty CSV file" in msg:
            raise LogError(f"{path}: the file holds no column names (empty CSV)") from None
        raise LogError(f"{path}: not a readable CSV file: {msg}") from None
    return table, n_skip + 1, header


def _where(path: Path, row: int, first_line: int) -> str:
    return f"{path} line {first_line + row + 1}" if first_line else f"{path} row {row + 1}"


def _numeric(table: pa.Table, col: str, *, path: Path, first_line: int) -> np.ndarray:
    arr = table.column(col)
    if pa.types.is_integer(arr.type) or pa.types.is_floating(arr.type) or pa.types.is_null(arr.type):
        return pc.fill_null(arr.cast(pa.float64()), float("nan")).to_numpy()
    if pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type):
        vals = arr.to_pylist()
        out = np.empty(len(vals))
        for i, v in enumerate(vals):
            if v is None:
                out[i] = np.nan
                continue
            try:
                out[i] = float(v)
            except ValueError:
                raise LogError(f"{_where(path, i, first_line)}, column {col!r}: {v!r} is not a number") from None
        return out
    raise LogError(f"{path}: column {col!r} has type {arr.type}, not numbers")


def _times(table: pa.Table, col: str, unit: str, *, path: Path, first_line: int) -> tuple[np.ndarray, str | None]:
    """(t (N,) s with NaN for a missing stamp, the first stamp's UTC ISO time or None)."""
    arr = table.column(col)
    if unit == "utc" or pa.types.is_timestamp(arr.type):
        if not pa.types.is_timestamp(arr.type):
            try:
                arr = pc.cast(arr, pa.timestamp("ns", tz="UTC"))
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                vals = arr.to_pylist()
                for i, v in enumerate(vals):
                    if v is None:
                        continue
                    try:
                        pc.cast(pa.array([v]), pa.timestamp("ns", tz="UTC"))
                    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                        raise LogError(f"{_where(path, i, first_line)}, column {col!r}: {v!r} is not a UTC ISO 8601 "
                                       "time stamp (example: 2026-12-15T06:00:00.25Z)") from None
                raise LogError(f"{path}: column {col!r}: cannot read its UTC time stamps") from None
        arr = arr.cast(pa.timestamp("ns", tz=arr.type.tz))  # a naive time stamp is taken as UTC
        ns = pc.fill_null(arr.cast(pa.int64()), np.iinfo(np.int64).min).to_numpy()
        ok = ns != np.iinfo(np.int64).min
        if not ok.any():
            raise LogError(f"{path}: time column {col!r} has no time stamp")
        ns0 = int(ns[ok][0])
        t = np.where(ok, (ns - ns0) * 1e-9, np.nan)
        t0 = np.datetime64(ns0, "ns").astype("datetime64[ns]")
        return t, str(t0) + "Z"
    raw = _numeric(table, col, path=path, first_line=first_line)
    if unit == "unix":
        ok = np.isfinite(raw)
        if not ok.any():
            raise LogError(f"{path}: time column {col!r} has no time stamp")
        t0 = raw[ok][0]
        return raw - t0, str(np.datetime64(int(round(t0 * 1e9)), "ns")) + "Z"
    return raw * {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0}[unit], None


def read_log(path: str | Path, *, columns: Mapping[str, str] | str, units: Mapping[str, str] | str | None = None,
             frames: Mapping[str, str] | str | None = None, lever_arm_m: Sequence[float] | None = None,
             truth_columns: Mapping[str, str] | str | None = None) -> MotionLog:
    """Read a motion log into SI (see the module docstring).

    Parameters
    ----------
    path : CSV (``.csv``, any other suffix) or Parquet (``.parquet``) file.
    columns : {shipcast name: file column} with ``"t"`` for time (or ``"t=time,roll=ROLL"``).
    units : {name: unit}; default SI (``s`` for time).  Time: one of :data:`TIME_UNITS`.
    frames : {name: "shipcast" | "ned"}, key ``"*"`` for all channels; default shipcast.
    lever_arm_m : (x, y, z) m from the reference point to the heave/sway sensor, shipcast axes.
    truth_columns : {name: file column} read into ``MotionLog.truth`` with the channels' units and
        frames (a ``truth.<name>`` unit or frame key overrides); default: none.
    """
    path = Path(path)
    columns = parse_mapping(columns, name="--columns")
    units = parse_mapping(units, name="--units")
    frames = parse_mapping(frames, name="--frames")
    truth_columns = parse_mapping(truth_columns, name="--truth-columns")
    if "t" not in columns:
        raise LogError(f"{path}: --columns must map the time column, e.g. t=time (got {sorted(columns)})")
    chans = [c for c in columns if c != "t"]
    if not chans:
        raise LogError(f"{path}: --columns maps no channel besides t")
    check_channel_names(chans, option="--columns")
    check_channel_names(list(truth_columns), option="--truth-columns")
    for k in set(units) - set(columns) - {"t"} - {f"truth.{c}" for c in truth_columns}:
        raise LogError(f"{path}: --units names {k!r}, which --columns does not map")
    t_unit = units.get("t", "s")
    if t_unit not in TIME_UNITS:
        raise LogError(f"{path}: --units t={t_unit}: unknown time unit; known: {', '.join(TIME_UNITS)}")
    for k, v in frames.items():
        if v not in FRAMES:
            raise LogError(f"{path}: --frames {k}={v}: unknown frame; known: {', '.join(FRAMES)}")
    factors = {c: unit_factor(units.get(c, channel_unit_si(c)), channel=c, path=str(path)) for c in chans}
    tfactors = {c: unit_factor(units.get(f"truth.{c}", units.get(c, channel_unit_si(c))), channel=c, path=str(path))
                for c in truth_columns}

    table, first_line, header = _read_table(path)
    have = table.column_names
    for name, col in list(columns.items()) + [(f"truth.{k}", v) for k, v in truth_columns.items()]:
        if have.count(col) > 1:
            raise LogError(f"{path}: column {col!r} (for {name}) appears {have.count(col)} times in the file's "
                           "header; rename the duplicates so that each mapped column is one")
    for name, col in list(columns.items()) + [(f"truth.{k}", v) for k, v in truth_columns.items()]:
        if col not in have:
            raise LogError(f"{path}: column {col!r} (for {name}) not found; the file has {', '.join(have)}")
    if table.num_rows == 0:
        raise LogError(f"{path}: the file has column names but no data rows")

    t, t0_utc = _times(table, columns["t"], t_unit, path=path, first_line=first_line)
    keep = np.isfinite(t)
    rows = np.flatnonzero(keep)
    if rows.size == 0:
        raise LogError(f"{path}: time column {columns['t']!r} has no time stamp")
    tk = t[keep]
    dt = np.diff(tk)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        i = int(bad[0])
        what = "repeats the previous one" if dt[i] == 0 else f"goes back from {tk[i]:.9g} s"
        raise LogError(f"{_where(path, int(rows[i + 1]), first_line)}: time stamp {tk[i + 1]:.9g} s {what} "
                       "(time stamps must increase)")

    every = bool(keep.all())

    def convert(name: str, col: str, factor: float, frame_key: str) -> np.ndarray:
        x = _numeric(table, col, path=path, first_line=first_line)
        x = x if every else x[keep]
        if x.flags.owndata and x.flags.writeable:
            x *= factor  # in place on this column's own copy: the log's length is not held twice
        else:  # a view of the table's buffer: a copy, so the table is freed
            x = x * factor
        if not np.isfinite(x).any():
            raise LogError(f"{path}: column {col!r} (for {name}) has no finite value")
        frame = frames.get(frame_key, frames.get(name, frames.get("*", "shipcast")))
        if frame == "ned":
            x = x * NED_SIGNS.get(_dof_of(name), 1.0)
        return x

    out = {c: convert(c, columns[c], factors[c], c) for c in chans}
    truth = {c: convert(c, truth_columns[c], tfactors[c], f"truth.{c}") for c in truth_columns}
    del table
    pa.default_memory_pool().release_unused()  # the parser's buffers: the table was read whole, now freed
    if lever_arm_m is not None:
        out = to_reference_point(out, lever_arm_m, path=path)
        truth = to_reference_point(truth, lever_arm_m, path=path) if truth else truth
    dropped = int((~keep).sum())
    if dropped:
        LOG.warning("%s: %d row(s) without a time stamp dropped", path, dropped)
    meta = {"file": str(path), "header": header, "t0_utc": t0_utc, "dropped_rows": dropped,
            "columns": dict(columns), "units": {k: units.get(k, channel_unit_si(k)) for k in chans} | {"t": t_unit},
            "frames": dict(frames), "lever_arm_m": None if lever_arm_m is None else [float(v) for v in lever_arm_m]}
    return MotionLog(t=tk, channels=out, truth=truth, units={c: channel_unit_si(c) for c in chans}, meta=meta)


def to_reference_point(ch: dict[str, np.ndarray], lever, *, path: Path) -> dict[str, np.ndarray]:
    x, y, z = (float(v) for v in lever)
    out = dict(ch)
    terms = {"heave": [("roll", -y), ("pitch", x)], "sway": [("roll", z), ("yaw", -x)]}
    for dof, tt in terms.items():
        if dof not in ch:
            continue
        for ang, c in tt:
            if c == 0.0:
                continue
            if ang not in ch:
                raise LogError(f"{path}: the lever arm ({x:g}, {y:g}, {z:g}) m moves {dof} to the reference point "
                               f"with {ang}, which the log does not map")
            out[dof] = out[dof] + c * ch[ang]
    return out


def truth_columns(names) -> dict[str, str]:
    """{truth name: its column in a written log} (``truth.<name>``): the one place those columns are named."""
    return {k: f"truth.{k}" for k in names}


def write_log(path: str | Path, t: np.ndarray, channels: Mapping[str, np.ndarray], *,
              truth: Mapping[str, np.ndarray] | None = None, header: Mapping[str, Any] | None = None) -> Path:
    """Write a motion log CSV atomically: ``t`` (N,) s, ``channels`` {name: (N,)} SI, ``truth`` {name: (N,)}
    SI as ``truth.<name>`` columns, ``header`` (the design point …) as JSON on a ``# header:`` line.

    Values have 17 significant digits, so :func:`read_log` gives back the same float64 bits; NaN is
    written as an empty field.  Columns are named as shipcast names them, in SI, shipcast frame.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    names = ["t"] + list(channels) + list(truth_columns(truth or {}).values())
    cols = [t] + [np.asarray(v, dtype=float).reshape(-1) for v in channels.values()]
    cols += [np.asarray(v, dtype=float).reshape(-1) for v in (truth or {}).values()]
    for nm, c in zip(names, cols):
        if c.shape != t.shape:
            raise LogError(f"{path}: column {nm!r} has {c.size} values, t has {t.size}")
    buf = _io.StringIO()
    buf.write(LOG_MAGIC + "\n")
    buf.write("# header: " + json.dumps(to_jsonable(dict(header or {})), sort_keys=True) + "\n")
    buf.write(",".join(names) + "\n")
    M = np.column_stack(cols)
    text = np.char.mod("%.17g", M)
    text[np.isnan(M)] = ""
    buf.write("\n".join(",".join(row) for row in text))
    buf.write("\n")
    return atomic_write_bytes(path, buf.getvalue().encode("utf-8"))
