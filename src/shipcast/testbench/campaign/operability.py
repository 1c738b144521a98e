"""Operability of a sweep: per sea state, heading × speed polars of landing-window availability, the 25 %
horizon and the estimation error, and the operability against deck limits weighted by the scatter diagram.

Definitions (per case = one speed, heading, sea state and seed; statistics over the scoring window)

* **within limits**: every applied deck limit (:class:`shipcast.testbench.campaign.sweep.DeckLimits`) holds for the
  case's true motion: RMS roll ≤ limit, RMS pitch ≤ limit, RMS heave velocity ≤ limit.  The heave velocity
  is the deck point's vertical velocity when the scenario has one (the landing spot is where a helicopter
  meets the deck), else the origin's heave velocity.
* **landing availability**: the fraction of the time the predictor calls a landing window safe (the
  scenario's ``[predictor.deck_point]`` rule and margin).
* **horizon**: where the prediction error of the deck point's vertical motion (heave without a deck point)
  reaches 25 % of its RMS (``horizon25_empirical_s``); a seed whose error stays under 25 % over the whole
  curve (inf) is left out of the cell's mean, and the cell is NaN when every seed is.
* **estimation error**: RMS estimation error / RMS motion of the same signal.

The operability of one (speed, heading) is Σ_i p_i · 1[within limits in sea state i], p_i the scatter
diagram's probabilities (equal weights when the sweep gives none); the sweep's operability is its mean over
the (speed, heading) cells, i.e. every heading and speed of the sweep equally likely.  Both are computed
per seed, and reported as the mean over seeds with a Student-t 95 % confidence interval of that mean
(n_seeds − 1 degrees of freedom, clipped to [0, 1]; NaN with one seed): the seeds are independent records, so the spread over
seeds is the sampling error of the finite records.

Pure functions on columns (a mapping name → sequence, e.g. ``pyarrow.Table.to_pydict()``); no I/O.
"""

from __future__ import annotations

import csv
import io
import logging
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from scipy import stats

from .sweep import DeckLimits

LOG = logging.getLogger(__name__)

__all__ = ["motion_statistics", "CellStats", "Operability", "operability", "deck_signal"]


def motion_statistics(result) -> dict[str, dict[str, float]]:
    """{output: {"rms", "vel_rms"}} of a Result's true motions over its scoring window (SI).

    Velocities: the truth's own ``<dof>.vel``; the deck point's from the rigid-body small-angle kinematics
    of the model's deck outputs (vertical = heave + y·roll − x·pitch, lateral = sway − z·roll + x·yaw,
    differentiated: exact for the linear truths, first order in the angles otherwise).
    """
    scn = result.scenario
    td = result.truth_data
    out: dict[str, dict[str, float]] = {}
    t = np.asarray(result.t)
    valid = t >= scn.scoring.skip_s
    truth = dict(td.truth) if td is not None else {}
    vel = {d: np.asarray(truth[f"{d}.vel"], float) for d in ("heave", "pitch", "sway", "roll", "yaw")
           if f"{d}.vel" in truth}
    dp = scn.predictor.deck_point
    if dp is not None:
        if {"heave", "pitch"} <= set(vel) and (dp.y_m == 0.0 or "roll" in vel):
            vel["deck.vertical"] = vel["heave"] - dp.x_m * vel["pitch"] + (dp.y_m * vel["roll"] if dp.y_m else 0.0)
        if {"sway", "roll", "yaw"} <= set(vel):
            vel["deck.lateral"] = vel["sway"] - dp.z_m * vel["roll"] + dp.x_m * vel["yaw"]
    for name in result.scores.estimation:
        arr = result.series("truth", name)
        rms = float(np.std(arr[valid])) if arr is not None else math.nan
        v = vel.get(name)
        out[name] = {"rms": rms, "vel_rms": float(np.std(v[valid])) if v is not None and v.shape == t.shape
                     else math.nan}
    return out


def deck_signal(outputs: set[str]) -> str:
    """The signal the landing polars use: ``deck.vertical`` when present, else ``heave``."""
    return "deck.vertical" if "deck.vertical" in outputs else "heave"


@dataclass(frozen=True)
class CellStats:
    """Per (sea state, speed, heading): means over the seeds.  Arrays (n_sea, n_speed, n_heading)."""

    seas: np.ndarray  # (n_sea, 3): hs m, wm rad/s, probability (NaN = not given)
    speeds_m_s: np.ndarray
    headings_rad: np.ndarray
    n_seeds: np.ndarray
    within_limits: np.ndarray  # fraction of seeds within the deck limits
    landing_availability: np.ndarray
    horizon_s: np.ndarray
    estimation_error: np.ndarray
    roll_rms_rad: np.ndarray
    pitch_rms_rad: np.ndarray
    heave_velocity_rms_m_s: np.ndarray


@dataclass(frozen=True)
class Operability:
    """Operability against the deck limits: ``polar`` (n_speed, n_heading) mean over seeds of the scatter-
    weighted fraction, with its 95 % CI ``polar_lo``/``polar_hi``; ``overall`` (mean, lo, hi); the cells."""

    limits: Mapping[str, float]
    weights: np.ndarray
    polar: np.ndarray
    polar_lo: np.ndarray
    polar_hi: np.ndarray
    overall: tuple[float, float, float]
    n_seeds: int
    cells: CellStats
    signal: str

    def cells_csv(self) -> str:
        """CSV text: one line per sea state × speed × heading (degrees and knots for reading, SI beside)."""
        c = self.cells
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["sea_index", "hs_m", "wm_rad_s", "probability", "speed_m_s", "speed_kn", "heading_rad",
                    "heading_deg", "n_seeds", "within_limits", "landing_availability", f"horizon25_{self.signal}_s",
                    f"estimation_error_{self.signal}", "roll_rms_deg", "pitch_rms_deg", "heave_velocity_rms_m_s"])
        for i in range(c.seas.shape[0]):
            for j, U in enumerate(c.speeds_m_s):
                for k, phi in enumerate(c.headings_rad):
                    w.writerow([i, _g(c.seas[i, 0]), _g(c.seas[i, 1]), _g(c.seas[i, 2]), _g(U), _g(U / _KNOT),
                                _g(phi), _g(math.degrees(phi)), int(c.n_seeds[i, j, k]), _g(c.within_limits[i, j, k]),
                                _g(c.landing_availability[i, j, k]), _g(c.horizon_s[i, j, k]),
                                _g(c.estimation_error[i, j, k]), _g(math.degrees(c.roll_rms_rad[i, j, k])),
                                _g(math.degrees(c.pitch_rms_rad[i, j, k])), _g(c.heave_velocity_rms_m_s[i, j, k])])
        return buf.getvalue()

    def operability_csv(self) -> str:
        """CSV text: the operability % per speed × heading with its 95 % CI over seeds, then the overall line."""
        c = self.cells
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        lim = "; ".join(f"{k} {_limit_text(k, v)}" for k, v in self.limits.items()) or "none"
        w.writerow(["speed_m_s", "speed_kn", "heading_rad", "heading_deg", "operability_pct", "ci95_lo_pct",
                    "ci95_hi_pct", "n_seeds", "limits_rms"])
        for j, U in enumerate(c.speeds_m_s):
            for k, phi in enumerate(c.headings_rad):
                w.writerow([_g(U), _g(U / _KNOT), _g(phi), _g(math.degrees(phi)), _g(100 * self.polar[j, k]),
                            _g(100 * self.polar_lo[j, k]), _g(100 * self.polar_hi[j, k]), self.n_seeds, lim])
        m, lo, hi = self.overall
        w.writerow(["all", "all", "all", "all", _g(100 * m), _g(100 * lo), _g(100 * hi), self.n_seeds, lim])
        return buf.getvalue()


_KNOT = 1852.0 / 3600.0


def _g(x) -> str:
    x = float(x)
    return "nan" if math.isnan(x) else ("inf" if math.isinf(x) else f"{x:.6g}")


def _limit_text(k: str, v: float) -> str:
    return f"{v:g} m/s" if k == "heave_velocity" else f"{math.degrees(v):g} deg"


def _mean_ci(x: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over ``axis`` and its Student-t 95 % confidence interval (NaN with one sample)."""
    n = x.shape[axis]
    m = x.mean(axis=axis)
    if n < 2:
        nan = np.full_like(m, np.nan, dtype=float)
        return m, nan, nan
    half = stats.t.ppf(0.975, n - 1) * x.std(axis=axis, ddof=1) / math.sqrt(n)
    return m, m - half, m + half


def _index(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    u = np.unique(values)
    return u, np.searchsorted(u, values)


def operability(columns: Mapping[str, Sequence], *, limits: DeckLimits, seas: Sequence | None = None) -> Operability:
    """Aggregate a sweep's results table (``columns``: name → sequence, every row) into :class:`Operability`.

    ``seas``: the sweep's :class:`~shipcast.testbench.campaign.sweep.ScatterSea` list (for the probabilities and the sea
    states that have no completed case); default: those found in the table.  Failed cases are left out; a
    cell none of whose seeds completed is NaN.
    """
    col = {k: np.asarray(v) for k, v in columns.items()}
    ok = col["status"] == "ok"
    if not ok.any():
        raise ValueError("operability: the results table has no completed case")
    signal = deck_signal(set(col["output"][ok].tolist()))
    # one record per case: the deck signal's row at the first horizon carries every per-case value
    per_case: dict[int, dict[str, float]] = {}
    for r in np.flatnonzero(ok):
        ci = int(col["case_index"][r])
        d = per_case.setdefault(ci, {"speed": float(col["speed_m_s"][r]), "heading": float(col["heading_rad"][r]),
                                     "sea": int(col["sea_index"][r]), "seed": int(col["seed"][r]),
                                     "landing": float(col["landing_called_safe"][r])})
        out = col["output"][r]
        if out == "roll":
            d["roll"] = float(col["truth_rms"][r])
        elif out == "pitch":
            d["pitch"] = float(col["truth_rms"][r])
        if out == signal:
            d["heave_vel"] = float(col["truth_vel_rms"][r])
            d["horizon"] = float(col["horizon25_empirical_s"][r])
            d["est"] = float(col["est_rms_error"][r]) / float(col["truth_rms"][r])
    recs = list(per_case.values())
    speeds, ispeed = _index(np.array([d["speed"] for d in recs]))
    headings, ihead = _index(np.array([d["heading"] for d in recs]))
    seeds, iseed = _index(np.array([d["seed"] for d in recs]))
    if seas is None:
        sea_ids = np.unique([d["sea"] for d in recs])
        n_sea = int(sea_ids.max()) + 1
        sea_tab = np.full((n_sea, 3), np.nan)
        for r in np.flatnonzero(ok):
            i = int(col["sea_index"][r])
            sea_tab[i] = (col["hs_m"][r], col["wm_rad_s"][r], col["sea_probability"][r])
    else:
        n_sea = len(seas)
        sea_tab = np.array([(s.hs_m, s.wm_rad_s, np.nan if s.probability is None else s.probability) for s in seas])
    shape = (n_sea, speeds.size, headings.size, seeds.size)
    arr = {k: np.full(shape, np.nan) for k in ("within", "landing", "horizon", "est", "roll", "pitch", "heave_vel")}
    lim = limits.applied()
    for d, a, b, s in zip(recs, ispeed, ihead, iseed):
        idx = (d["sea"], a, b, s)
        checks = {"roll": d.get("roll", math.nan), "pitch": d.get("pitch", math.nan),
                  "heave_velocity": d.get("heave_vel", math.nan)}
        missing = [k for k in lim if not math.isfinite(checks[k])]
        if missing:
            raise ValueError(f"operability: case {d} has no {', '.join(missing)} RMS for the deck limits")
        arr["within"][idx] = float(all(checks[k] <= v for k, v in lim.items()))
        for k, src in (("landing", "landing"), ("horizon", "horizon"), ("est", "est"), ("roll", "roll"),
                       ("pitch", "pitch"), ("heave_vel", "heave_vel")):
            arr[k][idx] = d.get(src, math.nan)
    with np.errstate(invalid="ignore"):
        n_seeds = np.sum(np.isfinite(arr["within"]), axis=3)

        def cell_mean(x):
            x = np.where(np.isinf(x), np.nan, x) if x is arr["horizon"] else x
            cnt = np.sum(np.isfinite(x), axis=3)
            return np.where(cnt > 0, np.nansum(x, axis=3) / np.maximum(cnt, 1), np.nan)

        cells = CellStats(seas=sea_tab, speeds_m_s=speeds, headings_rad=headings, n_seeds=n_seeds,
                          within_limits=cell_mean(arr["within"]), landing_availability=cell_mean(arr["landing"]),
                          horizon_s=cell_mean(arr["horizon"]), estimation_error=cell_mean(arr["est"]),
                          roll_rms_rad=cell_mean(arr["roll"]), pitch_rms_rad=cell_mean(arr["pitch"]),
                          heave_velocity_rms_m_s=cell_mean(arr["heave_vel"]))
    p = sea_tab[:, 2]
    weights = p if np.all(np.isfinite(p)) else np.full(n_sea, 1.0 / n_sea)
    # per seed: scatter-weighted operability of each (speed, heading); NaN where a case is missing
    per_seed = np.einsum("i,ijks->jks", weights, arr["within"])  # (n_speed, n_heading, n_seed)
    polar, lo, hi = _mean_ci(np.moveaxis(per_seed, 2, 0), axis=0)
    overall_seed = per_seed.reshape(-1, seeds.size).mean(axis=0)  # headings and speeds equally likely
    m, l, h = _mean_ci(overall_seed[:, None], axis=0)
    # a fraction's interval is clipped to [0, 1] (the t-interval of 4 seeds of 0/1 values can leave it)
    lo, hi, l, h = (np.clip(x, 0.0, 1.0) for x in (lo, hi, l, h))
    if not np.all(np.isfinite(per_seed)):
        LOG.warning("operability: some cases are missing or failed; their cells and the overall figure are NaN")
    return Operability(limits=lim, weights=weights, polar=polar, polar_lo=lo, polar_hi=hi,
                       overall=(float(m[0]), float(l[0]), float(h[0])), n_seeds=int(seeds.size), cells=cells,
                       signal=signal)
