"""S-175 radiation fits, A∞ by both routes, and free decay of the Cummins truth against the FD model.

    .venv/bin/python bench/vessel_radiation_report.py

Prints the tables of docs/validation_vessel.md: per diagonal K_ii the fit order, normalised
error, stability, passivity, A∞ by Ogilvie (eq 63) and by the fitted state space (eq 71), the
off-diagonal fits; then heave, roll and pitch free decay (period and log-decrement) of the
MuJoCo Cummins truth beside the frequency-domain model's (eq 61 with initial conditions).
The same calls as tests/test_cummins_truth.py, with the figures printed.
"""
from __future__ import annotations

import numpy as np
from shipcast.paths import model_file
from shipcast.hydro import load_mss_mat
from shipcast.hydro.radiation import added_mass_infinity_ss
from shipcast.hydro.frequency_domain import free_decay_fd
from shipcast.truth.database.cummins import CumminsModel, CumminsTruth, free_decay, decay_metrics
db = load_mss_mat(model_file("s175", "s175.mat"))
model = CumminsModel.from_database(db); rad = model.radiation
names = "surge sway heave roll pitch yaw".split()
print("radiation states", rad.n_states, "fits", len(rad.fits))
w = db.freqs; band = (w >= 0.3) & (w <= 1.5)
a_ss = added_mass_infinity_ss(rad, w, db.added_mass[0])[band].mean(axis=0)
print("| DOF | order | K fit error | stable | passive | A∞ Ogilvie | A∞ state space | diff |")
for f in rad.fits:
    if f.i == f.j:
        i = f.i
        print(f"| {names[i]} | {f.order} | {100*f.fit_error:.2f} % | {f.stable} | {f.passive} | {rad.A_inf[i,i]:.4g} | {a_ss[i,i]:.4g} | {100*abs(a_ss[i,i]/rad.A_inf[i,i]-1):.2f} % |")
off = [(names[f.i], names[f.j], f.order, round(100*f.fit_error,2)) for f in rad.fits if f.i < f.j]
print("off-diagonal fits", off)
truth = CumminsTruth(model, dt=0.01)
for dof, k, x0, dur in (("heave", 2, 0.5, 60.0), ("roll", 3, 0.1, 200.0), ("pitch", 4, 0.02, 60.0)):
    td = free_decay(truth, dof=k, x0=x0, duration_s=dur)
    t = np.arange(1, int(dur / 0.05) + 1) * 0.05
    x = free_decay_fd(db, dof=dof, x0=x0, t=t, Bv=model.Bv)
    T_fd, d_fd, n = decay_metrics(t, x)
    print(f"| {dof} | {x0} | {td.period_s:.4f} | {T_fd:.4f} | {100*(td.period_s/T_fd-1):+.2f} % | {td.log_decrement:.4f} | {d_fd:.4f} | {100*(td.log_decrement/d_fd-1):+.2f} % | {td.n_peaks} |")

# Kramers-Kronig consistency of the data: Ogilvie's A-inf(w) per data frequency should be one matrix
from shipcast.hydro.radiation import added_mass_infinity, retardation  # noqa: E402

tk = np.arange(0.0, 60.0 + 0.025, 0.05)
a_w = added_mass_infinity(w, db.added_mass[0], retardation(w, db.damping[0], t=tk), tk)[band]
print("Ogilvie A-inf(w) over 0.3-1.5 rad/s, (max - min) / mean per diagonal:",
      {names[i]: f"{100 * np.ptp(a_w[:, i, i]) / abs(a_w[:, i, i].mean()):.1f} %" for i in range(6)})
print(f"roll restoring C44 = {db.restoring[0, 3, 3]:.4g} N m/rad")
