"""Is the ``identified`` model's yaw gap structural or statistical?  Fit the model class to the *true*
sampled spectrum (the infinite-data limit of the Whittle likelihood) or to the log's periodogram, growing
the order one mode at a time with several starts for each new mode, and score every order's best fit.

The log is bench/bench_identified.py's (the report's sway-roll-yaw model, 10 Hz, sway + roll + yaw, 30 min
to fit).  With ``--oracle`` the periodogram is replaced by the true model's sampled spectrum (its expected
value), so the likelihood differences printed are the *expected* log-likelihood gains of a 30-min record;
the fits are scored on the following ``--score-min`` minutes of the log as a ratio of RMS prediction error
to the true model's steady Kalman predictor (as in bench_identified.py).

    PYTHONPATH=src python bench/identified_structure.py --seed 3 --oracle --max-modes 3
    PYTHONPATH=src python bench/identified_structure.py --seed 3 --max-modes 4        # the log's periodogram
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_identified as B  # noqa: E402

from shipcast.estimation.identify import modes as I  # noqa: E402
from shipcast.estimation.identify.identified import IdentifiedEstimator  # noqa: E402
from shipcast.estimation.protocol import EstimatorContext  # noqa: E402

STARTS_RAD_S = (0.3, 0.5, 0.7, 0.9, 1.2, 1.6)


def _expected_periodogram(model, idx, R, dt, N, spec):
    """E[I_k] = Σ_|τ|<N (1 − |τ|/N) Γ(τ) e^{−iω_k τ} of the true model (Γ(τ) = C Φ^τ X Cᵀ + R δ_τ), at the
    Fourier frequencies, binned as ``spec`` (the fine bins one by one, the blocks summed)."""
    import scipy.linalg as sla

    from shipcast.linear.statespace import van_loan

    Qc = model.G @ model.W @ model.G.T
    Phi, _ = van_loan(model.A, Qc, dt)
    X = sla.solve_continuous_lyapunov(model.A, -Qc)
    C = model.C[idx]
    p = C.shape[0]
    gam = np.empty((N, p, p))
    M = X @ C.T
    for tau in range(N):
        gam[tau] = C @ M
        M = Phi @ M
    gam[0] += np.diag(R)
    a_tau = gam * (1.0 - np.arange(N) / N)[:, None, None]
    Af = np.fft.fft(a_tau, axis=0)
    EI = Af + np.conj(np.transpose(Af, (0, 2, 1))) - a_tau[0][None]
    EI = EI[1:(N - 1) // 2 + 1]
    theta = 2 * np.pi * np.arange(1, EI.shape[0] + 1) / N
    out = np.empty_like(spec.I_sum)
    k = 0
    for f in range(spec.theta.size):  # the same binning: consecutive runs of weight[f] bins
        w = int(spec.weight[f])
        out[f] = EI[k:k + w].sum(axis=0)
        k += w
    assert np.allclose(theta[:5], spec.theta[:5])
    return I._Spectrum(spec.theta, spec.weight, out, spec.n)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--oracle", action="store_true", help="fit the true sampled spectrum instead of the periodogram")
    ap.add_argument("--leaky-oracle", action="store_true",
                    help="fit the periodogram's expectation under the true model (the true spectrum seen through the "
                         "record's Fejér kernel): the leakage bias of the Whittle fit without the sampling noise")
    ap.add_argument("--max-modes", type=int, default=3)
    ap.add_argument("--n-noises", type=int, default=1)
    ap.add_argument("--score-min", type=float, default=60.0)
    a = ap.parse_args(argv)
    dt, ch, n_fit, n_score = 0.1, ("sway", "roll", "yaw"), 18000, int(round(a.score_min * 600))
    model, V, rec = B.simulate(dt=dt, channels=ch, n_fit=n_fit, n_score=n_score, seed=a.seed)
    idx = [model.output_names.index(c) for c in ch]
    Z = rec.z[:n_fit]
    mean = Z.mean(axis=0)
    Z = Z - mean
    scale = Z.std(axis=0)
    p, q = len(ch), a.n_noises
    spec = I._periodogram(Z, dt, 3.0, 200)
    if a.oracle:
        S_true = I._model_spectrum(model.A, model.G * np.sqrt(model.W[0, 0]), model.C[idx],
                                   np.array([V[c] / dt for c in ch]), dt, spec.theta)
        spec = I._Spectrum(spec.theta, spec.weight, S_true * spec.weight[:, None, None], spec.n)
    if a.leaky_oracle:
        spec = _expected_periodogram(model, idx, np.array([V[c] / dt for c in ch]), dt, n_fit, spec)
    pm_true, _ = B.true_predictions(model, V, rec, dt, ch)
    ctx = EstimatorContext(channels=ch, channel_units={}, noise_variance={}, dt_s=dt, outputs=ch,
                           group="sway-roll-yaw", speed_m_s=0.0)

    def score(par, th, nll):
        A, G, C, R = par.unpack(th)
        om, ze, ws, zs = par.modes(th)
        m = I.IdentifiedModel(channels=ch, A=A, G=G, C=C, omega_rad_s=om, zeta=ze, shaping_omega_rad_s=ws,
                              shaping_zeta=zs, R=R, mean=mean, dt_fit_s=dt, loglik=-nll, n_params=par.size,
                              n_samples=n_fit, bic=0.0, theta=th, n_noises=q, notes={"scale": scale.tolist()})
        est = IdentifiedEstimator(model=m)
        est.start(ctx, rng=np.random.default_rng(0))
        N = rec.t.size
        pm = np.full((N, B.HORIZONS.size, p), np.nan)
        ps = np.full_like(pm, np.nan)
        for i in range(N):
            est.update(rec.t[i], rec.z[i])
            fc = est.predict(B.HORIZONS)
            pm[i], ps[i] = fc.mean, fc.sigma
        sc = B.score(rec, model, ch, dt, n_fit, pm_true, pm, ps, m.R)
        return " | ".join(f"{h} " + " ".join(f"{v['error_ratio_to_true_kf']:.3f}" for v in per.values())
                          for h, per in sc.items())

    w_rad = spec.theta / dt
    diag = np.einsum("fjj->fj", spec.I_sum).real / spec.weight[:, None]
    par = I._Param(1, p, q, scale)
    w0 = float(w_rad[int(np.argmax((diag / scale ** 2).sum(axis=1)))])
    th0 = I.first_mode_start(w0, p, q)
    prev, nll = I._fit_order(spec, dt, th0, par, par.bounds(n_fit, dt), 400)
    print(f"{'oracle' if a.oracle else 'leaky oracle' if a.leaky_oracle else 'periodogram'}, seed {a.seed}; ratios sway roll yaw per horizon")
    print(f"1 mode: -loglik {nll:.1f}; {score(par, prev, nll)}", flush=True)
    for m in range(2, a.max_modes + 1):
        pp, par = I._Param(m - 1, p, q, scale), I._Param(m, p, q, scale)
        best = None
        for w_new in STARTS_RAD_S:
            lw, lz, kap, lws, lzs, c, bh, lr = pp.split(prev)
            c_new = np.hstack([c.reshape(p, pp.n), np.full((p, 1), 0.05), np.zeros((p, 1))])
            th0 = np.concatenate([lw, [math.log(w_new)], lz, [math.log(0.2)], kap, [0.1], lws, lzs, c_new.ravel(),
                                  np.vstack([bh.reshape(m - 1, q), np.full((1, q), 0.1)]).ravel(), lr])
            c0 = time.process_time()
            th, nll = I._fit_order(spec, dt, th0, par, par.bounds(n_fit, dt), 400)
            om, ze, ws, zs = par.modes(th)
            print(f"  {m} modes, new one started at {w_new} rad/s: -loglik {nll:.1f} ({time.process_time() - c0:.1f}"
                  f" CPU-s); ω {np.round(om, 3)} ζ {np.round(ze, 3)}, shaping {ws:.3f} ζ {zs:.3f}", flush=True)
            if best is None or nll < best[1]:
                best = (th, nll)
        prev = best[0]
        print(f"{m} modes: -loglik {best[1]:.1f}; {score(par, prev, best[1])}", flush=True)


if __name__ == "__main__":
    main()
