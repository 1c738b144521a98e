"""The figure of ``shipcast compare``: normalised prediction error against horizon, every estimator."""

from __future__ import annotations

import io
import math
from pathlib import Path


from ..io.results import atomic_write_bytes
from ..io.series_names import named_series

__all__ = ["prediction_error_comparison", "log_prediction_error_comparison"]


def prediction_error_comparison(comp, path: str | Path, *, threshold: float | None = None) -> Path:
    """One panel per DOF: RMS prediction error / RMS motion against horizon for each estimator of ``comp``
    (a :class:`shipcast.testbench.campaign.compare.ScenarioComparison`), with the threshold line."""
    scn = comp.scenario
    named = {name: named_series(r)[1] for name, r in comp.results.items()}
    dofs = [d for d in scn.vessel.dofs if any(f"curve.empirical.{d}" in x for x in named.values())]
    curves = {name: {d: (x["curve.tau"], x[f"curve.empirical.{d}"]) for d in dofs if f"curve.empirical.{d}" in x}
              for name, x in named.items()}
    s = scn.truth
    title = (f"{scn.name}: U = {s.speed_m_s:.3g} m/s, heading {math.degrees(s.sea.heading_rad):.0f}° "
             f"(0 = head seas), Hs {s.sea.hs_m:.3g} m, ωm {s.sea.wm_rad_s:.3g} rad/s, {s.fidelity}")
    return _panels(curves, dofs, scn.predictor.threshold if threshold is None else threshold, title, path)


def log_prediction_error_comparison(comp, path: str | Path, *, threshold: float = 0.25) -> Path:
    """The same figure for estimators replayed on one log (a
    :class:`shipcast.testbench.replay.log_compare.LogComparison`): one panel per channel, the error normalised
    by the RMS of the log's own future."""
    curves = {name: {c: (tau, curve[:, j]) for j, c in enumerate(comp.channels)}
              for name, (tau, curve) in comp.curves.items()}
    return _panels(curves, list(comp.channels), threshold, f"{comp.name}: replayed, scored on its own future", path)


def _panels(curves: dict[str, dict[str, tuple]], dofs: list[str], threshold: float, title: str,
            path: str | Path) -> Path:
    """The figure: ``curves`` {estimator: {dof: (tau (G,) s, normalised error (G,))}}, one panel per dof."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(dofs), figsize=(4.2 * len(dofs), 3.6), squeeze=False, sharey=True)
    for ax, d in zip(axes[0], dofs):
        for name, per in curves.items():
            if d in per:
                ax.plot(*per[d], lw=1.6, label=name)
        ax.axhline(threshold, color="0.4", lw=0.8, ls="--")
        ax.set_title(d)
        ax.set_xlabel("horizon τ (s)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("RMS prediction error / RMS motion")
    axes[0][-1].legend(loc="lower right", fontsize=8, framealpha=0.9)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return atomic_write_bytes(Path(path), buf.getvalue())
