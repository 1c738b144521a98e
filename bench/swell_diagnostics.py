"""Why adaptive-kf's NEES stays out of band on the MuJoCo short-crested swell: three diagnostics.

    PYTHONPATH=src python bench/swell_diagnostics.py [--seeds 6]

On the bench's swell records (bench_adaptive.SWELL_SEAS, sway-roll-yaw 45°, 30 min, seeds 2+k), adaptive-kf
from its default guess (default params), scored after 10 min:

1. **Where the error is**: each DOF's error variance per encounter-frequency band (Welch), beside the truth's
   motion variance there.
2. **What full-matrix covariance matching could buy at best**: the NEES with the filter's sway-roll 2×2 block
   replaced by the errors' own empirical covariance over the scored window (an oracle: no estimator can
   know it better), the yaw rows left as the filter's.
3. **Does the likelihood want a second system?**  The Whittle log-likelihood of the first 15 min (before the
   ramp) under the report's model family: the one-system fit and two-system models at the truth's wind sea
   and swell, each with its scales (and the model-error q) fitted.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from scipy.signal import welch

from bench_adaptive import DOFS, DT, SWELL_SEAS, U, run_adaptive, scores, truth_record
from shipcast.estimation.sea.likelihood.whittle import (HANN_INFLATION, fit_scale_and_model_error, model_error_inputs, periodogram,
                                         smear, unit_response, whittle_loglik)
from shipcast.estimation.sea.likelihood.systems import combine_systems
from shipcast.vessel.dd963 import DD963Vessel

G = "sway-roll-yaw"
BANDS = [(0.0, 0.15), (0.15, 0.3), (0.3, 0.45), (0.45, 0.6), (0.6, 0.8), (0.8, 1.2), (1.2, 31.4)]


def nees(e, cov):
    return float(np.einsum("ni,ni->n", e, np.linalg.solve(cov, e[:, :, None])[:, :, 0]).mean())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=6)
    args = ap.parse_args()
    sea = SWELL_SEAS["short-crested swell (bench case)"]
    vessel = DD963Vessel()

    def mk(wm, phi_deg):
        return vessel.filter_model(G, speed_m_s=U[G], heading_rad=math.radians(phi_deg), hs_m=1.0, wm_rad_s=wm)

    print("\n### 1-2. error by band (seed 2+k) and the sway-roll oracle\n")
    print("| seed | NEES | error/σ | NEES, sway-roll block = the errors' own | yaw error variance share per band "
          + " / ".join(f"{a:g}–{b:g}" for a, b in BANDS) + " rad/s | truth's yaw share |")
    print("|---|---|---|---|---|---|")
    recs = []
    for k in range(args.seeds):
        z, y = truth_record(G, fidelity="realistic-sea", heading=math.radians(45), minutes=30, seed=2 + k, sea=sea)
        recs.append(z)
        r = run_adaptive(G, z)
        sc = scores(r["mean"], r["cov"], y)
        sl = slice(int(600 / DT), None)
        e, cov = r["mean"][sl] - y[sl], r["cov"][sl]
        Se = e.T @ e / len(e)
        c2 = cov.copy()
        c2[:, :2, :2] = Se[:2, :2]
        f, P = welch(e, fs=1 / DT, nperseg=4096, axis=0)
        _, Py = welch(y[sl], fs=1 / DT, nperseg=4096, axis=0)
        w = 2 * math.pi * f
        share = [P[(w >= a) & (w < b), 2].sum() / P[:, 2].sum() for a, b in BANDS]
        share_y = [Py[(w >= a) & (w < b), 2].sum() / Py[:, 2].sum() for a, b in BANDS]
        print(f"| {2 + k} | {sc['nees']:.2f} | {np.round(sc['err_sigma'], 3).tolist()} | {nees(e, c2):.2f} | "
              + " / ".join(f"{v:.2f}" for v in share) + " | " + " / ".join(f"{v:.2f}" for v in share_y) + " |",
              flush=True)

    print("\n### 3. Whittle log-likelihood of t = 0–900 s (2 windows of 600 s, 50 % overlap), report forces\n")
    print("| seed | model | log-likelihood | Hs (m) per system | q (sway, roll, yaw) |")
    print("|---|---|---|---|---|")
    r = run_adaptive(G, recs[0][:3000])
    est = r["est"]
    bins, kern, Nd = est.identifier.bins, est.identifier.lattice.kernel(), est.identifier.noise_density
    models = {"one system 0.55 rad/s, 62° (adaptive-kf's fit)": mk(0.55, 62),
              "one system 0.72 rad/s, 45° (the wind sea alone)": mk(0.72, 45),
              "two: 0.72/45° + 0.40/80° (the truth's wind sea and swell)": combine_systems(mk(0.72, 45), mk(0.40, 80)),
              "two: 0.68/45° + 0.40/80°": combine_systems(mk(0.68, 45), mk(0.40, 80))}
    for k, z in enumerate(recs[:3]):
        segs = np.stack([periodogram(z[i:i + 6000], bins)[0] for i in (0, 3000)])
        wgt = 1.5 / HANN_INFLATION
        for label, m in models.items():
            E = model_error_inputs(m, DOFS[G])
            R = unit_response(m, m.output_rows(DOFS[G]), bins.fine, inputs=np.hstack([m.G, E]),
                              intensity=np.concatenate([np.diag(m.W), np.ones(3)]))
            Ms = [smear(kern, R[:, :, a]) for a in range(R.shape[2])]
            th, _ = fit_scale_and_model_error(Ms, Nd, segs, weight=wgt, s0=5.0)
            ll = whittle_loglik(Ms, th, Nd, segs, weight=wgt)
            ns = m.G.shape[1]
            print(f"| {2 + k} | {label} | {ll:.1f} | {', '.join(f'{math.sqrt(v):.2f}' for v in th[:ns])} | "
                  f"{', '.join(f'{v:.2g}' for v in th[ns:])} |", flush=True)


if __name__ == "__main__":
    main()
