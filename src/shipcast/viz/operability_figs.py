"""Polar diagrams of a sweep's operability (PNG): heading around, speed outwards.

Headings are the report's relative heading φ, head seas (0°) at the top and φ increasing clockwise, so
beam seas (90°) are on the right and following seas (180°) at the bottom.  One figure per
sea state (landing availability, 25 % horizon, estimation error, fraction of seeds within the deck
limits) and one of the scatter-weighted operability.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LOG = logging.getLogger(__name__)

__all__ = ["write_operability_figures"]

_KNOT = 1852.0 / 3600.0


def _edges(x: np.ndarray, lo: float | None = None) -> np.ndarray:
    """Cell edges around sorted centres ``x`` (half-way between neighbours; one value gets ±half a unit)."""
    x = np.asarray(x, float)
    if x.size == 1:
        w = 0.5 * (abs(x[0]) if x[0] else 1.0)
        e = np.array([x[0] - w, x[0] + w])
    else:
        mid = 0.5 * (x[1:] + x[:-1])
        e = np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])
    if lo is not None:
        e[0] = max(e[0], lo)
    return e


def _polar(ax, headings, speeds_kn, values, *, title: str, cmap: str, vmin=None, vmax=None, fmt="{:.2g}"):
    th = _edges(headings)
    if headings.min() >= 0.0 and headings.max() <= math.pi:  # keep the half plane of φ ∈ [0°, 180°]
        th = np.clip(th, 0.0, math.pi)
    r = _edges(speeds_kn, lo=0.0)
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    masked = np.ma.masked_invalid(values)
    mesh = ax.pcolormesh(th, r, masked, cmap=cmap, vmin=vmin, vmax=vmax, shading="flat")
    for j, U in enumerate(speeds_kn):
        for k, phi in enumerate(headings):
            v = values[j, k]
            if np.isfinite(v):
                ax.text(phi, U, fmt.format(v), ha="center", va="center", fontsize=6)
    ax.set_thetamin(math.degrees(th[0]))
    ax.set_thetamax(math.degrees(th[-1]))
    ax.set_rlim(0.0, r[-1])
    ax.set_title(title, fontsize=9)
    plt.colorbar(mesh, ax=ax, shrink=0.7, pad=0.1)


def write_operability_figures(op, out_dir: str | Path) -> list[Path]:
    """Write ``polar_sea<i>.png`` per sea state and ``operability_polar.png`` into ``out_dir``; returns the paths.

    ``op``: :class:`shipcast.testbench.campaign.operability.Operability`.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    c = op.cells
    hd = c.headings_rad
    kn = c.speeds_m_s / _KNOT
    paths = []
    for i in range(c.seas.shape[0]):
        hs, wm, p = c.seas[i]
        fig, axes = plt.subplots(2, 2, subplot_kw={"projection": "polar"}, figsize=(10, 9))
        pr = "" if not np.isfinite(p) else f", p = {p:.3g}"
        fig.suptitle(f"sea state {i}: Hs = {hs:.3g} m, ωm = {wm:.3g} rad/s{pr}  (heading φ, 0° = head seas; "
                     f"radius = speed, kn)", fontsize=10)
        _polar(axes[0, 0], hd, kn, c.landing_availability[i], title="landing-window availability (called safe)",
               cmap="viridis", vmin=0, vmax=1)
        _polar(axes[0, 1], hd, kn, c.horizon_s[i], title=f"horizon at 25 % of RMS, {op.signal} (s)",
               cmap="magma", vmin=0)
        _polar(axes[1, 0], hd, kn, c.estimation_error[i], title=f"estimation error / RMS, {op.signal}",
               cmap="cividis_r", vmin=0)
        lim = ", ".join(f"{k} {(f'{v:g} m/s' if k == 'heave_velocity' else f'{math.degrees(v):g}°')}"
                        for k, v in op.limits.items()) or "no limits"
        _polar(axes[1, 1], hd, kn, c.within_limits[i], title=f"within deck limits (RMS {lim}), fraction of seeds",
               cmap="RdYlGn", vmin=0, vmax=1)
        path = out / f"polar_sea{i}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    fig, ax = plt.subplots(subplot_kw={"projection": "polar"}, figsize=(6.5, 6))
    m, lo, hi = op.overall
    ci = "" if not np.isfinite(lo) else f" [{100 * lo:.1f}, {100 * hi:.1f}] (95 % CI over {op.n_seeds} seeds)"
    _polar(ax, hd, kn, 100 * op.polar, title=f"operability %, scatter-weighted; all cells {100 * m:.1f} %{ci}",
           cmap="RdYlGn", vmin=0, vmax=100, fmt="{:.0f}")
    path = out / "operability_polar.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    paths.append(path)
    LOG.info("wrote %d operability figures in %s", len(paths), out)
    return paths
