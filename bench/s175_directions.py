"""Convergence of the S-175 directional (short-crested) heave-pitch filter model in N_d (docs/validation_vessel.md).

For the shipped sea (JONSWAP Hs 5 m, ωp 0.56 rad/s, report heading 45°, cos-2s spreading s = 4) prints
σ_heave, σ_pitch, the zero-lag correlation ρ and the coherent fraction κ of heave
(:func:`shipcast.models.s175.spectral_summary`) for

* FD fine: the frequency-domain solution (exact A(ω), B(ω)) integrated over 721 directions;
* FD N_d: the same FD solution on the model's N_d-direction Gauss rule (the quadrature error alone);
* model N_d: the filter model's own spectra (rational sea, 6th-order force fits, constant A, B),

each with the model's rational sea spectrum ("rational") and with the truth's JONSWAP ("jonswap" rows: FD only).

    .venv/bin/python bench/s175_directions.py
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from shipcast.models.database.s175 import (S175ModelError, fd_directional_spectra, heave_pitch_model, model_spectra,
                                           s175_database, spectral_summary, spreading_quadrature)
from shipcast.sea.shaping import shaping_filter
from shipcast.sea.spectra import jonswap

HS, WP, PHI, S = 5.0, 0.56, math.radians(45.0), 4.0


def main(ns=(1, 2, 3, 4, 5, 7)) -> None:
    warnings.simplefilter("ignore")
    db = s175_database()
    w = np.linspace(db.freqs[0], db.freqs[-1], 1500)
    Sr = shaping_filter(hs=HS, wm=WP, speed=0.0, heading=PHI, g=db.g).spectrum
    Sj = lambda x: jonswap(x, hs=HS, wp=WP)  # noqa: E731
    row = lambda tag, d: print(f"| {tag} | {d['sigma_heave']:.4f} | {math.degrees(d['sigma_pitch']):.4f} | "  # noqa: E731
                               f"{d['rho']:+.3f} | {d['coherent_fraction_heave']:.3f} |")
    print("| case | σ heave m | σ pitch deg | ρ heave-pitch | κ heave |\n|---|---|---|---|---|")
    for name, sp in (("rational", Sr), ("jonswap", Sj)):
        row(f"FD fine (721 dirs), {name}", spectral_summary(fd_directional_spectra(db, w, heading=PHI, spectrum=sp, spreading_s=S), w))
        for n in ns:
            th, wt = spreading_quadrature(n, S)
            row(f"FD Gauss N_d={n}, {name}", spectral_summary(
                fd_directional_spectra(db, w, heading=PHI, spectrum=sp, spreading_s=S, thetas=th, weights=wt), w))
    for n in ns:
        try:
            m = heave_pitch_model(db, heading=PHI, hs=HS, wm=WP, directions=n, spreading_s=S)
        except S175ModelError as exc:  # a direction whose force fit cannot be bounded (docs/validation_vessel.md)
            print(f"| model N_d={n} | not buildable: {exc} | | | |")
            continue
        refit = ", ".join(f"d{i} {d} R {r:.3g}->{r2:.3g}" for i, d, r, r2 in m.meta["force_refits"])
        row(f"model N_d={n} ({m.n_states} states{'; refits: ' + refit if refit else ''})", spectral_summary(model_spectra(m, w), w))


if __name__ == "__main__":
    main()
