"""The results table of a sweep: a Parquet dataset with one file per case, each written atomically.

Layout under the sweep's output folder ``DIR``::

    DIR/results/case-<config_hash>.parquet   one file per case: its rows, or one row with its error
    DIR/runs/<config_hash>/summary.json       the case's run folder (shipcast.io.results)

One row per case × output × horizon (outputs: the group's DOFs and the deck point's ``deck.vertical`` /
``deck.lateral``; horizons: the scenario's scored horizons), with every axis value of the case, its
``config_hash``, seed, status (``ok`` / ``failed``), error message and the versions.  Columns (SI):

=============================  ===================================================================
``case_index``, ``config_hash``  position in the sweep, resume key (:func:`shipcast.testbench.campaign.sweep.case_hash`)
``speed_m_s``, ``heading_rad``    ship speed; relative heading φ (0 = head seas)
``sea_index``, ``hs_m``,          sea state: position in the sweep file, Hs, ωm, scatter probability
``wm_rad_s``, ``sea_probability`` (NaN when the sweep gives none)
``seed``, ``estimator``           the truth's seed; the estimator's name
``output``, ``horizon_s``         the DOF or deck signal; the prediction horizon τ
``truth_rms``, ``truth_vel_rms``  RMS of the true motion and of its rate over the scoring window
``est_rms_error``, ``est_sigma``  estimation error RMS, the filter's σ, their ratio
``est_ratio``
``pred_rms_error``,               prediction error RMS at τ, its theoretical bound (eq 80b), ratio,
``pred_bound``, ``pred_ratio``,   error / truth RMS
``pred_normalised_error``
``horizon25_empirical_s``,        the horizon where the prediction error reaches 25 % of the RMS
``horizon25_theory_s``            motion (inf = never within the curve)
``landing_*``                     deck point: accuracy, false "safe", called safe, truly safe rates
                                  (NaN without a deck point)
``status``, ``error``             ``ok`` or ``failed`` with the one-line error
``sweep``, ``scenario``,          provenance
``shipcast_version``, ``versions``
=============================  ===================================================================

A file appears only complete (:func:`shipcast.io.results.atomic_write_bytes`), so a killed sweep leaves
no partial or duplicate rows: a case either has its file or not, and its name is its config hash.  The
writer's temporary files (``.case-<hash>.<random>.tmp.parquet``) that a killed sweep leaves are removed by
:func:`clean_stale`; a case file that does not read back (damaged on disk, truncated by a full disk) is
*quarantined*: renamed ``case-<hash>.parquet.damaged`` with a one-line warning, and the case counts as not
run, so the sweep runs it again.

``DIR/sweep.json`` records which sweep the folder belongs to (its name and fingerprint: the base, axes and
overrides): :func:`claim_folder` refuses a folder that another sweep's cases are in.
"""

from __future__ import annotations

import importlib.metadata as md
import io as _io
import json
import logging
import math
import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from ..testbench.campaign.operability import motion_statistics

from ..conventions import ShipcastError, horizon_label
from ..estimation.plugin_guard import printable

from .results import atomic_write_bytes, result_summary, write_result_timeseries, write_summary

LOG = logging.getLogger(__name__)

__all__ = ["SCHEMA", "TABLE_DIR", "RUNS_DIR", "MANIFEST", "CaseWriter", "case_rows", "failed_row", "write_case_file",
           "case_status", "read_results", "write_run_folder", "clean_stale", "versions", "quarantine",
           "claim_folder", "FolderInUse"]

TABLE_DIR = "results"
RUNS_DIR = "runs"
MANIFEST = "sweep.json"
#: the suffix a quarantined (unreadable) case file is renamed with
DAMAGED = ".damaged"


class FolderInUse(ShipcastError):
    """The output folder holds the cases of another sweep."""

SCHEMA = pa.schema([
    ("case_index", pa.int64()), ("config_hash", pa.string()),
    ("speed_m_s", pa.float64()), ("heading_rad", pa.float64()),
    ("sea_index", pa.int64()), ("hs_m", pa.float64()), ("wm_rad_s", pa.float64()), ("sea_probability", pa.float64()),
    ("seed", pa.int64()), ("estimator", pa.string()),
    ("output", pa.string()), ("horizon_s", pa.float64()),
    ("truth_rms", pa.float64()), ("truth_vel_rms", pa.float64()),
    ("est_rms_error", pa.float64()), ("est_sigma", pa.float64()), ("est_ratio", pa.float64()),
    ("pred_rms_error", pa.float64()), ("pred_bound", pa.float64()), ("pred_ratio", pa.float64()),
    ("pred_normalised_error", pa.float64()),
    ("horizon25_empirical_s", pa.float64()), ("horizon25_theory_s", pa.float64()),
    ("landing_accuracy", pa.float64()), ("landing_false_safe", pa.float64()),
    ("landing_called_safe", pa.float64()), ("landing_truly_safe", pa.float64()),
    ("status", pa.string()), ("error", pa.string()),
    ("sweep", pa.string()), ("scenario", pa.string()), ("shipcast_version", pa.string()), ("versions", pa.string()),
])
_FLOATS = [f.name for f in SCHEMA if pa.types.is_floating(f.type)]
#: the order rows are read back in (the table is the same whatever order the cases finished in)
SORT_KEYS = [("case_index", "ascending"), ("output", "ascending"), ("horizon_s", "ascending")]


def versions() -> dict[str, str]:
    """Versions of shipcast and the libraries that decide its numbers (the same in every worker)."""
    out = {}
    for pkg in ("shipcast", "numpy", "scipy", "mujoco"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _base_row(case, sweep_name: str) -> dict[str, Any]:
    v = versions()
    row = {name: math.nan for name in _FLOATS}
    row.update(case.axis_values())
    row.update(config_hash=case.config_hash, output=None, status="ok", error="", sweep=sweep_name,
               scenario=case.scenario.name, shipcast_version=v["shipcast"], versions=json.dumps(v, sort_keys=True))
    return row


def _f(x) -> float:
    return math.nan if x is None else float(x)


def case_rows(case, result, *, sweep_name: str, motion: dict[str, dict[str, float]]) -> list[dict[str, Any]]:
    """The rows of a finished case: one per output × scored horizon.

    ``result``: the :class:`shipcast.testbench.run.result.Result`; ``motion``: {output: {"rms", "vel_rms"}} of the
    truth (:func:`shipcast.testbench.campaign.operability.motion_statistics`).
    """
    s = result.scores.to_dict()
    deck = s.get("deck", {})
    landing = {"landing_accuracy": _f(deck.get("accuracy")), "landing_false_safe": _f(deck.get("false_safe")),
               "landing_called_safe": _f(deck.get("predicted_safe_rate")),
               "landing_truly_safe": _f(deck.get("true_safe_rate"))}
    base = _base_row(case, sweep_name)
    rows = []
    horizons = case.scenario.predictor.horizons_s
    for out, est in s["estimation"].items():
        hz = s["horizon_s"].get(out, {})
        for h in horizons:
            p = s["prediction"][horizon_label(h)][out]
            r = dict(base)
            r.update(landing)
            r.update(output=out, horizon_s=float(h), truth_rms=_f(est["truth_rms"]),
                     truth_vel_rms=_f(motion.get(out, {}).get("vel_rms")),
                     est_rms_error=_f(est["rms_error"]), est_sigma=_f(est["sigma"]), est_ratio=_f(est["ratio"]),
                     pred_rms_error=_f(p["rms_error"]), pred_bound=_f(p["bound"]), pred_ratio=_f(p["ratio"]),
                     pred_normalised_error=_f(p["normalised_error"]),
                     horizon25_empirical_s=_f(hz.get("empirical")), horizon25_theory_s=_f(hz.get("theory")))
            rows.append(r)
    return rows


def failed_row(case, error: str, *, sweep_name: str) -> list[dict[str, Any]]:
    """The one row of a case that failed: its axes, hash and the error (one line)."""
    r = _base_row(case, sweep_name)
    r.update(status="failed", error=" ".join(str(error).split()))
    return [r]


def _case_path(out_dir: str | Path, config_hash: str) -> Path:
    return Path(out_dir) / TABLE_DIR / f"case-{config_hash}.parquet"


def write_case_file(out_dir: str | Path, config_hash: str, rows: list[dict[str, Any]]) -> Path:
    """Write the case's rows as ``DIR/results/case-<hash>.parquet``, atomically (all rows or no file)."""
    table = pa.Table.from_pylist(rows, schema=SCHEMA)
    buf = pa.BufferOutputStream()
    pq.write_table(table, buf)
    return atomic_write_bytes(_case_path(out_dir, config_hash), buf.getvalue().to_pybytes())


def quarantine(path: Path, problem: str) -> Path:
    """Rename the unreadable case file ``path`` aside (``….parquet.damaged``, numbered if that exists) with a
    one-line warning; returns the new path."""
    dest = path.with_name(path.name + DAMAGED)
    i = 1
    while dest.exists():
        dest = path.with_name(f"{path.name}{DAMAGED}.{i}")
        i += 1
    os.replace(path, dest)
    LOG.warning("%s", printable(f"damaged case file {path} ({problem}); moved to {dest.name}, the case runs again",
                                limit=1000))
    return dest


def _read_case(p: Path, columns: list[str] | None = None) -> pa.Table | None:
    """The case file ``p``, or None after quarantining it when it does not read back."""
    try:
        return pq.read_table(p, columns=columns, schema=SCHEMA)
    except (pa.ArrowException, OSError, ValueError) as exc:
        quarantine(p, f"{type(exc).__name__}: {exc}")
        return None


def _case_files(out_dir: str | Path, hashes) -> list[Path]:
    folder = Path(out_dir) / TABLE_DIR
    if hashes is None:
        return sorted(folder.glob("case-*.parquet"))
    return [p for p in (_case_path(out_dir, h) for h in sorted(set(hashes))) if p.is_file()]


def case_status(out_dir: str | Path, hashes=None) -> dict[str, str]:
    """{config_hash: "ok" | "failed"} of the case files already in ``DIR/results`` (only those of ``hashes``
    when given); a damaged file is quarantined and left out."""
    out = {}
    for p in _case_files(out_dir, hashes):
        t = _read_case(p, ["status"])
        if t is None:
            continue
        status = t.column("status").to_pylist()
        out[p.stem[len("case-"):]] = "ok" if status and all(x == "ok" for x in status) else "failed"
    return out


#: the temporary names :func:`shipcast.fs.atomic_path` gives a case file while it is written
_TEMPORARIES = (".case-*.tmp.parquet", ".case-*.tmp")


def clean_stale(out_dir: str | Path) -> int:
    """Remove temporary files a killed sweep left in ``DIR/results`` (``.case-<hash>.<random>.tmp.parquet``;
    never a complete case file)."""
    folder = Path(out_dir) / TABLE_DIR
    n = 0
    for pattern in _TEMPORARIES:
        for p in folder.glob(pattern):
            p.unlink(missing_ok=True)
            n += 1
    if n:
        LOG.info("removed %d temporary files of an interrupted sweep in %s", n, folder)
    return n


def read_results(out_dir: str | Path, hashes=None) -> pa.Table:
    """The results table of ``DIR`` (every case file, or only those of the config hashes ``hashes``), in a
    fixed row order (:data:`SORT_KEYS`); a damaged file is quarantined and left out."""
    tables = [t for t in (_read_case(p) for p in _case_files(out_dir, hashes)) if t is not None]
    if not tables:
        return SCHEMA.empty_table()
    return pa.concat_tables(tables).sort_by(SORT_KEYS)


def claim_folder(out_dir: str | Path, *, name: str, fingerprint: str, hashes, force_new: bool = False) -> None:
    """Mark ``DIR`` as the folder of the sweep ``name`` with ``fingerprint`` (``DIR/sweep.json``).

    Refused (:class:`FolderInUse`, one line) when the folder belongs to a sweep of another fingerprint, or
    (a folder without ``sweep.json``) holds case files not among ``hashes``, unless ``force_new``: then the
    folder is this sweep's from now on (the other files stay; tables and operability read only this
    sweep's cases)."""
    out = Path(out_dir)
    path = out / MANIFEST
    if not force_new:
        if path.is_file():
            try:
                old = json.loads(path.read_text(encoding="utf-8"))
                theirs = str(old.get("fingerprint", ""))
                their_name = str(old.get("name", "?"))
            except (OSError, ValueError, AttributeError):
                theirs, their_name = "unreadable", "?"
            if theirs != fingerprint:
                raise FolderInUse(f"--out {out}: holds the cases of another sweep ({their_name!r}, other axes, "
                                  "base or overrides than this sweep file's); give a new folder, or --force-new to "
                                  "use this one anyway")
        else:
            mine = set(hashes)
            foreign = [p for p in _case_files(out, None) if p.stem[len("case-"):] not in mine]
            if foreign:
                raise FolderInUse(f"--out {out}: holds {len(foreign)} case files that are not cases of this sweep "
                                  f"(e.g. {foreign[0].name}); give a new folder, or --force-new to use this one anyway")
    doc = {"name": name, "fingerprint": fingerprint}
    atomic_write_bytes(path, (json.dumps(doc, sort_keys=True) + "\n").encode())


def write_run_folder(result, folder: str | Path, *, timeseries: bool = False) -> Path:
    """Write one case's run folder with today's result writer (:mod:`shipcast.io.results`): ``summary.json``,
    and ``timeseries.npz`` when ``timeseries``.  The one place a sweep writes a run folder."""
    folder = Path(folder)
    if timeseries:
        write_result_timeseries(folder, result)
    write_summary(folder, result_summary(result), partial=result.partial, reason=result.partial_reason)
    return folder


class CaseWriter:
    """What a sweep worker calls when a case ends: the run folder, then the case's table file.

    Picklable (a plain object of paths and flags), so process-pool and Ray workers each write their own
    cases' files.  ``__call__(case, result, error)``: ``result`` None and ``error`` a message for a failure.
    """

    def __init__(self, out_dir: str | Path, *, sweep_name: str, timeseries: bool = False):
        self.out_dir = str(out_dir)
        self.sweep_name = sweep_name
        self.timeseries = bool(timeseries)

    def __call__(self, case, result, error: str | None) -> None:
        if result is None:
            write_case_file(self.out_dir, case.config_hash, failed_row(case, error or "unknown error",
                                                                       sweep_name=self.sweep_name))
            return
        write_run_folder(result, Path(self.out_dir) / RUNS_DIR / case.config_hash, timeseries=self.timeseries)
        rows = case_rows(case, result, sweep_name=self.sweep_name, motion=motion_statistics(result))
        write_case_file(self.out_dir, case.config_hash, rows)


def table_to_csv_bytes(table: pa.Table) -> bytes:
    """The table as CSV bytes (for small exports)."""
    buf = _io.BytesIO()
    pacsv.write_csv(table, buf)
    return buf.getvalue()
