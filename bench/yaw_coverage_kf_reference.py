"""Experiment (issue 21, yaw coverage): the default's 95 % band with σ from residuals against a Kalman
filter's filtered estimate instead of the noisy measurement.

For each scenario: one truth, `default` and `report-kf` run on it by the project's compare machinery
(shipcast.testbench.campaign.compare.compare_scenario).  Per channel and horizon h (2/5/10 s):
  (a) the default's own σ (pred_sigma) as it is now;
  (b) σ²(n) = EW mean over s ≤ n (memory 900 s, the default's sigma_memory_s) of (f(s|s−h) − x̂(s|s))² + P(s),
      x̂, P = report-kf's filtered estimate and variance; the band of f(t|t−h) uses σ² at its issue time t − h;
  (c) with --no-model: the default without its model component (as on a log), x̂ and P from `identified` and
      from `ar` (the default's own components, run alone with the default's parameters).
Also (b) without P, to show P's share.
Coverage by the project's band_coverage (truth target, R = 0), over compare's scored window.
Usage: PYTHONPATH=src python bench/yaw_coverage_kf_reference.py SCENARIO.toml [--seed N] [--duration S]
"""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from shipcast.estimation.baselines.combination_kernels import ew_filter
from shipcast.testbench.campaign.compare import compare_scenario, _target_errors
from shipcast.testbench.scenario.overrides import with_overrides
from shipcast.testbench.scenario.schema import load_scenario
from shipcast.testbench.scoring.statistics import band_coverage


def ew_causal_mean(x: np.ndarray, lam: float) -> np.ndarray:
    """EW mean of x over samples ≤ n (NaN samples skipped), normalised by the EW count: (N,).  The default's own
    exponentially weighted sum (``combination_kernels.ew_filter``) of the values and of the count."""
    ok = np.isfinite(x)
    both = ew_filter(np.column_stack([np.where(ok, x, 0.0), ok.astype(float)]), lam, np.zeros(2))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(both[:, 1] > 0, both[:, 0] / both[:, 1], np.nan)


def cell(r, d: str, h: float, start: float, xhat: np.ndarray, P: np.ndarray, lam: float, dt: float) -> dict:
    """(a), (b) and (b without P) for forecaster ``r``'s f(t|t−h) of ``d`` against the reference x̂, P (N,)."""
    x = r.series("truth", d)
    f = r.series("pred", d, h)  # f(t|t−h), on the target time t
    sa = r.series("pred_sigma", d, h)
    e = _target_errors(r, d, h, start)  # f − x, NaN outside the scored window
    k = int(round(h / dt))

    def issued(q):  # σ at issue time t − h from pairs with outcome time ≤ t − h
        s2 = ew_causal_mean(q, lam)
        out = np.full_like(s2, np.nan)
        out[k:] = np.sqrt(s2[:-k])
        return out

    sb, sb0 = issued((f - xhat) ** 2 + P), issued((f - xhat) ** 2)
    m = np.isfinite(e) & np.isfinite(sb) & np.isfinite(sa)  # (c): the reference is ready late (identified: 1800 s)
    e = np.where(m, e, np.nan)
    ca, cb, cb0 = band_coverage(e, sa), band_coverage(e, sb), band_coverage(e, sb0)
    trms = float(np.std(x[t_valid(r, start)]))
    mse = float(np.mean(e[m] ** 2))
    return dict(dof=d, h=h, n=int(m.sum()), norm_err=math.sqrt(mse) / trms, cov_a=ca.value, se_a=ca.se,
                cov_b=cb.value, se_b=cb.se, cov_b_noP=cb0.value, rms_err=math.sqrt(mse),
                sig_a_med=float(np.median(sa[m])), sig_b_med=float(np.median(sb[m])), mse_true=mse,
                mse_fx=float(np.mean(((f - xhat) ** 2)[m])), P_mean=float(np.mean(P[m])),
                cross=float(np.mean(((f - xhat) * (xhat - x))[m])),
                ref_err_over_sigma=float(np.sqrt(np.mean(((xhat - x) ** 2)[m]) / np.mean(P[m]))))


def t_valid(r, start: float) -> np.ndarray:
    return r.t >= start - 1e-9


HDR = ("scenario", "seed", "forecaster", "reference", "dof", "h", "n", "norm_err", "cov_a", "se_a", "cov_b", "se_b",
       "cov_b_noP", "rms_err", "sig_a_med", "sig_b_med", "mse_true", "mse_fx", "P_mean", "cross", "ref_err_over_sigma")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("--seed", default=None)
    ap.add_argument("--duration", default=None)
    ap.add_argument("--memory", type=float, default=900.0, help="the EW memory of (b), s (the default's sigma_memory_s)")
    ap.add_argument("--no-model", action="store_true",
                    help="(c): the default without its model component, x̂ from identified and ar (as on a log)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    scn = with_overrides(load_scenario(a.scenario), duration=a.duration, seed=a.seed)
    if a.no_model:
        fc = "default-nomodel"
        refs = ["identified", "ar"]
        comp = compare_scenario(scn, [fc, *refs], kinds={fc: "default"},
                                params={fc: {"components": ["identified", "long-ar", "ar", "persistence"]},
                                        "identified": {}, "ar": {"first_fit_s": 300.0}})  # as the default makes them
    else:
        fc, refs = "default", ["report-kf"]
        comp = compare_scenario(scn, [fc, *refs])
    rd = comp.results[fc]
    start = comp.window["start_s"]
    dt = float(np.median(np.diff(rd.t)))
    lam = math.exp(-dt / a.memory)
    dofs = [d for d in scn.vessel.dofs if rd.series("truth", d) is not None]
    hs = [float(h) for h in scn.predictor.horizons_s]
    rows = []
    for ref in refs:
        rk = comp.results[ref]
        for d in dofs:
            xk, sk = rk.series("est", d), rk.series("sigma", d)
            for h in hs:
                rows.append(dict(scenario=scn.name, seed=scn.truth.seed, forecaster=fc, reference=ref,
                                 **cell(rd, d, h, start, xk, sk ** 2, lam, dt)))
        if ref == "report-kf":
            print("max |default est - report-kf est| over channels:",
                  max(float(np.nanmax(np.abs(rd.series("est", d) - rk.series("est", d)))) for d in dofs))
    print(" ".join(HDR))
    for r in rows:
        print(" ".join(f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in HDR))
    print(f"window start {start} s, n {comp.window['n_samples']}, truth {comp.truth_s:.1f} s")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
