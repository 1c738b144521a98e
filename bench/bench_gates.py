"""The figures behind the testbench's CI accuracy gates (notes/validation_bench.md), measured by the gates' own code.

    .venv/bin/python bench/bench_gates.py [--part model|seeds|physics|mismatch ...] [--json FILE]

* ``model`` — the two model-consistent nominal cases as shipped (tests/test_gates_model_consistent.py):
  estimation RMS error / filter σ per DOF, prediction RMS error / bound at each horizon, each with its
  relative sampling standard error from the exact error autocovariance (``scores.estimation_error_acov``,
  ``scores.prediction_error_acov`` → ``scores.rms_relative_standard_error``) and the gate's tolerance in
  those standard errors; the NEES mean, its band, τ_int and N_eff.
* ``seeds`` — the sway-roll-yaw model-consistent case at seeds 1982, 1, 2, 3, 4 (3600 s): the seed mean of
  the estimation ratios (how much of the ±8 % the truth's time discretisation uses).
* ``physics`` — ``dd963_sry_ss5_physics`` at 1800 s for seeds 1983, 1, 2, 3, 4, 5
  (tests/test_gates_report_physics.py): normalised roll prediction error at 2/5/10 s, roll RMS/σ and the
  roll horizon at 25 %, mean ± sample SD and mean + 3 SD (the ceilings).
* ``mismatch`` — the ωm-mismatch scenarios as shipped (tests/test_gates_mismatch.py): the filter designed at
  0.72 rad/s and the matched one (0.52) on the same truth record; RMS errors and the paired D / SE.

Nothing here is timed; the runs are the same ``run_scenario`` calls the tests make.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace

import numpy as np

from shipcast.io.series_names import named_series
from shipcast.testbench.scoring import metrics as sc
from shipcast.conventions import horizon_label
from shipcast.testbench.run.runner import run_scenario
from shipcast.testbench.run.runner import sampling_errors as runner_sampling_errors
from shipcast.testbench.scenario.schema import load_scenario

ACOV_LAGS = 6000  # as tests/test_gates_model_consistent.py
EST_TOL, PRED_TOL = 0.08, 0.10


def _with(scn, **truth):
    return replace(scn, truth=replace(scn.truth, **truth))


def sampling_errors(scn, result) -> dict[str, dict[str, float]]:
    """Relative SEs of the measured RMS values (the gates' own computation, ``runner.sampling_errors``)."""
    return runner_sampling_errors(scn, result, n_lags=ACOV_LAGS)


def part_model() -> dict:
    out = {}
    for name in ("dd963_hp_ss5_model", "dd963_sry_ss5_model"):
        scn = load_scenario(name)
        r = run_scenario(scn, engine="mujoco")
        se = sampling_errors(scn, r)
        s = r.scores.to_dict()
        rows = {}
        for dof in scn.vessel.dofs:
            row = {"est": {"ratio": s["estimation"][dof]["ratio"], "se": se[dof]["est"],
                           "tol_in_se": EST_TOL / se[dof]["est"]}}
            for h in scn.predictor.horizons_s:
                lab = horizon_label(h)
                row[lab] = {"ratio": s["prediction"][lab][dof]["ratio"], "se": se[dof][lab],
                            "tol_in_se": PRED_TOL / se[dof][lab]}
            rows[dof] = row
        nees = s["consistency"]["nees"]
        out[name] = {"seed": scn.truth.seed, "duration_s": scn.truth.duration_s,
                     "n_samples": s["scoring_window"]["n_samples"], "dofs": rows,
                     "nees": {k: nees[k] for k in ("mean", "dof", "band", "in_band", "autocorr_time_samples",
                                                   "n_eff", "over")}}
    return out


def part_seeds(seeds=(1982, 1, 2, 3, 4)) -> dict:
    scn0 = load_scenario("dd963_sry_ss5_model")
    per = {}
    for seed in seeds:
        r = run_scenario(_with(scn0, seed=seed), engine="mujoco")
        per[seed] = {d: r.scores.to_dict()["estimation"][d]["ratio"] for d in scn0.vessel.dofs}
    mean = {d: float(np.mean([per[k][d] for k in per])) for d in scn0.vessel.dofs}
    sd = {d: float(np.std([per[k][d] for k in per], ddof=1)) for d in scn0.vessel.dofs}
    return {"scenario": scn0.name, "duration_s": scn0.truth.duration_s, "per_seed": per, "mean": mean, "sd": sd}


def part_physics(seeds=(1983, 1, 2, 3, 4, 5), duration=1800.0) -> dict:
    scn0 = load_scenario("dd963_sry_ss5_physics")
    keys = ("2s", "5s", "10s", "est_ratio", "horizon_25", "truth_rms", "est_rms", "sigma")
    per = {}
    for seed in seeds:
        s = run_scenario(_with(scn0, seed=seed, duration_s=duration), engine="mujoco").scores.to_dict()
        e = s["estimation"]["roll"]
        per[seed] = {**{h: s["prediction"][h]["roll"]["normalised_error"] for h in ("2s", "5s", "10s")},
                     "est_ratio": e["ratio"], "horizon_25": s["horizon_s"]["roll"]["empirical"],
                     "truth_rms": e["truth_rms"], "est_rms": e["rms_error"], "sigma": e["sigma"],
                     "theory_horizon": s["horizon_s"]["roll"]["theory"],
                     "perfect_state_theory_horizon": s["horizon_s"]["roll"]["perfect_state_theory"]}
    stats = {}
    for k in keys:
        v = np.array([per[s][k] for s in per])
        m, d = float(v.mean()), float(v.std(ddof=1))
        stats[k] = {"mean": m, "sd": d, "mean_plus_3sd": m + 3 * d, "mean_minus_3sd": m - 3 * d}
    return {"scenario": scn0.name, "duration_s": duration, "per_seed": per, "stats": stats}


def _paired(e_mis, e_ok):
    ok = np.isfinite(e_mis) & np.isfinite(e_ok)
    d = e_mis[ok] ** 2 - e_ok[ok] ** 2
    tau = sc.integrated_autocorr_time(d)
    se = float(np.std(d) * np.sqrt(tau / d.size))
    return float(d.mean()), float(d.mean() / se)


def part_mismatch() -> dict:
    out = {}
    for name in ("dd963_hp_wm_mismatch", "dd963_sry_wm_mismatch"):
        scn = load_scenario(name)
        mis = run_scenario(scn, engine="mujoco")
        mscn = replace(scn, filter=replace(scn.filter, design=replace(scn.filter.design,
                                                                      wm_rad_s=scn.truth.sea.wm_rad_s)))
        ok = run_scenario(mscn, engine="mujoco", truth=mis.truth_data)
        (a, _), (b, _) = named_series(mis), named_series(ok)
        v = a["t"] >= scn.scoring.skip_s
        v5 = a["t"] >= scn.scoring.skip_s + 5.0
        rows = {}
        for dof in scn.vessel.dofs:
            D, z = _paired(a[f"est.{dof}"][v] - a[f"truth.{dof}"][v], b[f"est.{dof}"][v] - b[f"truth.{dof}"][v])
            D5, z5 = _paired(a[f"pred.{dof}.5s"][v5] - a[f"truth.{dof}"][v5],
                             b[f"pred.{dof}.5s"][v5] - b[f"truth.{dof}"][v5])
            em, eo = mis.scores.to_dict()["estimation"][dof], ok.scores.to_dict()["estimation"][dof]
            pm, po = mis.scores.to_dict()["prediction"]["5s"][dof], ok.scores.to_dict()["prediction"]["5s"][dof]
            rows[dof] = {"est_rms_mis": em["rms_error"], "est_rms_matched": eo["rms_error"],
                         "est_ratio_mis": em["ratio"], "est_ratio_matched": eo["ratio"], "est_z": z,
                         "pred5_rms_mis": pm["rms_error"], "pred5_rms_matched": po["rms_error"], "pred5_z": z5,
                         "truth_rms": em["truth_rms"]}
        out[name] = {"seed": scn.truth.seed, "duration_s": scn.truth.duration_s,
                     "filter_wm": scn.filter.design.wm_rad_s, "sea_wm": scn.truth.sea.wm_rad_s, "dofs": rows,
                     "nees_mis": mis.scores.to_dict()["consistency"]["nees"]["mean"],
                     "nees_matched": ok.scores.to_dict()["consistency"]["nees"]["mean"],
                     "nees_band": mis.scores.to_dict()["consistency"]["nees"]["band"]}
    return out


def _print(part: str, res: dict) -> None:
    if part == "model":
        for name, c in res.items():
            print(f"\n{name} (seed {c['seed']}, {c['duration_s']:g} s, N = {c['n_samples']})")
            print("  dof     est ratio (SE, tol/SE)        " + "   ".join(f"{h} ratio (SE, tol/SE)" for h in
                                                                        ("2s", "5s", "10s")))
            for dof, r in c["dofs"].items():
                cells = [f"{r[k]['ratio']:.4f} ({100 * r[k]['se']:.2f} %, {r[k]['tol_in_se']:.1f})"
                         for k in ("est", "2s", "5s", "10s")]
                print(f"  {dof:6s}  " + "   ".join(cells))
            n = c["nees"]
            print(f"  NEES over {n['over']}: mean {n['mean']:.4f}, dof {n['dof']:g}, band "
                  f"[{n['band'][0]:.4f}, {n['band'][1]:.4f}], in band {n['in_band']}, "
                  f"τ_int {n['autocorr_time_samples']:.1f} samples, N_eff {n['n_eff']:.0f}")
    elif part == "seeds":
        print(f"\n{res['scenario']} estimation RMS/σ over seeds ({res['duration_s']:g} s each)")
        for seed, r in res["per_seed"].items():
            print(f"  seed {seed:5d}: " + ", ".join(f"{d} {v:.4f}" for d, v in r.items()))
        print("  mean      : " + ", ".join(f"{d} {v:.4f}" for d, v in res["mean"].items()))
        print("  sample SD : " + ", ".join(f"{d} {v:.4f}" for d, v in res["sd"].items()))
    elif part == "physics":
        print(f"\n{res['scenario']} roll, {res['duration_s']:g} s per seed")
        for seed, r in res["per_seed"].items():
            print(f"  seed {seed:5d}: " + ", ".join(f"{k} {v:.4f}" for k, v in r.items()))
        for k, s in res["stats"].items():
            print(f"  {k:10s} mean {s['mean']:.4f}  SD {s['sd']:.4f}  mean+3SD {s['mean_plus_3sd']:.4f}  "
                  f"mean-3SD {s['mean_minus_3sd']:.4f}")
    elif part == "mismatch":
        for name, c in res.items():
            print(f"\n{name} (seed {c['seed']}, {c['duration_s']:g} s; filter ωm {c['filter_wm']:g}, sea "
                  f"{c['sea_wm']:g} rad/s)")
            for dof, r in c["dofs"].items():
                print(f"  {dof:6s} est RMS mis {r['est_rms_mis']:.4g} vs matched {r['est_rms_matched']:.4g} "
                      f"(RMS/σ {r['est_ratio_mis']:.3f} vs {r['est_ratio_matched']:.3f}; D/SE {r['est_z']:.1f});"
                      f"  5-s pred RMS {r['pred5_rms_mis']:.4g} vs {r['pred5_rms_matched']:.4g} "
                      f"(D/SE {r['pred5_z']:.1f});  truth RMS {r['truth_rms']:.4g}")
            print(f"  NEES mis {c['nees_mis']:.3f}, matched {c['nees_matched']:.3f}, band "
                  f"[{c['nees_band'][0]:.3f}, {c['nees_band'][1]:.3f}]")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", action="append", choices=["model", "seeds", "physics", "mismatch"], default=None)
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    a = ap.parse_args(argv)
    parts = a.part or ["model", "seeds", "physics", "mismatch"]
    fns = {"model": part_model, "seeds": part_seeds, "physics": part_physics, "mismatch": part_mismatch}
    allres = {}
    for p in parts:
        allres[p] = fns[p]()
        _print(p, allres[p])
        sys.stdout.flush()
    if a.json:
        with open(a.json, "w") as f:
            json.dump(allres, f, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
