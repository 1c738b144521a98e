"""Radiation figures like Fossen & Smogeli (2004) Figs 6, 8 and 9, for any vessel database.

* ``fig_added_mass_damping``: A_ii(ω) and B_ii(ω) for a set of DOFs — data points (circles),
  linear interpolation, the β/ω³ tail of eq (80) beyond the last frequency, the constant
  viscous Bv_ii the truth adds, and the fitted state-space model's
  A∞ − Im D_p(iω)/ω and Re D_p(iω) (eq 71) on top (Figs 8 and 9).
* ``fig_retardation``: K_ii(t) from eq (79) and the state-space impulse responses (Fig 6).

The numbers come from ``shipcast.hydro.radiation``; this module only draws them.
* ``fig_rao``: motion RAOs, amplitude and phase against ω, one curve per heading (the database's own
  RAOs where it has them, else the frequency-domain solution of its equations of motion).

``write_radiation_figures`` is what ``shipcast vessel validate --plots DIR`` calls, ``write_database_figures``
what ``shipcast vessel info --plots DIR`` calls.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from ..fs import atomic_path, ensure_folder

LOG = logging.getLogger(__name__)

__all__ = ["fig_added_mass_damping", "fig_retardation", "write_radiation_figures", "fig_rao", "write_database_figures"]

_NAMES = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:  # unique temporary name, mode 0644 like every other PNG
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    return path


def fig_added_mass_damping(db, radiation, *, dofs=(0, 1, 2), Bv=None, speed_index: int = 0, title: str = ""):
    """Figure with two rows (A_ii, B_ii) and one column per DOF index in ``dofs``; ``radiation`` None draws
    the data alone (no state-space model)."""
    from ..hydro.radiation import tail_coefficients

    plt = _plt()
    w = db.freqs
    A = db.added_mass[speed_index]
    B = db.damping[speed_index]
    beta = tail_coefficients(w, B)
    wf = np.linspace(0.05, max(2.0 * w[-1], 5.0), 800)
    Dp = None if radiation is None else radiation.freq_response(wf)
    fig, axes = plt.subplots(2, len(dofs), figsize=(4.2 * len(dofs), 6.4), squeeze=False)
    for c, i in enumerate(dofs):
        ax = axes[0, c]
        ax.plot(w, A[:, i, i], "o", mfc="none", label="data")
        ax.plot(w, A[:, i, i], "-", lw=0.8, label="interpolation")
        if radiation is not None:
            ax.plot(wf, radiation.A_inf[i, i] + Dp[:, i, i].imag / wf, "--", label="A∞ + Im Dp(iω)/ω (state space)")
            ax.axhline(radiation.A_inf[i, i], color="k", lw=0.6, ls=":", label="A∞ (Ogilvie)")
        ax.set_title(f"A{i + 1}{i + 1}  ({_NAMES[i]})")
        ax.set_xlabel("ω (rad/s)")
        ax = axes[1, c]
        hi = wf > w[-1]
        ax.plot(w, B[:, i, i], "o", mfc="none", label="data")
        ax.plot(np.r_[0.0, w], np.r_[0.0, B[:, i, i]], "-", lw=0.8, label="interpolation, B(0) = 0")
        ax.plot(wf[hi], beta[i, i] / wf[hi] ** 3, "-", lw=0.8, label="β/ω³ tail (eq 80)")
        if radiation is not None:
            ax.plot(wf, Dp[:, i, i].real + radiation.D_r[i, i], "--", label="Re Dp(iω) (state space)")
        if Bv is not None and Bv[i, i] != 0:
            ax.plot(wf, np.interp(wf, np.r_[0.0, w], np.r_[0.0, B[:, i, i]]) + Bv[i, i], ":",
                    label="B + Bv (viscous, constant)")
        ax.set_title(f"B{i + 1}{i + 1}  ({_NAMES[i]})")
        ax.set_xlabel("ω (rad/s)")
        ax.set_xlim(0, wf[-1])
    axes[0, 0].legend(fontsize=7)
    axes[1, 0].legend(fontsize=7)
    fig.suptitle(title or f"{db.name}: frequency-dependent added mass and potential damping (zero speed)")
    fig.tight_layout()
    return fig


def fig_retardation(radiation, *, title: str = "", t_max: float | None = None):
    """K_ii(t) (eq 79, trapezoid) and the state-space impulse responses, one panel per DOF."""
    plt = _plt()
    t = radiation.t
    Kh = radiation.impulse(t)
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.4))
    errs = {f.i: f for f in radiation.fits if f.i == f.j}
    for i, ax in enumerate(axes.ravel()):
        ax.plot(t, radiation.K[:, i, i], "-", label="K(t), eq (79)")
        ax.plot(t, Kh[:, i, i], "--", label="state space")
        f = errs.get(i)
        lab = f" order {f.order}, error {100 * f.fit_error:.2f} %" if f else " (not significant)"
        ax.set_title(f"K{i + 1}{i + 1}({_NAMES[i]}):{lab}", fontsize=9)
        ax.set_xlabel("t (s)")
        if t_max:
            ax.set_xlim(0, t_max)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title or "Retardation functions and their state-space models (cf. seed Fig 6)")
    fig.tight_layout()
    return fig


def write_radiation_figures(db, radiation, out_dir: Path, *, Bv=None) -> list[Path]:
    """Write ``added_mass_damping_123.png`` (Fig 8), ``added_mass_damping_456.png`` (Fig 9) and
    ``retardation.png`` (Fig 6) into ``out_dir``; returns the paths."""
    out = ensure_folder(out_dir, name="--plots")
    plt = _plt()
    paths = []
    for dofs, name in (((0, 1, 2), "added_mass_damping_123.png"), ((3, 4, 5), "added_mass_damping_456.png")):
        fig = fig_added_mass_damping(db, radiation, dofs=dofs, Bv=Bv)
        paths.append(_save(fig, out / name))
        plt.close(fig)
    fig = fig_retardation(radiation, t_max=min(float(radiation.t[-1]), 40.0))
    paths.append(_save(fig, out / "retardation.png"))
    plt.close(fig)
    return paths


def _rao_headings(db, max_n: int = 7) -> np.ndarray:
    """Up to ``max_n`` database headings (rad) spread over one side, 0..π or π..2π, whichever holds more of them (a
    symmetric hull's other side repeats; a WAMIT set's β = 360° − β_W lies on π..2π, and 0..π would keep only
    its head seas)."""
    h = np.asarray(db.headings)
    stbd = h[(h >= -1e-9) & (h <= np.pi + 1e-9)]
    port = h[(h >= np.pi - 1e-9) & (h <= 2 * np.pi + 1e-9)]
    half = port if port.size > stbd.size else stbd
    h = half if half.size else h
    return h[np.unique(np.round(np.linspace(0, h.size - 1, min(max_n, h.size))).astype(int))]


def fig_rao(db, *, dofs=(2, 3, 4), speed_index: int = 0, Bv=None, title: str = ""):
    """Two rows (|RAO|, phase in degrees) and one column per DOF index in ``dofs``, one curve per heading
    (``_rao_headings``); rotations in deg/m.  The database's motion RAOs, else ``solve_rao`` with ``Bv``."""
    from ..hydro.frequency_domain import solve_rao

    plt = _plt()
    w = db.freqs
    speed = float(db.velocities[speed_index])
    fig, axes = plt.subplots(2, len(dofs), figsize=(4.2 * len(dofs), 6.4), squeeze=False)
    src = "database motion RAOs" if db.motion_rao is not None else "frequency-domain solution"
    for h in _rao_headings(db):
        if db.motion_rao is not None:
            X = db.rao("motion", omega=w, heading=float(h), speed=speed)
        else:
            X = solve_rao(db, omega=w, heading=float(h), speed=speed, Bv=Bv)
        for c, i in enumerate(dofs):
            amp = np.abs(X[:, i]) * (np.degrees(1.0) if i >= 3 else 1.0)
            axes[0, c].plot(w, amp, "-", lw=1.0, label=f"β {np.degrees(h):.0f}°")
            axes[1, c].plot(w, np.degrees(np.angle(X[:, i])), ".", ms=3)
    for c, i in enumerate(dofs):
        axes[0, c].set_title(f"{_NAMES[i]} RAO ({'deg/m' if i >= 3 else 'm/m'})")
        axes[1, c].set_title(f"{_NAMES[i]} phase (deg)")
        axes[1, c].set_ylim(-180, 180)
        for r in (0, 1):
            axes[r, c].set_xlabel("ω (rad/s)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title or f"{db.name}: motion RAOs at {speed:g} m/s ({src}; β 180° = head seas)")
    fig.tight_layout()
    return fig


def write_database_figures(db, out_dir: Path, *, Bv=None) -> list[Path]:
    """Write ``rao_123.png``, ``rao_456.png`` (``fig_rao``) and ``added_mass_damping_123.png`` / ``_456.png``
    (the data, ``fig_added_mass_damping`` without a radiation model) into ``out_dir``; returns the paths."""
    out = ensure_folder(out_dir, name="--plots")
    plt = _plt()
    paths = []
    for dofs, tag in (((0, 1, 2), "123"), ((3, 4, 5), "456")):
        if db.motion_rao is not None or db.force_rao is not None:
            fig = fig_rao(db, dofs=dofs, Bv=Bv)
            paths.append(_save(fig, out / f"rao_{tag}.png"))
            plt.close(fig)
        if db.added_mass is not None and db.damping is not None:
            fig = fig_added_mass_damping(db, None, dofs=dofs, Bv=Bv)
            paths.append(_save(fig, out / f"added_mass_damping_{tag}.png"))
            plt.close(fig)
    return paths
