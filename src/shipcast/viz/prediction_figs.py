"""PNG figures of the report's chapter-5 covariance curves and the pole maps of Tables 4.1, 4.2, 4.4, 4.5.

The numbers come from :mod:`shipcast.estimation.report.tables` (``chapter5_curves``, ``pole_map_data``);
this module only draws them. :func:`write_table_plots` is what ``shipcast tables --plots DIR`` calls.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from ..fs import atomic_path, ensure_folder

LOG = logging.getLogger(__name__)

__all__ = ["plot_prediction_curves", "plot_pole_map", "write_table_plots"]

_TITLES = {
    "5.6": "Fig 5.6: RMS prediction error / RMS motion, heave and pitch (U = 21 ft/s, 0°, sea state 5)",
    "5.7": "Fig 5.7: RMS prediction error / RMS motion, sway, roll, yaw (U = 15.5 ft/s, 45°, sea state 5)",
    "5.12": "Fig 5.12: sway, actual ωm = 0.52, predictor ωm = 0.72 rad/s",
    "5.13": "Fig 5.13: roll, actual ωm = 0.52, predictor ωm = 0.72 rad/s",
    "5.14": "Fig 5.14: yaw, actual ωm = 0.52, predictor ωm = 0.72 rad/s",
    "5.15": "Fig 5.15: heave and pitch, non-minimum-phase zero omitted in the predictor",
}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    """Write the figure atomically (temporary file in the same folder, then os.replace)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path


def plot_prediction_curves(curves, *, title: str, path, threshold: float = 0.25) -> Path:
    """σ(τ)/RMS against τ for a list of PredictionCurve objects (one line per curve and output)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    styles = ("-", "--", ":", "-.")
    for i, c in enumerate(curves):
        for j, nm in enumerate(c.outputs):
            ax.plot(c.tau, c.ratio[:, j], styles[i % len(styles)], color=f"C{j}",
                    label=f"{nm}, {c.label}" if c.label else nm)
    ax.axhline(threshold, color="0.5", lw=0.8)
    ax.text(0.2, threshold, f"{100 * threshold:g} %", va="bottom", ha="left", color="0.4", fontsize=8)
    ax.set_xlabel("prediction time τ (s)")
    ax.set_ylabel("RMS error / RMS motion")
    ax.set_ylim(0, 1.4)
    ax.set_xlim(0, c.tau[-1])
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out


def plot_pole_map(ours, printed, *, title: str, path) -> Path:
    """Computed poles (dots) and printed poles (crosses) in the complex plane."""
    plt = _plt()
    ours, printed = np.asarray(ours), np.asarray(printed)
    fig, ax = plt.subplots(figsize=(5.5, 5))
    ax.plot(ours.real, ours.imag, "o", mfc="none", ms=8, label="shipcast")
    ax.plot(printed.real, printed.imag, "x", ms=7, color="C3", label="printed")
    ax.axvline(0, color="0.5", lw=0.8)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("Re (1/s)")
    ax.set_ylabel("Im (rad/s)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out


def _slug(text: str) -> str:
    keep = "".join(ch if ch.isalnum() else "_" for ch in text.lower())
    return "_".join(p for p in keep.split("_") if p)


def write_table_plots(directory) -> list[Path]:
    """Write Figs 5.6, 5.7, 5.12–5.15 and the pole maps into ``directory``; returns the paths."""
    from ..estimation.report.tables import chapter5_curves, pole_map_data
    directory = ensure_folder(directory, name="--plots")
    paths = []
    for fig, curves in chapter5_curves().items():
        paths.append(plot_prediction_curves(curves, title=_TITLES[fig],
                                            path=directory / f"fig_{fig.replace('.', '_')}.png"))
    for name, d in pole_map_data().items():
        paths.append(plot_pole_map(d["ours"], d["printed"], title=f"{name}: poles",
                                   path=directory / f"poles_{_slug(name)}.png"))
    LOG.info("wrote %d figures to %s", len(paths), directory)
    return paths
