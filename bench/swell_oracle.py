"""What the measurements can tell about a short-crested sea, and what the best fixed structure would give.

    PYTHONPATH=src python bench/swell_oracle.py [--only coherence,structures] [--seeds 3]

Development diagnostics for adaptive-kf's realistic-sea line (notes/validation_adaptive.md, *Short-crested sea
in the model*); every filter here is a fixed steady Kalman filter whose scales (Hs² per wave system, the
white model-error force q per DOF) are fitted by the Whittle likelihood (:mod:`shipcast.estimation.sea.likelihood.whittle`)
on the window it is scored on: an oracle of the sea's structure, not an estimator.

1. ``coherence``: can the likelihood see spreading?  An independent, wave-shaped yaw force (the report's yaw
   force filter driven by its own copy of the sea filter: the incoherent part of a spread sea's yaw moment)
   fitted beside Hs and q, on the spread-only MuJoCo sea (s = 4, seeds 2+k, at adaptive-kf's final fit) and on
   model-consistent long-crested records (seeds 1+k, at the truth's sea); 30 min, every 600-s window (50 %
   overlap).  Its log-likelihood gain and fitted scale.
2. ``structures``: the bench's short-crested swell (seeds 2+k, 30 min): long-crested, spread (3 directions of
   s = 4), long-crested + the swell (0.40 rad/s, 80°), spread + swell, at adaptive-kf's final fit and at the
   truth's wind sea (0.72 rad/s, 45° before the ramp; 0.62 after it), report forces; log-likelihood of the first
   900 s, NEES and error/σ before the ramp (300–900 s) and after it (1200–1800 s).
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from bench_adaptive import DOFS, DT, SWELL_SEAS, U, model_record, run_adaptive, scores, truth_record
from shipcast.estimation import report_noise, run_filter
from shipcast.estimation.sea.forces import AdaptiveModels
from shipcast.estimation.sea.model import fold_heading, spread_directions, spread_model
from shipcast.estimation.kalman import design_discrete
from shipcast.estimation.sea.likelihood.whittle import (HANN_INFLATION, fit_scale_and_model_error, model_error_inputs, periodogram,
                                         smear, unit_response, whittle_loglik)
from shipcast.estimation.sea.likelihood.systems import combine_systems
from shipcast.vessel.dd963 import DD963Vessel

G = "sway-roll-yaw"
SWELL = (0.40, math.radians(80.0))
MODELS = AdaptiveModels(DD963Vessel(), G, speed=U[G], forces="report")


def long_crested(wm, phi):
    return MODELS.build(wm, fold_heading(phi), 1.0)


def spread(wm, phi, s=4.0, n=3):
    return spread_model(MODELS.build, wm, phi, 1.0, spread_directions(s, n))


def yaw_only(m):
    """The model with every force filter but the yaw's cut from the ship and the outputs: an independent copy
    of it, combined with the model, is a wave-shaped yaw force of its own."""
    A, C = m.A.copy(), m.C.copy()
    sh = m.blocks["ship"]
    for i, s in enumerate(m.state_names):
        if s.startswith("force.") and not s.endswith("_yaw") and s != "force.yaw":
            A[sh, i] = 0.0
            C[:, i] = 0.0
    return dataclasses.replace(m, A=A, C=C)


def fit_and_score(m, groups, z, y, segs, fit_ctx, score=None):
    """Scales per wave system (``groups``: the inputs of each) and q by Whittle ML on ``segs``; the steady
    filter with them run on ``z``; (log-likelihood, θ, scores on ``score`` (a, b) or None)."""
    Nd, kern, bins, wgt = fit_ctx
    E = model_error_inputs(m, DOFS[G])
    R = unit_response(m, m.output_rows(DOFS[G]), bins.fine, inputs=np.hstack([m.G, E]),
                      intensity=np.concatenate([np.diag(m.W), np.ones(E.shape[1])]))
    Ms, j = [], 0
    for g in groups:
        Ms.append(sum(smear(kern, R[:, :, j + k]) for k in range(g)))
        j += g
    Ms += [smear(kern, R[:, :, j + k]) for k in range(E.shape[1])]
    th, _ = fit_scale_and_model_error(Ms, Nd, segs, weight=wgt, s0=9.0)
    ll = whittle_loglik(Ms, th, Nd, segs, weight=wgt)
    if score is None:
        return ll, th, None
    scale = np.concatenate([np.full(g, th[i]) for i, g in enumerate(groups)])
    mf = dataclasses.replace(m, G=np.hstack([m.G, E]), W=np.diag(np.concatenate([np.diag(m.W) * scale,
                                                                                 th[len(groups):]])))
    filt = design_discrete(mf, measured=DOFS[G], V=report_noise(G), dt=DT)
    a, b = score
    r = run_filter(filt, z[:b], mode="steady")
    Co = mf.output_rows(DOFS[G])
    return ll, th, scores(r.outputs(DOFS[G])[a:b], Co @ filt.P_post @ Co.T, y[a:b], skip_s=0.0)


def segments(z, a, b, bins):
    return np.stack([periodogram(z[i:i + 6000], bins)[0] for i in range(a, b - 6000 + 1, 3000)])


def fit_context(z):
    est = run_adaptive(G, z[:3000])["est"]
    return est.identifier.noise_density, est.identifier.lattice.kernel(), est.identifier.bins, 1.5 / HANN_INFLATION


def section_coherence(args):
    print("\n### 1. An independent wave-shaped yaw force: what the likelihood says (30 min, every 600-s window)\n")
    print("| record | node (ωm, \\|φ\\|) | log-likelihood without / with | gain | its scale (× Hs²'s unit) | Hs (m) |")
    print("|---|---|---|---|---|---|")
    recs = []
    for k in range(args.seeds):
        z, y = truth_record(G, fidelity="realistic-sea", heading=math.radians(45), minutes=30, seed=2 + k,
                            sea=SWELL_SEAS["spread only, no swell (not tuned on)"])
        fe = run_adaptive(G, z)["est"].sea_estimate()
        recs.append((f"MuJoCo spread only, seed {2 + k}", z, fe["wm_rad_s"], fe["heading_rad"]))
    for k in range(args.seeds):
        z, _ = model_record(G, heading=math.radians(45), wm=0.72, minutes=30, seed=1 + k)
        recs.append((f"model-consistent long-crested, seed {1 + k}", z, 0.72, math.radians(45)))
    for label, z, wm, phi in recs:
        ctx = fit_context(z)
        segs = segments(z, 0, z.shape[0], ctx[2])
        base = long_crested(wm, phi)
        ll0, th0, _ = fit_and_score(base, [1], z, None, segs, ctx)
        ll1, th1, _ = fit_and_score(combine_systems(base, yaw_only(long_crested(wm, phi))), [1, 1], z, None, segs, ctx)
        print(f"| {label} | {wm:.3f}, {math.degrees(phi):.1f}° | {ll0:.1f} / {ll1:.1f} | {ll1 - ll0:+.1f} | "
              f"{th1[1] / max(th1[0], 1e-300):.3f} | {math.sqrt(th0[0]):.2f} |", flush=True)


def section_structures(args):
    print("\n### 2. The bench's short-crested swell: fixed structures, scales and q fitted (report forces)\n")
    print("| seed | node | structure | log-likelihood, 0–900 s | NEES, 300–900 s | error/σ, 300–900 s | "
          "NEES, 1200–1800 s | error/σ, 1200–1800 s |")
    print("|---|---|---|---|---|---|---|---|")
    kinds = {"long-crested": lambda wm, phi: (long_crested(wm, phi), [1]),
             "spread (s = 4, 3 directions)": lambda wm, phi: (spread(wm, phi), [3]),
             "long-crested + swell": lambda wm, phi: (combine_systems(long_crested(wm, phi), long_crested(*SWELL)), [1, 1]),
             "spread + swell": lambda wm, phi: (combine_systems(spread(wm, phi), long_crested(*SWELL)), [3, 1])}
    for k in range(args.seeds):
        seed = 2 + k
        z, y = truth_record(G, fidelity="realistic-sea", heading=math.radians(45), minutes=30, seed=seed,
                            sea=SWELL_SEAS["short-crested swell (bench case)"])
        fe = run_adaptive(G, z)["est"].sea_estimate()
        ctx = fit_context(z)
        s_ll, s_pre, s_post = (segments(z, 0, 9000, ctx[2]), segments(z, 3000, 9000, ctx[2]),
                               segments(z, 12000, 18000, ctx[2]))
        nodes = {f"adaptive-kf's fit ({fe['wm_rad_s']:.3f}, {math.degrees(fe['heading_rad']):.0f}°)":
                 ((fe["wm_rad_s"], fe["heading_rad"]), (fe["wm_rad_s"], fe["heading_rad"])),
                 "the truth's wind sea": ((0.72, math.radians(45)), (0.62, math.radians(45)))}
        for node, (pre, post) in nodes.items():
            for kind, make in kinds.items():
                m, groups = make(*pre)
                ll, _, _ = fit_and_score(m, groups, z, y, s_ll, ctx)
                _, _, sa = fit_and_score(m, groups, z, y, s_pre, ctx, score=(3000, 9000))
                m2, groups2 = make(*post)
                _, _, sb = fit_and_score(m2, groups2, z, y, s_post, ctx, score=(12000, 18000))
                print(f"| {seed} | {node} | {kind} | {ll:.1f} | {sa['nees']:.2f} | {np.round(sa['err_sigma'], 3).tolist()} | "
                      f"{sb['nees']:.2f} | {np.round(sb['err_sigma'], 3).tolist()} |", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--only", default="coherence,structures")
    args = ap.parse_args()
    for name in args.only.split(","):
        {"coherence": section_coherence, "structures": section_structures}[name](args)


if __name__ == "__main__":
    main()
