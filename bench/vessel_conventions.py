"""Frequency domain against the S-175 database's own motion RAOs: which convention does what.

    .venv/bin/python bench/vessel_conventions.py

Prints, per DOF and heading, the largest amplitude error (relative) and phase error (deg)
where |RAO| > 10 % of its max, over the database's own frequencies in 0.3–1.5 rad/s:

1. naive: the .mat's MRB, A, B, C as stored (about MSS's CO, Lpp/2), RAOs taken as given there;
2. shipcast: everything about the CG (the VERES motion point), potential damping only;
3. shipcast + the .mat's Bv (MSS's added viscous damping, taken at the lowest frequency);
4. forward speed: A, B at the wave frequency vs at the encounter frequency;
5. the roll row residual that no convention removes (VERES's own linearised roll damping).
"""

from __future__ import annotations

import numpy as np
import scipy.io as sio

from shipcast.paths import model_file
from shipcast.hydro import load_mss_mat
from shipcast.hydro.frequency_domain import band_frequencies, compare, solve_rao, solve_with

HEADS = (90, 135, 180)
DOFS = {"heave": 2, "roll": 3, "pitch": 4}


def _row(label, X_of_h, R_of_h):
    cells = []
    for h in HEADS:
        X, R = X_of_h(h), R_of_h(h)
        for k in DOFS.values():
            a = compare(X[:, k], R[:, k])
            cells.append(f"{100 * a.amp_rel_err:7.2f}% {a.phase_err_deg:6.1f}°")
    print(f"{label:<34s}" + " ".join(cells))


def main() -> None:
    path = model_file("s175", "s175.mat")
    db = load_mss_mat(path)
    w = band_frequencies(db)
    v = sio.loadmat(str(path), squeeze_me=True, struct_as_record=False)["vessel"]
    ih = {h: int(np.argmin(np.abs(np.degrees(db.headings) - h))) for h in HEADS}
    R = lambda h: db.rao("motion", omega=w, heading=np.radians(h))  # noqa: E731
    sel = np.searchsorted(db.freqs, w)
    print(f"S-175 at U = 0, {w.size} data frequencies {w[0]:.3f}..{w[-1]:.3f} rad/s; columns: "
          + ", ".join(f"{d} {h}°" for h in HEADS for d in DOFS))
    A_co = np.transpose(v.A[:, :, :, 0], (2, 0, 1))[sel]
    B_co = np.transpose(v.B[:, :, :, 0], (2, 0, 1))[sel]
    C_co = v.C[:, :, 0, 0]
    F_of = lambda h: db.force_rao[0, ih[h]][sel]  # noqa: E731  (about the CG: the file's forces)
    _row("1 naive (MRB, A, B, C about CO)", lambda h: solve_with(omega=w, M=v.MRB, A=A_co, B=B_co, C=C_co, F=F_of(h)), R)
    _row("2 about the CG, potential B", lambda h: solve_rao(db, omega=w, heading=np.radians(h), viscous=False), R)
    Bv = db.matrices(omega=[db.freqs[0]])["Bv"][0]
    _row("3 about the CG, B + Bv(.mat)", lambda h: solve_rao(db, omega=w, heading=np.radians(h), Bv=Bv), R)
    print("\nforward speed, heave/pitch at 130° and 180°, 0.3-1.0 rad/s (A, B at wave vs encounter frequency):")
    wl = band_frequencies(db, lo=0.3, hi=1.0)
    for iu in range(1, db.velocities.size):
        U = float(db.velocities[iu])
        cells = []
        for hd in (130, 180):
            h = np.radians(hd)
            Rr = db.rao("motion", omega=wl, heading=h, speed=U)
            m = db.matrices(omega=wl, speed=U)
            Xw = solve_with(omega=wl, M=db.mrb, A=m["A"], B=m["B"], C=m["C"], F=db.rao("force", omega=wl, heading=h, speed=U))
            Xe = solve_rao(db, omega=wl, heading=h, speed=U, viscous=False)
            for k in (2, 4):
                cells.append(f"{100 * compare(Xw[:, k], Rr[:, k]).amp_rel_err:7.1f}% -> "
                             f"{100 * compare(Xe[:, k], Rr[:, k]).amp_rel_err:5.2f}%")
        print(f"  U = {U:6.3f} m/s: heave130 {cells[0]}  pitch130 {cells[1]}  heave180 {cells[2]}  pitch180 {cells[3]}")
    print("\nroll row residual Z = (F - H X_db)_roll / X_db,roll with the potential A, B (N m/rad):")
    print(f"  {'ω rad/s':>8s} {'Re Z (90°)':>12s} {'Re Z (130°)':>12s} {'Im Z/ω (90°)':>13s} {'Im Z/ω (130°)':>14s}"
          f" {'roll.Bv44':>11s} {'Bv44 (.mat)':>11s}")
    Z = {}
    for hd in (90, 130):
        X, F = db.motion_rao[0, ih.get(hd, int(np.argmin(np.abs(np.degrees(db.headings) - hd))))], None
        j = int(np.argmin(np.abs(np.degrees(db.headings) - hd)))
        X, F = db.motion_rao[0, j], db.force_rao[0, j]
        H = (-db.freqs[:, None, None] ** 2 * (db.mrb + db.added_mass[0]) + 1j * db.freqs[:, None, None] * db.damping[0]
             + db.restoring[0])
        Z[hd] = (F - np.einsum("wij,wj->wi", H, X))[:, 3] / X[:, 3]
    rb = db.extras["roll.Bv44"][:, 0]
    for j in np.flatnonzero((db.freqs > 0.3) & (db.freqs < 1.3))[::3]:
        wj = db.freqs[j]
        print(f"  {wj:8.3f} {Z[90][j].real:12.4g} {Z[130][j].real:12.4g} {Z[90][j].imag / wj:13.4g} {Z[130][j].imag / wj:14.4g}"
              f" {rb[j]:11.4g} {db.viscous_damping[0, j, 3, 3]:11.4g}")


if __name__ == "__main__":
    main()
