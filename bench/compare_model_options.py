"""What the fitted sea filter and the fitted force filters buy the report's Kalman filter (issue 12, item 3).

    PYTHONPATH=src .venv/bin/python bench/compare_model_options.py [--duration S] [--spectrum order10]
        [--out notes/validation_estimators.md]

On the report-physics scenarios (heave-pitch and sway-roll-yaw at sea state 5) and the realistic
short-crested one, ``report-kf`` with the report's model is compared with the same filter on the fitted
sea filter (``[filter] spectrum``), on the fitted force filters (``[filter] forces``) and on both, all on
one truth per scenario (``shipcast.testbench.campaign.compare``: paired differences with SEs from the paired
series' autocovariance).  Cells: RMS estimation error (SI), error/σ (RMS error over the filter's mean σ),
NEES over the motions with its band, normalised prediction error at each horizon; the paired tables give
X − report-kf (± SE) of the estimation RMS and of the normalised prediction error.  Before the tables,
the fits themselves against their exact references.  Writes its section of ``--out`` between the markers
``<!-- section: model-options -->`` … ``<!-- end section: model-options -->`` (replacing that section, or
appending it); bench/compare_estimators.py keeps marked sections when it regenerates the file.
"""

from __future__ import annotations

import argparse
import copy
import math
import time
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np

from shipcast import units
from shipcast.hydro.dd963 import load_dd963
from shipcast.models import build_model, force_rao
from shipcast.models.fit.fitted_forces import exact_force_transfer, fitted_forces
from shipcast.sea.encounter import encounter_spectrum
from shipcast.sea.rational_spectrum import rational_sea_filter, spread_encounter_density
from shipcast.sea.shaping import shaping_filter
from shipcast.sea.spectra import bretschneider
from shipcast.testbench.campaign.compare import compare_scenario
from shipcast.testbench.scenario.schema import load_scenario, scenario_from_dict, scenarios_dir

BEGIN, END = "<!-- section: model-options -->", "<!-- end section: model-options -->"

SCENARIOS = ["dd963_hp_ss5_physics", "dd963_sry_ss5_physics", "dd963_sry_shortcrested_swell"]
#: the realistic-sea scenario with its unmodelled parts taken away one at a time: what the fitted models lose there
ABLATIONS = {"dd963_sry_shortcrested_noswell": ("the swell removed", ("swell",)),
             "dd963_sry_shortcrested_noswell_steady": ("the swell and the sea-state change removed",
                                                       ("swell", "changes"))}


def ablation(name: str):
    what, drop = ABLATIONS[name]
    d = copy.deepcopy(tomllib.loads((scenarios_dir() / "dd963_sry_shortcrested_swell.toml").read_text()))
    for key in drop:
        d["truth"]["sea"].pop(key)
    if "swell" in drop:
        d["truth"]["sea"]["spectrum"] = "bretschneider"
    d["name"] = name
    d["description"] = f"dd963_sry_shortcrested_swell with {what} (short-crested wind sea s = 4 alone)"
    d.pop("gates", None)
    return scenario_from_dict(d, source=f"{name} (derived in bench/compare_model_options.py)")


def variants(spectrum: str) -> dict[str, dict]:
    return {"report-kf": {}, f"report-kf+{spectrum}": {"spectrum": spectrum},
            "report-kf+fitted-forces": {"forces": "fitted"},
            f"report-kf+{spectrum}+fitted-forces": {"spectrum": spectrum, "forces": "fitted"}}


def _f(v: float, digits: int = 3) -> str:
    return "-" if v != v else f"{v:.{digits}g}"


def _pm(p) -> str:
    if p is None:
        return "-"
    return f"{p.diff:+.3g} ± {p.se:.2g}{' *' if abs(p.diff) > 2 * p.se else ''}"


def section(comp, names: list[str]) -> str:
    scn = comp.scenario
    rows = comp.rows
    dofs = list(rows[names[0]].estimation)
    hs = list(rows[names[0]].prediction)
    lines = [f"#### {scn.name}", "", scn.description or "", "",
             f"Scored over t ≥ {comp.window['start_s']:g} s ({comp.window['n_samples']} samples), one truth "
             f"({scn.truth.duration_s:g} s, seed {scn.truth.seed}) shared by all rows.", ""]
    hdr = (["filter model", "µs/sample"] + [f"est RMS {d}" for d in dofs] + [f"err/σ {d}" for d in dofs]
           + ["NEES [band]"] + [f"pred {h:g}s {d}" for h in hs for d in dofs])
    lines += ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
    for n in names:
        r, res = rows[n], comp.results[n]
        est = res.scores.to_dict()["estimation"]
        nees = "-" if r.nees is None else f"{r.nees['mean']:.3g} [{r.nees['band'][0]:.3g}, {r.nees['band'][1]:.3g}]"
        cells = ([n, f"{r.cost_us_per_sample:.1f}"] + [_f(r.estimation[d], 4) for d in dofs]
                 + [_f(est[d]["ratio"]) for d in dofs] + [nees] + [_f(r.prediction[h][d]) for h in hs for d in dofs])
        lines.append("| " + " | ".join(cells) + " |")
    ref = names[0]
    lines += ["", f"Paired differences X − {ref} (± SE; `*`: |diff| > 2 SE): estimation RMS (SI) and normalised "
                  "prediction error:", ""]
    hdr = ["filter model"] + [f"est {d}" for d in dofs] + [f"pred {h:g}s {d}" for h in hs for d in dofs]
    lines += ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
    for n in names[1:]:
        pr = comp.paired[n][ref]
        cells = [n] + [_pm(pr["estimation"].get(d)) for d in dofs] + [_pm(pr["prediction"][h].get(d))
                                                                      for h in hs for d in dofs]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def fit_figures() -> str:
    """The fits against their exact references at the two nominal conditions (sea state 5, ωm 0.72 rad/s)."""
    g, hs, wm = load_dd963().g, 10 * units.FT, 0.72
    conds = {"heave-pitch": dict(speed=21 * units.FT, heading=0.0),
             "sway-roll-yaw": dict(speed=15.5 * units.FT, heading=math.radians(45.0))}
    lines = ["Sea filter: one-sided density over the exact encounter Bretschneider density (eq 41, every branch), "
             "at the sway-roll-yaw nominal condition (15.5 ft/s, 45°), and the largest |ln(S_model/S_exact)| where "
             "the exact density is ≥ 1 % of its peak:", "",
             "| sea filter | states | S/S_exact at ωe = 0.484 (roll resonance) | at 0.6 | at 0.9 | max \\|ln ratio\\| (≥ 1 % band) |",
             "|---|---|---|---|---|---|"]
    c = conds["sway-roll-yaw"]
    we = np.linspace(0.3, 4.0, 3000)
    ex = encounter_spectrum(we, lambda w: bretschneider(w, hs=hs, wm=wm), g=g, **c)
    strong = ex >= 0.01 * ex.max()
    pts = np.array([0.484, 0.6, 0.9])
    ex_p = encounter_spectrum(pts, lambda w: bretschneider(w, hs=hs, wm=wm), g=g, **c)
    filters = {"report": shaping_filter(hs=hs, wm=wm, g=g, variant="listing", **c)}
    filters.update({m: rational_sea_filter(hs=hs, wm=wm, g=g, model=m, **c) for m in ("order8", "order10")})
    for name, f in filters.items():
        r = f.spectrum(pts) / ex_p
        err = float(np.max(np.abs(np.log(f.spectrum(we[strong]) / ex[strong]))))
        lines.append(f"| {name} | {f.A.shape[0]} | {r[0]:.3g} | {r[1]:.3g} | {r[2]:.3g} | {err:.3g} |")
    spread = spread_encounter_density(pts / wm, a0=c["speed"] * wm / g, heading=c["heading"], s=4.0) * hs**2 / wm
    err_pts = np.linspace(0.3, 4.0, 1500)
    sp_grid = spread_encounter_density(err_pts / wm, a0=c["speed"] * wm / g, heading=c["heading"], s=4.0) * hs**2 / wm
    strong_sp = sp_grid >= 0.01 * sp_grid.max()
    lines += ["", "The same for a short-crested sea (cos-2s, s = 4, about the same mean heading: the realistic-sea "
                  "scenario's wind sea), against its exact encounter density (`spread_encounter_density`, summed over "
                  "directions; the fitted filter of a scenario with `[truth.sea] spreading` is fitted to it):", "",
              "| sea filter | S/S_exact at ωe = 0.484 | at 0.6 | at 0.9 | max \\|ln ratio\\| (≥ 1 % band) |",
              "|---|---|---|---|---|"]
    short = dict(filters, **{"order10 (fitted to s = 4)": rational_sea_filter(hs=hs, wm=wm, g=g, model="order10",
                                                                             spreading_s=4.0, **c)})
    for name, f in short.items():
        r = f.spectrum(pts) / spread
        err = float(np.max(np.abs(np.log(f.spectrum(err_pts[strong_sp]) / sp_grid[strong_sp]))))
        label = name if "fitted" in name else f"{name} (long-crested)"
        lines.append(f"| {label} | {r[0]:.3g} | {r[1]:.3g} | {r[2]:.3g} | {err:.3g} |")
    lines += ["", "Force filters: |H_model/H_exact| at the encounter frequency of ωm (the spectral peak) and at the "
                  "roll resonance, H_exact the report-physics truth's transfer function (eq 13: the report's functions "
                  "at the wave frequency):", "",
              "| group | ωe (rad/s) | DOF | report | fitted (order 4) |", "|---|---|---|---|---|"]
    for group, c in conds.items():
        ff = fitted_forces(group, wm=wm, **c)
        for we_k in (wm + wm**2 * c["speed"] * math.cos(c["heading"]) / g, 0.484):
            w = np.array([we_k])
            exact = exact_force_transfer(group, w, wm=wm, **c)[0]
            rep = force_rao(group, w, wm=wm, **c)[0]
            fit = ff.transfer(w)[0]
            for j, d in enumerate(ff.dofs):
                lines.append(f"| {group} | {we_k:.3f} | {d} | {abs(rep[j] / exact[j]):.3f} | {abs(fit[j] / exact[j]):.4f} |")
    lines += ["", "States of the filter model (report / +order10 / +fitted forces / both): heave-pitch "
              + " / ".join(str(build_model("heave-pitch", hs=hs, wm=wm, **conds["heave-pitch"], **o).n_states)
                           for o in ({}, {"spectrum": "order10"}, {"forces": "fitted"},
                                     {"spectrum": "order10", "forces": "fitted"}))
              + "; sway-roll-yaw "
              + " / ".join(str(build_model("sway-roll-yaw", hs=hs, wm=wm, **conds["sway-roll-yaw"], **o).n_states)
                           for o in ({}, {"spectrum": "order10"}, {"forces": "fitted"},
                                     {"spectrum": "order10", "forces": "fitted"})) + ".", ""]
    return "\n".join(lines) + "\n"


INTRO = """## Fitted sea and force filters (issue 12, item 3)

The report's reduced-order model makes two approximations that the report-physics truth does not
(notes/validation_truth.md, attribution): its rational sea filter puts far too much energy below the
encounter peak (157x the exact density at the roll resonance), and its force filters are the force
transfer functions evaluated at the encounter frequency instead of the wave frequency (the head-sea heave
force at the peak 2.4x too small).  Two options of `[filter]` (or `report-kf` params) replace them:
`spectrum = "order10"` (a least-squares fit of the log encounter density, `shipcast.sea.rational_spectrum`)
and `forces = "fitted"` (order-4 rational fits to the truth's exact transfer functions, weighted by the
motion spectrum, `shipcast.models.fitted_forces`).  In a short-crested sea (`[truth.sea] spreading`, which the
design point carries) the sea filter is fitted to that sea's own encounter density, summed over directions;
the forces are fitted at the mean heading.  The defaults stay the report's.  Everything else about
the filter is unchanged: designed at the truth's sea (the report's assumption), the sensors' noise.
"""


READING = """### Reading

* **Report physics, both groups**: the fitted force filters are what brings the filter's σ to its real error
  (NEES from 8-9 to about its degrees of freedom, error/σ within 0.94-1.02 in every DOF), because the
  report's encounter-frequency forces are what makes the model's motion spectrum wrong at the peak (heave
  force 0.42 of the truth's).  The fitted sea filter alone sharpens the estimates and predictions (sway by
  0.21 of the RMS motion at 2 and 5 s, roll by 0.21 at 5 s) but leaves the force error, so its σ is too small
  (NEES up).  Both together give the best estimates and predictions of the four rows in every DOF and horizon,
  at NEES within 3-8 % of its degrees of freedom.
* **The realistic sea**: its wind sea is short-crested, and its swell (0.40 rad/s from 80°) and its sea-state
  change (to ωm 0.62 after 15 min) are in no single-peak model at the nominal design point.  The report's
  filter, whose density below the peak is too full for a long-crested sea (157x at the roll resonance), is
  only 3.4x too full for this short-crested one, and that excess covers part of the swell by accident.  The
  fitted sea filter follows the short-crested density to 1 %, so the swell is exactly what it cannot explain:
  on the shipped scenario it loses in sway and yaw and its NEES rises (11.4 to 26.6).  The two ablations show
  that the swell is the cause: without it (the change kept, and without both) the fitted sea filter is better
  in sway (2 s prediction 0.62 against 0.73) and even in roll and yaw.  A sharper prior is better only where
  the sea is the one it was fitted to; estimating the sea (issue 12, item 1) or a two-peak model is the remedy
  for a swell, not a fuller density.  The fitted forces help in every scenario here (NEES 11.4 to 9.3 on the
  shipped one, 6.4 to 4.2 without the swell); what they leave in the short-crested sea (NEES 4-5 for 3, yaw
  error/σ 1.2-1.4) is the directional spread of the forces, fitted at the mean heading only.
* The µs/sample column is measured on a shared 2-core machine and varies by a factor ~2 between runs; the
  fitted models have 4-10 more states than the report's (22 and 26 against 15 and 16).
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=None, help="s (default: each scenario's own)")
    ap.add_argument("--spectrum", default="order10")
    ap.add_argument("--out", default="notes/validation_estimators.md")
    args = ap.parse_args(argv)
    var = variants(args.spectrum)
    names = list(var)
    cmd = "PYTHONPATH=src .venv/bin/python bench/compare_model_options.py" + (
        f" --duration {args.duration:g}" if args.duration else "") + f" --spectrum {args.spectrum}"
    parts = [BEGIN, INTRO, f"Generated by `{cmd}` (2-core development machine).", "", "### The fits", "",
             fit_figures(), "### What each buys on the testbench", ""]
    for name in SCENARIOS + list(ABLATIONS):
        scn = ablation(name) if name in ABLATIONS else load_scenario(name)
        if args.duration:
            scn = replace(scn, truth=replace(scn.truth, duration_s=args.duration))
        t0 = time.perf_counter()
        comp = compare_scenario(scn, names, params=var, kinds={n: "report-kf" for n in names})
        parts.append(section(comp, names))
        print(f"{name}: {time.perf_counter() - t0:.1f} s", flush=True)
    parts += [READING, END]
    block = "\n".join(parts)
    out = Path(args.out)
    text = out.read_text() if out.is_file() else ""
    if BEGIN in text and END in text:
        text = text[:text.index(BEGIN)] + block + text[text.index(END) + len(END):]
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
