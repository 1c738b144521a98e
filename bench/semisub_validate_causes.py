"""Why the MSS semi-submersible missed ``vessel validate``'s 3 % / 3° in heave and roll: each candidate measured.

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=src python bench/semisub_validate_causes.py

``validate`` is deterministic: a multi-sine of the sweep frequencies in the MuJoCo Cummins truth, phasors by least
squares over a window of 6π/min Δω (300 s here), against the frequency-domain solve of the same database; the
error is the largest over the frequencies where |RAO| > 10 % of its maximum.  There is no sampling error to
compute.  The error splits exactly into (TD vs the truth's own linear Cummins model) × (that model vs FD):

* the first factor holds the time step, the run length (settling and leakage of the heave mode, ζ 0.0005,
  which rings for 1/(ζω_n) ≈ 7000 s) and the spectral estimate; it is measured at dt 0.01 and 0.005 s and with
  the window doubled;
* the second holds the radiation fit: its damping and added mass against the data, per matrix entry, and which
  entry's error moves the response (each replaced by the data in turn).

Headings are the database's β (180 = head seas; the WAMIT set's beam sea is 270°).  Prints Markdown.
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import numpy as np

from shipcast.cli.data.vessel import sweep_frequencies
from shipcast.hydro import load_wamit
from shipcast.hydro.frequency_domain import compare, solve_rao
from shipcast.truth.database.cummins import CumminsModel, CumminsTruth, regular_wave_sweep

SET = Path(__file__).resolve().parents[1] / "tests" / "data" / "wamit" / "semisub" / "semisub.1"
HEADINGS = (180.0, 225.0, 270.0)
DOFS = {"heave": 2, "roll": 3, "pitch": 4}


def excited(db, heading_deg: float, k: int) -> bool:
    """``validate``'s rule: the wave force on DOF k at this heading ≥ 1e-3 of its maximum over all headings."""
    F = np.abs(db.rao("force", omega=db.freqs, heading=math.radians(heading_deg))[:, k]).max()
    return bool(F >= 1e-3 * np.abs(db.force_rao[0][..., k]).max())


def linear_vs_fd(db, m, omega, heading_deg: float) -> dict:
    h = math.radians(heading_deg)
    X = solve_rao(db, omega=omega, heading=h, Bv=m.Bv)
    F = db.rao("force", omega=omega, heading=h)
    L = np.array([m.steady_state(float(w), f)[0] for w, f in zip(omega, F)])
    return {d: compare(L[:, k], X[:, k]) for d, k in DOFS.items()}


def worst_entry(db, m, *, omega: float, heading_deg: float, dof: int) -> str:
    """The matrix entry (A or B, i j) whose replacement by the data removes most of the model's response error."""
    iw = int(np.argmin(np.abs(db.freqs - omega)))
    w = db.freqs[iw]
    F = db.rao("force", omega=[w], heading=math.radians(heading_deg))[0]
    Dp = m.radiation.freq_response(np.array([w]))[0]
    Am, Bm = m.A_inf + Dp.imag / w, Dp.real
    Ad, Bd = db.added_mass[0][iw], db.damping[0][iw]

    def x(A, B):
        return np.linalg.solve(-w ** 2 * (m.M + A) + 1j * w * (B + m.Bv) + m.C, F)[dof]

    ref = x(Ad, Bd)
    base = abs(x(Am, Bm)) / abs(ref) - 1
    best = ("-", base)
    for i in range(6):
        for j in range(i, 6):
            for name, (P, Q) in (("A", (Am, Ad)), ("B", (Bm, Bd))):
                P2 = P.copy()
                P2[i, j], P2[j, i] = Q[i, j], Q[j, i]
                e = abs(x(P2, Bm) if name == "A" else x(Am, P2)) / abs(ref) - 1
                if abs(e) < abs(best[1]):
                    best = (f"{name}{i + 1}{j + 1}", e)
    return f"{100 * base:+.2f} % at {w:.4f} rad/s; with the data's {best[0]}: {100 * best[1]:+.2f} %"


def main() -> int:
    logging.disable(logging.WARNING)
    db = load_wamit(SET, ulen=1.0, g=9.81, lpp=115.0, beam=80.0, draught=21.0)
    models = {}
    for label, kw in (("time-domain fit (before)", dict(refit=False)), ("refitted to the data (after)", {})):
        t0 = time.perf_counter()
        models[label] = (CumminsModel.from_database(db, **kw), time.perf_counter() - t0)
    m_after = models["refitted to the data (after)"][0]
    omega = sweep_frequencies(db, lo=0.3, hi=1.5, Bv=m_after.Bv)
    print(f"semisub: {omega.size} sweep frequencies {omega[0]:.4f}-{omega[-1]:.4f} rad/s\n")
    print("Linear Cummins model vs FD (amplitude % / phase °; the radiation fit's share):\n")
    print("| fit | build s | " + " | ".join(f"{d} {h:g}" for d in DOFS for h in HEADINGS) + " |")
    print("|---|---|" + "---|" * (len(DOFS) * len(HEADINGS)))
    for label, (m, secs) in models.items():
        r = {h: linear_vs_fd(db, m, omega, h) for h in HEADINGS}
        print(f"| {label} | {secs:.0f} | " + " | ".join(
            "not excited" if not excited(db, h, DOFS[d]) else
            f"{100 * r[h][d].amp_rel_err:.2f} / {r[h][d].phase_err_deg:.2f}" for d in DOFS for h in HEADINGS) + " |")
    before = models["time-domain fit (before)"][0]
    print("\nWhich entry (before): heave 180° " + worst_entry(db, before, omega=0.3142, heading_deg=180.0, dof=2)
          + "; roll 270° " + worst_entry(db, before, omega=0.3142, heading_deg=270.0, dof=3)
          + "; roll 270° " + worst_entry(db, before, omega=0.8976, heading_deg=270.0, dof=3) + "\n")
    print("TD vs its own linear model (largest |TD/linear − 1|, %, the time-stepping and spectral-estimate share):\n")
    print("| truth | " + " | ".join(f"{d} {h:g}" for d in DOFS for h in HEADINGS) + " |")
    print("|---|" + "---|" * (len(DOFS) * len(HEADINGS)))
    for label, dt, window in (("dt 0.01 s, window 300 s", 0.01, None), ("dt 0.005 s", 0.005, None),
                              ("window 600 s", 0.01, 600.0)):
        tr = CumminsTruth(m_after, dt=dt)
        cells = []
        sws = {h: regular_wave_sweep(tr, db, omega=omega, heading=math.radians(h), window_s=window) for h in HEADINGS}
        for d, k in DOFS.items():
            for h in HEADINGS:
                a = compare(sws[h].td[:, k], sws[h].linear[:, k])
                cells.append("not excited" if not excited(db, h, k) else f"{100 * a.amp_rel_err:.2f}")
        print(f"| {label} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
