"""Report physics vs the model: RMS of each DOF, each difference attributed by switching the
report's approximations one at a time (issue 4; notes/validation_truth.md).

    .venv/bin/python bench/truth_attribution.py [--duration 3600] [--seeds 2] [--components 2048]

For every case: the truth's standard deviation per DOF over [300 s, duration] (ratio to the
model's Lyapunov RMS, mean ± spread over seeds), and, for the cases that are linear (linear
rigid body; quadratic damping replaced by its equivalent linearisation, iterated to its fixed
point), the sampling-free spectral prediction of the same ratio:
σ² = ∫ S(ω) |X(ω)|² dω (exact spectrum) or ∫ S_e(ωe) |X|² dωe (the model's rational encounter
spectrum, eq 43), X = ship(iωe) · force transfer at ω or ωe.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from shipcast import models
from shipcast.truth import Physics, SeaConfig, TruthConfig, simulate
from shipcast.truth.dd963.attribution import equivalent_fbv, spectral_std

FT = 0.3048
NAMES = ("exact_spectrum", "force_at_wave_frequency", "quadratic_roll_damping", "nonlinear_rigid_body")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3600.0)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--components", type=int, default=2048)
    ap.add_argument("--group", default="sway-roll-yaw")
    args = ap.parse_args(argv)
    g = args.group
    speed, heading = (21 * FT, 0.0) if g == "heave-pitch" else (15.5 * FT, math.pi / 4)
    base = TruthConfig(group=g, fidelity="report-physics", speed=speed, heading=heading, duration=args.duration,
                       sensors=None, sea=SeaConfig(n_components=args.components))
    model = models.build_model(g, speed=speed, heading=heading, hs=base.sea.hs, wm=base.sea.wm)
    rms = model.rms()
    cases = [("all off (report's approximations kept)", Physics.linear())]
    cases += [(f"only {n}", Physics(**{k: k == n for k in NAMES})) for n in NAMES]
    cases += [("all on (report physics)", Physics())]
    cases += [(f"all on except {n}", Physics(**{k: k != n for k in NAMES})) for n in NAMES]
    dofs = base.dofs
    i0 = int(round(300.0 / base.dt))
    print(f"{g}: U = {speed:.3f} m/s, heading {math.degrees(heading):.0f} deg, Hs = {base.sea.hs:.3f} m, "
          f"wm = {base.sea.wm} rad/s, {args.components} components, {args.duration:.0f} s x {args.seeds} seeds, "
          f"std over t >= 300 s; ratios to the model's Lyapunov RMS "
          + ", ".join(f"{d} {rms[d]:.4g}" for d in dofs))
    print("\n| case | " + " | ".join(f"{d} sim" for d in dofs) + " | " + " | ".join(f"{d} pred" for d in dofs)
          + " | FBV_eq | wall s |")
    print("|---|" + "---:|" * (2 * len(dofs) + 2))
    for label, ph in cases:
        t0 = time.perf_counter()
        vals = {d: [] for d in dofs}
        for seed in range(args.seeds):
            rec = simulate(base.with_(physics=ph), np.random.default_rng(1000 + seed))
            for d in dofs:
                vals[d].append(float(np.std(rec[d][i0:])) / rms[d])
        wall = time.perf_counter() - t0
        sim_s = " | ".join(f"{np.mean(vals[d]):.3f} ± {np.std(vals[d]):.3f}" for d in dofs)
        if ph.nonlinear_rigid_body:
            pred_s, fbv_s = " | ".join("—" for _ in dofs), "—"
        else:
            fbv = equivalent_fbv(base, ph) if (ph.quadratic_roll_damping and "roll" in dofs) else None
            p = spectral_std(base, ph, fbv=fbv)
            pred_s = " | ".join(f"{p[d] / rms[d]:.3f}" for d in dofs)
            fbv_s = f"{fbv:.2f}" if fbv is not None else ("3 (linear)" if "roll" in dofs else "—")
        print(f"| {label} | {sim_s} | {pred_s} | {fbv_s} | {wall:.0f} |", flush=True)


if __name__ == "__main__":
    main()
