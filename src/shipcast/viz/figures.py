"""PNG figures of a run, in the style of the report's chapter 4 and 5 plots, for the run's own data.

* :func:`estimate_figures` — per DOF, truth (solid), filter estimate (dotted) and measurement (light):
  the report's Figs 4.1–4.12 when the scenario is one of its cases;
* :func:`prediction_figures` — per DOF, truth, estimate up to the issue time (t = 40 s after the
  scoring start by default) and the prediction after it with its ±σ band: Figs 5.8–5.11 (Kalman
  estimate) and, when the truth's full state is known, Figs 5.1–5.5 (perfect state knowledge);
* :func:`prediction_error_figure` — empirical prediction error / RMS motion against horizon beside
  the theoretical curve (Figs 5.6, 5.7 for the run's data).

Input is a Result-like object (``arrays``, ``extra``, ``dofs``, ``scenario``); see
:mod:`shipcast.testbench.run.result` for the array names.  Angles are plotted in degrees; lengths in the
vessel's display unit, the one ``shipcast`` prints for it: **feet for the DD-963** (the report's unit),
metres for any other vessel (:data:`LENGTH_UNITS`).  Titles carry the truth's conditions (speed, heading φ
with 0 = head seas, Hs, ωm, fidelity) in the same units; legends sit outside the axes; ±σ bands are drawn
at alpha 0.3 with their edges.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..testbench.scenario.schema import vessel_object

from ..fs import atomic_path
from ..io.series_names import named_series
from ..units import FT

LOG = logging.getLogger(__name__)

__all__ = ["estimate_figures", "prediction_figures", "prediction_error_figure", "write_figures"]

_ANGLES = ("pitch", "roll", "yaw")
#: per vessel: (length unit shown in figures, metres per unit, speed unit, m/s per unit)
#: a vessel's ``display_length_unit`` -> (length unit, metres per unit, speed unit, m/s per unit)
LENGTH_UNITS = {"ft": ("ft", FT, "ft/s", FT), "m": ("m", 1.0, "m/s", 1.0)}
_SI_UNITS = ("m", 1.0, "m/s", 1.0)
#: the ±σ band: visible over the lines, edges drawn
BAND_ALPHA = 0.3


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _units(result) -> tuple[str, float, str, float]:
    unit = (getattr(result, "meta", {}) or {}).get("vessel", {}).get("display_length_unit")
    if unit is None:  # a Result-like object without the run's vessel description: ask the scenario's vessel
        unit = getattr(vessel_object(result.scenario), "display_length_unit", "m")
    return LENGTH_UNITS.get(unit, _SI_UNITS)


def _scale(dof: str, result=None) -> tuple[float, str]:
    """(factor from SI, unit) of a DOF's plot: degrees for angles, the vessel's length unit otherwise."""
    if dof.split(".")[0] in _ANGLES:
        return 180.0 / math.pi, "deg"
    unit, per, _, _ = _units(result) if result is not None else _SI_UNITS
    return 1.0 / per, unit


def conditions(result) -> str:
    """The truth's conditions for a title, in the vessel's display units:
    ``U = 15.5 ft/s, φ = 45° (0 = head seas), Hs = 10 ft, ωm = 0.72 rad/s, model-consistent``."""
    scn = result.scenario
    lu, lf, su, sf = _units(result)
    s = scn.truth.sea
    return (f"U = {scn.truth.speed_m_s / sf:.3g} {su}, φ = {math.degrees(s.heading_rad):.3g}° (0 = head seas), "
            f"Hs = {s.hs_m / lf:.3g} {lu}, ωm = {s.wm_rad_s:.3g} rad/s, {scn.truth.fidelity}")


def _title(ax, result, text: str) -> None:
    ax.set_title(f"{text} — {result.scenario.name}\n{conditions(result)}", fontsize=8.5)


def _legend(ax, **kw) -> None:
    """The legend outside the axes, to the right: it never covers data."""
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, frameon=False, **kw)


def _fig_name(result, kind: str, dof: str, default: str) -> tuple[str, str]:
    num = result.scenario.report_figures.get(kind, {}).get(dof)
    return (f"fig{num}_{dof}_{default}.png", f"(report Fig {num}) ") if num else (f"{dof}_{default}.png", "")


def _save(fig, path: Path) -> Path:
    """Save atomically (:func:`shipcast.fs.atomic_path`: unique temporary name, mode 0644)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path


def estimate_figures(result: Any, out_dir: str | Path, *, window_s: float = 100.0) -> list[Path]:
    """Truth vs estimate vs measurement, one PNG per DOF, over ``window_s`` s from the scoring start."""
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    a, _ = named_series(result)
    t = a["t"]
    t0 = result.scenario.scoring.skip_s
    sel = (t >= t0) & (t <= t0 + window_s)
    paths = []
    for dof in result.dofs:
        if f"truth.{dof}" not in a or f"est.{dof}" not in a:
            continue
        k, unit = _scale(dof, result)
        fname, tag = _fig_name(result, "estimate", dof, "estimate")
        fig, ax = plt.subplots(figsize=(9.5, 3.4))
        if f"meas.{dof}" in a and np.isfinite(a[f"meas.{dof}"][sel]).any():
            ax.plot(t[sel], k * a[f"meas.{dof}"][sel], color="0.75", lw=0.7, label="measurement")
        ax.plot(t[sel], k * a[f"truth.{dof}"][sel], color="k", lw=1.2, label="truth")
        ax.plot(t[sel], k * a[f"est.{dof}"][sel], "r:", lw=1.4, label="Kalman estimate")
        if f"sigma.{dof}" in a:
            e, s = a[f"est.{dof}"][sel], a[f"sigma.{dof}"][sel]
            ax.fill_between(t[sel], k * (e - s), k * (e + s), color="r", alpha=BAND_ALPHA, lw=0.4,
                            edgecolor="r", label="estimate ± σ")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{dof} ({unit})")
        _title(ax, result, f"{tag}{dof}: truth, estimate and measurement")
        _legend(ax)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        paths.append(_save(fig, out / fname))
        plt.close(fig)
    return paths


def prediction_figures(result: Any, out_dir: str | Path, *, before_s: float = 40.0) -> list[Path]:
    """Prediction from the fan's issue time ``fan.t0``: truth, estimate before, prediction ± σ after."""
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    a, x = named_series(result)
    if "fan.t" not in x:
        return []
    t = a["t"]
    ft = x["fan.t"]
    t0 = float(ft[0])
    sel = (t >= t0 - before_s) & (t <= ft[-1])
    paths = []
    for dof in result.dofs:
        k, unit = _scale(dof, result)
        for kind, key, label in (("prediction", "mean", "prediction from the Kalman estimate"),
                                 ("perfect_prediction", "perfect_mean", "prediction from the true state")):
            if f"fan.{dof}.{key}" not in x:
                continue
            fname, tag = _fig_name(result, kind, dof, kind)
            sig = x[f"fan.{dof}.{'sigma' if key == 'mean' else 'perfect_sigma'}"]
            m = x[f"fan.{dof}.{key}"]
            fig, ax = plt.subplots(figsize=(9.5, 3.4))
            ax.plot(t[sel], k * a[f"truth.{dof}"][sel], "k", lw=1.2, label="truth")
            if key == "mean" and f"est.{dof}" in a:
                before = sel & (t <= t0)
                ax.plot(t[before], k * a[f"est.{dof}"][before], "b:", lw=1.3, label="Kalman estimate")
            ax.plot(ft, k * m, "r--", lw=1.4, label=label)
            ax.fill_between(ft, k * (m - sig), k * (m + sig), color="r", alpha=BAND_ALPHA, lw=0.4, edgecolor="r",
                            label="± σ (eq 80)")
            ax.axvline(t0, color="0.5", lw=0.8)
            ax.set_xlabel("time (s)")
            ax.set_ylabel(f"{dof} ({unit})")
            _title(ax, result, f"{tag}{dof}: prediction issued at t = {t0:g} s")
            _legend(ax)
            ax.grid(alpha=0.3)
            fig.tight_layout()
            paths.append(_save(fig, out / fname))
            plt.close(fig)
    return paths


def prediction_error_figure(result: Any, out_dir: str | Path) -> Path | None:
    """Prediction error / RMS motion against horizon: measured (solid) beside theory (dashed)."""
    _, x = named_series(result)
    if "curve.tau" not in x:
        return None
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tau = x["curve.tau"]
    fig, ax = plt.subplots(figsize=(8.5, 4.2))
    for i, dof in enumerate(result.dofs):
        col = f"C{i}"
        if f"curve.empirical.{dof}" in x:
            ax.plot(tau, x[f"curve.empirical.{dof}"], color=col, lw=1.5, label=f"{dof} measured")
        if f"curve.theory.{dof}" in x:
            ax.plot(tau, x[f"curve.theory.{dof}"], color=col, ls="--", lw=1.0, label=f"{dof} theory (eq 80b)")
    thr = result.scenario.predictor.threshold
    ax.axhline(thr, color="0.4", lw=0.8, ls=":")
    ax.set_xlabel("prediction time τ (s)")
    ax.set_ylabel("RMS prediction error / RMS motion")
    ax.set_ylim(0, 1.2)
    _title(ax, result, "prediction error vs horizon")
    _legend(ax)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    p = _save(fig, out / "prediction_error_vs_horizon.png")
    plt.close(fig)
    return p


def write_figures(result: Any, out_dir: str | Path) -> list[Path]:
    """All of the above; returns the paths written."""
    paths = estimate_figures(result, out_dir) + prediction_figures(result, out_dir)
    p = prediction_error_figure(result, out_dir)
    if p is not None:
        paths.append(p)
    LOG.info("wrote %d figures to %s", len(paths), out_dir)
    return paths
