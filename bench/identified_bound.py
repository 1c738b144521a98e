"""The Cramér–Rao bound on the ``identified`` model's prediction error, and the real fits against it.

1. θ*: the model class (``--modes`` modes, ``--n-noises``) fitted to the true model's *sampled spectrum* on the
   frequency bins of a ``--fit-min`` record (the infinite-data limit of the Whittle likelihood), order by order
   with several starts for each new mode.
2. The asymptotic covariance H⁻¹ K H⁻¹ of the maximum-likelihood θ̂ for that record
   (:func:`shipcast.estimation.identify.bounds.whittle_information`), scaled to 30, 60, 90 and 180 min.
3. ``--draws`` draws θ̂ ~ N(θ*, cov) (and the mean ~ its sample-mean distribution); each draw's *exact*
   prediction error on the true system (no simulation: :func:`predictor_mse`) as a ratio to the true model's
   optimal predictor.  Printed: median and 10 / 25 / 75 / 90 % quantiles per channel and horizon, and the
   share of draws within 5 %.
4. With ``--seeds``: real 30-min logs (bench/bench_identified.py's), fitted at the same order warm-started at θ*
   (the local maximum-likelihood fit the asymptotics describe) and by the default estimator (AIC, cold start),
   each fit's *exact* ratio: the empirical distribution to compare with 3.

    PYTHONPATH=src python bench/identified_bound.py                                   # 10 Hz, sway+roll+yaw
    PYTHONPATH=src python bench/identified_bound.py --dt 1 --channels roll,yaw --modes 2
    PYTHONPATH=src python bench/identified_bound.py --seeds 1-5
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_identified as BI  # noqa: E402

from shipcast.estimation.identify import modes as I  # noqa: E402
from shipcast.estimation.identify import bounds as IB  # noqa: E402
from shipcast.estimation import report_noise  # noqa: E402
from shipcast.models import build_model  # noqa: E402
from shipcast.units import DEG, FT  # noqa: E402

STARTS_RAD_S = (0.3, 0.5, 0.7, 0.9, 1.2, 1.6)
QUANTILES = (0.10, 0.25, 0.50, 0.75, 0.90)


def truth_system(dt, channels):
    model = build_model("sway-roll-yaw", speed=15.5 * FT, heading=45 * DEG, hs=10 * FT, wm=0.72)
    V = {c: report_noise("sway-roll-yaw")[c] for c in channels}
    return IB.SampledSystem.from_statespace(model, measured=channels, V=V, dt_s=dt)


def oracle_fit(spec, dt, scale, p, q, max_modes, log=print):
    """[(par, θ, nll)] per order 1 … max_modes, each new mode the best of several starts."""
    w_rad = spec.theta / dt
    diag = np.einsum("fjj->fj", spec.I_sum).real / spec.weight[:, None]
    par = I._Param(1, p, q, scale)
    w0 = float(w_rad[int(np.argmax((diag / scale ** 2).sum(axis=1)))])
    th0 = I.first_mode_start(w0, p, q)
    th, nll = I._fit_order(spec, dt, th0, par, par.bounds(spec.n, dt), 400)
    out = [(par, th, nll)]
    for m in range(2, max_modes + 1):
        pp, par = I._Param(m - 1, p, q, scale), I._Param(m, p, q, scale)
        best = None
        for w_new in STARTS_RAD_S:
            lw, lz, kap, lws, lzs, c, bh, lr = pp.split(out[-1][1])
            c_new = np.hstack([c.reshape(p, pp.n), np.full((p, 1), 0.05), np.zeros((p, 1))])
            th0 = np.concatenate([lw, [math.log(w_new)], lz, [math.log(0.2)], kap, [0.1], lws, lzs, c_new.ravel(),
                                  np.vstack([bh.reshape(m - 1, q), np.full((1, q), 0.1)]).ravel(), lr])
            th, nll = I._fit_order(spec, dt, th0, par, par.bounds(spec.n, dt), 600)
            if best is None or nll < best[1]:
                best = (th, nll)
        out.append((par, best[0], best[1]))
        log(f"  oracle {m} modes: -E[loglik] {best[1]:.2f} (gain {out[-2][2] - best[1]:.2f} nats over {m - 1}); "
            f"ω {np.round(par.modes(best[0])[0], 3)} ζ {np.round(par.modes(best[0])[1], 3)}")
    return out


def as_model(par, th, channels, scale, dt, n, mean):
    A, G, C, R = par.unpack(th)
    om, ze, ws, zs = par.modes(th)
    return I.IdentifiedModel(channels=channels, A=A, G=G, C=C, omega_rad_s=om, zeta=ze, shaping_omega_rad_s=ws,
                             shaping_zeta=zs, R=R, mean=mean, dt_fit_s=dt, loglik=0.0, n_params=par.size,
                             n_samples=n, bic=0.0, theta=th, n_noises=par.q, notes={"scale": scale.tolist()})


def report(store, key, r, title, ch, H):
    """Quantiles and the share within 5 % of ratios r (n, H, p), printed and kept in store[key]."""
    qs = np.quantile(r, QUANTILES, axis=0)
    within = (r < 1.05).mean(axis=0)
    store[key] = {"quantiles": {f"{qq:g}": qs[i].tolist() for i, qq in enumerate(QUANTILES)},
                  "share_within_5pct": within.tolist(), "n": int(r.shape[0])}
    print(f"  {title}: median [q10, q90] (share < 1.05)")
    for h, t in enumerate(H):
        print(f"    {t:>4g} s " + "  ".join(f"{c} {qs[2, h, j]:.3f} [{qs[0, h, j]:.3f}, {qs[4, h, j]:.3f}] "
                                           f"({within[h, j]:.2f})" for j, c in enumerate(ch)), flush=True)


def block_index(par, name, channels):
    """θ's indices of a named block: ``modes`` (ω, ζ, κ of the modes and the shaping oscillator), ``R``, or
    ``c:<channel>`` (that channel's output row).  (Not the noise gains b̂: at b̂ ≈ 0 fixing them leaves the mode
    scalings numerically singular.)"""
    o = np.cumsum((0,) + par.sizes)
    if name == "modes":
        return np.arange(o[0], o[5])
    if name == "R":
        return np.arange(o[7], o[8])
    if name.startswith("c:"):
        j = channels.index(name[2:])
        return o[5] + j * par.n + np.arange(par.n)
    raise SystemExit(f"--known: unknown block {name!r} (modes, R, c:<channel>)")


def known_cov(info, par, th, known):
    """J⁻¹ restricted to the parameters not in ``known`` (those known exactly: a prior that fixes them),
    with the per-mode invariances that survive (those with no component on a known parameter) projected out."""
    k = th.size
    free = np.ones(k, dtype=bool)
    free[known] = False
    o = np.cumsum((0,) + par.sizes)
    lw, lz, kap, lws, lzs, c, bh, lr = par.split(th)
    tang = []
    for i in range(par.m):  # mode i's scaling tangent; it survives where it moves no known parameter
        t = np.zeros(k)
        t[o[2] + i] = kap[i]
        cc = np.zeros((par.p, par.n))
        cc[:, 2 + 2 * i:4 + 2 * i] = -c.reshape(par.p, par.n)[:, 2 + 2 * i:4 + 2 * i]
        t[o[5]:o[6]] = cc.ravel()
        t[o[6] + i * par.q:o[6] + (i + 1) * par.q] = bh.reshape(par.m, par.q)[i]
        if not np.any(t[known]):
            tang.append(t[free])
    Jf = info.J[np.ix_(free, free)]
    basis = sla.null_space(np.array(tang)) if tang else np.eye(int(free.sum()))
    cov = np.zeros((k, k))
    cov[np.ix_(free, free)] = basis @ np.linalg.inv(basis.T @ Jf @ basis) @ basis.T
    return cov


def _seeds(text):
    if not text:
        return []
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=0.1, help="sample period, s")
    ap.add_argument("--channels", default="sway,roll,yaw")
    ap.add_argument("--fit-min", type=float, default=30.0, help="the record the information is computed for, min")
    ap.add_argument("--modes", type=int, default=3, help="the order of θ*")
    ap.add_argument("--n-noises", type=int, default=1)
    ap.add_argument("--draws", type=int, default=2000)
    ap.add_argument("--minutes", default="30,60,90,180", help="record lengths the bound is reported for, min")
    ap.add_argument("--bootstrap", type=int, default=0,
                    help="also this many maximum-likelihood fits to random periodograms per record length")
    ap.add_argument("--known", action="append", default=[],
                    help="also the Cramér–Rao bound with these blocks known exactly (modes, R, c:<channel>; "
                         "comma-separated; repeatable)")
    ap.add_argument("--seeds", default="", help="real fits on these bench seeds, e.g. 1-5")
    ap.add_argument("--json", default=None, metavar="FILE", help="write every number here")
    a = ap.parse_args(argv)
    dt, ch = a.dt, tuple(a.channels.split(","))
    H = BI.HORIZONS
    p, q = len(ch), a.n_noises
    n_fit = int(round(a.fit_min * 60 / dt))
    truth = truth_system(dt, ch)
    spec = IB.expected_spectrum(truth, IB.frequency_grid(n_fit, p, dt), dt)
    scale = np.sqrt(np.einsum("kn,nm,km->k", truth.C, truth.X, truth.C) + truth.R)
    c0 = time.process_time()
    fits = oracle_fit(spec, dt, scale, p, q, a.modes)
    par, th_fit, _ = fits[-1]
    th_star, nll_star = IB.pseudo_true(par, th_fit, dt_s=dt, spec_true=spec, n_samples=n_fit)
    print(f"  θ* polished: -E[loglik] {nll_star:.2f} ({fits[-2][2] - nll_star:.2f} nats over {a.modes - 1} modes)")
    star = IB.SampledSystem.from_identified(as_model(par, th_star, ch, scale, dt, n_fit, np.zeros(p)))
    opt = IB.optimal_predictor_mse(truth, dt_s=dt, horizons_s=H)
    ratio_star = np.sqrt(IB.predictor_mse(truth, star, dt_s=dt, horizons_s=H) / opt)
    print(f"dt {dt} s, {','.join(ch)}; θ*: {a.modes} modes, n_noises {q}, {par.size} parameters ({par.m} invariant), "
          f"oracle fits {time.process_time() - c0:.0f} CPU-s")
    print("  θ*'s own ratio (the class's bias): " + " | ".join(
        f"{t:g} s " + " ".join(f"{c} {ratio_star[h, j]:.4f}" for j, c in enumerate(ch)) for h, t in enumerate(H)))
    info = IB.whittle_information(par, th_star, dt_s=dt, spec_true=spec)
    sd_rel = np.sqrt(np.diag(info.cov))
    print(f"  information: J vs H relative difference {np.abs(info.J - info.H).max() / np.abs(info.H).max():.2e}, "
          f"K vs H {np.abs(info.K - info.H).max() / np.abs(info.H).max():.2e}; largest σ(θ) {sd_rel.max():.3g}")
    rng = np.random.default_rng(20261215)
    res = {"dt_s": dt, "channels": ch, "modes": a.modes, "n_noises": q, "theta_star": th_star.tolist(),
           "ratio_theta_star": ratio_star.tolist(), "bound": {}, "fits": {}}
    for minutes in [float(s) for s in a.minutes.split(",")]:
        n = int(round(minutes * 60 / dt))
        r = IB.ratio_draws(truth, par, th_star, info.cov_for(n), dt_s=dt, horizons_s=H, n_draws=a.draws, rng=rng,
                           mean_cov=IB.sample_mean_covariance(truth, dt_s=dt, n_samples=n))
        mean_cov = IB.sample_mean_covariance(truth, dt_s=dt, n_samples=n)
        for label, cr in (("Cramér–Rao J⁻¹", True), ("MLE sandwich H⁻¹KH⁻¹", False)):
            lb = np.sqrt(IB.local_excess_bound(truth, par, th_star, info.cov_for(n, cramer_rao=cr), dt_s=dt,
                                               horizons_s=H, mean_cov=mean_cov))
            res.setdefault("local", {}).setdefault(label, {})[f"{minutes:g}"] = lb.tolist()
            print(f"  {minutes:g} min, second-order √E[MSE]/MSE_opt, {label}: " + " | ".join(
                f"{t:g} s " + " ".join(f"{c} {lb[h, j]:.3f}" for j, c in enumerate(ch)) for h, t in enumerate(H)))
        for kn in a.known:
            idx = np.concatenate([block_index(par, b, ch) for b in kn.split(",")])
            lb = np.sqrt(IB.local_excess_bound(truth, par, th_star, known_cov(info, par, th_star, idx) * (n_fit / n),
                                               dt_s=dt, horizons_s=H, mean_cov=mean_cov))
            res.setdefault("known", {}).setdefault(kn, {})[f"{minutes:g}"] = lb.tolist()
            print(f"  {minutes:g} min, second-order, Cramér–Rao with {kn} known: " + " | ".join(
                f"{t:g} s " + " ".join(f"{c} {lb[h, j]:.3f}" for j, c in enumerate(ch)) for h, t in enumerate(H)))
        report(res["bound"], f"{minutes:g}", r, f"{minutes:g} min, θ ~ N(θ*, H⁻¹KH⁻¹)", ch, H)
        if a.bootstrap:
            c0 = time.process_time()
            spec_n = IB.expected_spectrum(truth, IB.frequency_grid(n, p, dt), dt)
            thetas = IB.bootstrap_fits(par, th_star, dt_s=dt, spec_true=spec_n, n_fits=a.bootstrap, rng=rng)
            means = rng.standard_normal((a.bootstrap, p)) @ np.linalg.cholesky(
                IB.sample_mean_covariance(truth, dt_s=dt, n_samples=n)).T
            r = IB.ratios_of(truth, par, thetas, dt_s=dt, horizons_s=H, means=means)
            report(res.setdefault("bootstrap", {}), f"{minutes:g}", r,
                   f"{minutes:g} min, ML fits to {a.bootstrap} random periodograms ({time.process_time() - c0:.0f} CPU-s)",
                   ch, H)
    for seed in _seeds(a.seeds):
        model_ss, V, rec = BI.simulate(dt=dt, channels=ch, n_fit=n_fit, n_score=int(round(3600 / dt)), seed=seed)  # the bench log
        t, z = rec.t[:n_fit], rec.z[:n_fit]
        row = {}
        start = as_model(par, th_star, ch, scale, dt, n_fit, np.zeros(p))
        for label, kw in (("warm at θ*", {"start": start, "n_noises": q}),
                          ("default (AIC, cold)", {"max_modes": 6, "n_noises": q})):
            c0 = time.process_time()
            m = I.identify_modes(t, z, channels=ch, **kw)
            r = np.sqrt(IB.predictor_mse(truth, IB.SampledSystem.from_identified(m), dt_s=dt, horizons_s=H) / opt)
            row[label] = {"n_modes": m.n_modes, "ratio": r.tolist()}
            print(f"  seed {seed} {label}: {m.n_modes} modes ({time.process_time() - c0:.0f} CPU-s): " + " | ".join(
                f"{tt:g} s " + " ".join(f"{c} {r[h, j]:.3f}" for j, c in enumerate(ch)) for h, tt in enumerate(H)),
                flush=True)
        res["fits"][str(seed)] = row
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)
    return res


if __name__ == "__main__":
    main()
