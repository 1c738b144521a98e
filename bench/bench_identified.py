"""The ``identified`` estimator's modal structure on model-consistent logs against the true-model Kalman predictor.

A log is simulated from the report's sway-roll-yaw model (15.5 ft/s, φ = 45°, Hs = 10 ft,
ωm = 0.72 rad/s; the report's sensor noise) with ``shipcast.estimation.simulate_sampled``; the
identified estimator fits on the first ``--fit-min`` minutes and is scored on the next
``--score-min`` minutes against the noise-free motions: RMS prediction error at 2, 5, 10 s as a
ratio to the true model's steady Kalman predictor on the same samples, and the 95 % band coverage
of the measured channel with the prediction σ combined with the estimator's own sensor-noise
variance R (the band ``replay`` tests against a log).

    PYTHONPATH=src python bench/bench_identified.py                       # 10 Hz, sway+roll+yaw
    PYTHONPATH=src python bench/bench_identified.py --dt 1 --channels roll,yaw
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from shipcast.estimation import Predictor, design_discrete, report_noise, run_filter, simulate_sampled
from shipcast.estimation.identify.identified import IdentifiedEstimator
from shipcast.estimation.protocol import EstimatorContext
from shipcast.io.logs import write_log
from shipcast.models import build_model
from shipcast.units import DEG, FT

HORIZONS = np.array([2.0, 5.0, 10.0])


def simulate(*, dt: float, channels: tuple[str, ...], n_fit: int, n_score: int, seed: int):
    model = build_model("sway-roll-yaw", speed=15.5 * FT, heading=45 * DEG, hs=10 * FT, wm=0.72)
    V = {c: report_noise("sway-roll-yaw")[c] for c in channels}
    rec = simulate_sampled(model, dt=dt, n_steps=n_fit + n_score, rng=np.random.default_rng(seed),
                           measured=channels, V=V)
    return model, V, rec


def true_predictions(model, V, rec, dt, channels):
    """The true model's steady Kalman filter and predictor: (mean (N, H, k), σ (H, k))."""
    d = design_discrete(model, measured=channels, V=V, dt=dt)
    fr = run_filter(d, rec.z, mode="steady")
    pr = Predictor(model, tau=HORIZONS, outputs=channels)
    return pr.predict(fr.x), pr.sigma(d.P_post)


def run_identified(rec, dt, channels, fit_s, **kw):
    est = IdentifiedEstimator(fit_until=fit_s, **kw)
    ctx = EstimatorContext(channels=channels, channel_units={}, noise_variance={}, dt_s=dt, outputs=channels,
                           group="sway-roll-yaw", speed_m_s=15.5 * FT)
    est.start(ctx, rng=np.random.default_rng(0))
    N, k = rec.z.shape
    pm = np.full((N, HORIZONS.size, k), np.nan)
    ps = np.full((N, HORIZONS.size, k), np.nan)
    t0 = time.perf_counter()
    t_fit = None
    for i in range(N):
        est.update(rec.t[i], rec.z[i])
        if est.filter is not None and t_fit is None:
            t_fit = time.perf_counter() - t0
        fc = est.predict(HORIZONS)
        pm[i], ps[i] = fc.mean, fc.sigma
    return est, pm, ps, t_fit, time.perf_counter() - t0 - t_fit


def score(rec, model, channels, dt, n_fit, pm_true, pm, ps, R_id):
    y = rec.y[:, [model.output_names.index(c) for c in channels]]
    out = {}
    for h, tau in enumerate(HORIZONS):
        s = int(round(tau / dt))
        sl = slice(n_fit, rec.t.size - s)
        e_true = y[n_fit + s:] - pm_true[sl, h]
        e_id = y[n_fit + s:] - pm[sl, h]
        ratio = np.sqrt((e_id ** 2).mean(0) / (e_true ** 2).mean(0))
        ez = rec.z[n_fit + s:] - pm[sl, h]
        cover = (np.abs(ez) <= 1.959964 * np.sqrt(ps[sl, h] ** 2 + R_id[None])).mean(0)
        cover_truth = (np.abs(e_id) <= 1.959964 * ps[sl, h]).mean(0)
        out[f"{tau:g}s"] = {c: {"error_ratio_to_true_kf": float(ratio[j]), "coverage95_measured": float(cover[j]),
                                "coverage95_truth": float(cover_truth[j])} for j, c in enumerate(channels)}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=0.1, help="sample period, s")
    ap.add_argument("--channels", default="sway,roll,yaw")
    ap.add_argument("--fit-min", type=float, default=30.0)
    ap.add_argument("--score-min", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-modes", type=int, default=6)
    ap.add_argument("--criterion", choices=("bic", "aic"), default="aic", help="order selection")
    ap.add_argument("--n-noises", type=int, default=None, help="white noises driving the modes (default 1)")
    ap.add_argument("--n-starts", type=int, default=1, help="starts tried for each new mode")
    ap.add_argument("--refit-every", default=None, help="refit period (e.g. 10min; default: fit once)")
    ap.add_argument("--refit-order", choices=("keep", "grow"), default="keep", help="a refit's order")
    ap.add_argument("--fit-window", default=None,
                    help="the refit window (default --fit-min: sliding; longer than the log: a growing window)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--export-log", default=None, metavar="FILE.csv",
                    help="only write the simulated log (channels, truth.<name> columns, design point) and stop")
    a = ap.parse_args(argv)
    channels = tuple(a.channels.split(","))
    n_fit, n_score = int(round(a.fit_min * 60 / a.dt)), int(round(a.score_min * 60 / a.dt))
    model, V, rec = simulate(dt=a.dt, channels=channels, n_fit=n_fit, n_score=n_score, seed=a.seed)
    if a.export_log:
        idx = [model.output_names.index(c) for c in channels]
        write_log(a.export_log, rec.t, {c: rec.z[:, j] for j, c in enumerate(channels)},
                  truth={c: rec.y[:, i] for c, i in zip(channels, idx)},
                  header={"model": "sway-roll-yaw", "speed_m_s": 15.5 * FT, "heading_rad": 45 * DEG, "hs_m": 10 * FT,
                          "wm_rad_s": 0.72, "seed": a.seed, "noise_variance_per_sample": {c: V[c] / a.dt for c in channels}})
        return None
    pm_true, _ = true_predictions(model, V, rec, a.dt, channels)
    est, pm, ps, t_fit, t_run = run_identified(rec, a.dt, channels, a.fit_min * 60, structure="modes",
                                                max_modes=a.max_modes,
                                                criterion=a.criterion, n_noises=a.n_noises,
                                                n_starts=a.n_starts, refit_every=a.refit_every,
                                                fit_window=a.fit_window, refit_order=a.refit_order)
    im = est.model
    res = {"refits": [{"t_s": f["t_s"], "n_modes": f["n_modes"]} for f in est.fits], "dt_s": a.dt, "channels": channels, "criterion": a.criterion, "fit_s": a.fit_min * 60, "score_s": a.score_min * 60,
           "seed": a.seed, "fit_wall_s": t_fit, "filter_predict_us_per_sample": 1e6 * t_run / (rec.t.size - n_fit),
           "n_modes": im.n_modes, "omega_rad_s": im.omega_rad_s.tolist(), "zeta": im.zeta.tolist(),
           "shaping_omega_rad_s": im.shaping_omega_rad_s, "shaping_zeta": im.shaping_zeta,
           "R_identified": im.R.tolist(), "R_true": [V[c] / a.dt for c in channels],
           "criterion_by_order": im.notes["criterion_by_order"],
           "scores": score(rec, model, channels, a.dt, n_fit, pm_true, pm, ps, im.R)}
    if a.json:
        print(json.dumps(res, indent=1))
    else:
        print(f"dt {a.dt} s, channels {','.join(channels)}: fit {t_fit:.1f} s, {im.n_modes} modes "
              f"ω {np.round(im.omega_rad_s, 3)} ζ {np.round(im.zeta, 3)}, shaping {im.shaping_omega_rad_s:.3f} "
              f"rad/s ζ {im.shaping_zeta:.3f}; filter+predict {res['filter_predict_us_per_sample']:.0f} µs/sample")
        for h, per in res["scores"].items():
            print(f"  {h:>4}: " + "  ".join(f"{c} ratio {v['error_ratio_to_true_kf']:.3f} cov {v['coverage95_measured']:.3f}"
                                            f" (truth {v['coverage95_truth']:.3f})" for c, v in per.items()))
    return res


if __name__ == "__main__":
    main()
