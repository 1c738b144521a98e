"""Where a database vessel's filter believes its error lies, and where it lies: the steady-state filter's error
spectrum predicted from its own model against the one it makes on the frequency-domain (FD) truth.

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=src python bench/filter_error_spectrum.py [--set tanker] [--group heave-pitch]
        [--tp 8] [--heading -90] [--hs 3.5] [--pitch-refit] [--sea-model report]

The filter is the one ``shipcast run`` designs for the scenarios of ``bench/vessel_wamit_end_to_end.py`` (the
set's vessel file, its filter model at the sea's own Hs, Tp and heading; sensors every 0.1 s with the noise of
``bench/database_vessels_end_to_end.py``): ``design_discrete``'s steady gain K and recursion F.  Its transfer from
the measurements z to the estimate of output j is T_j(ω) = c_j (I − F e^{−iωΔt})⁻¹ K.  The truth is the linear
FD solve (``fd_rao``, the Cummins truth's own coefficients) in the long-crested JONSWAP (γ 3.3) of the run, and
the sensor noise white per sample.  Per DOF and frequency band:

* **actual** error spectrum: |X_j − T_j X|² S(ω) (X the FD motions per unit wave) plus |T_j|² of the noise;
* **predicted**: |(c_j − T_j H)(iωI − A)⁻¹ G|² of the model's own noise inputs W, plus the same noise term;
* the model's and the truth's motion spectra.

Summed, predicted = c_j P_post c_jᵀ (checked and printed) and √(actual / predicted) is the error/σ the run
scores, up to its sampling error and the truth's nonlinearity.  The last line per DOF says what error/σ would be
with the predicted error below ``--below`` (default: the sea's band's lower edge, where its S reaches 1 % of its peak) taken out:
how much of the gap is the model's own sea where the real sea has no energy.  A diagnostic, not a test.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from database_vessels_end_to_end import GROUPS, NOISE  # noqa: E402
from vessel_wamit_end_to_end import ROLL_DAMPING, build_options, builds_with, vessel_file  # noqa: E402

from shipcast.conventions import DesignPoint  # noqa: E402
from shipcast.estimation.kalman.design import design_discrete  # noqa: E402
from shipcast.models.database import database_model as dm  # noqa: E402
from shipcast.sea.spectra import bretschneider, jonswap  # noqa: E402
from shipcast.vessel.registry import vessel_from_file  # noqa: E402

DT = 0.1  # the scenarios' sensor period, s
EDGES = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.5, 2.0)


def truth_spectrum(spectrum: str, w, *, hs: float, tp: float):
    """The truth's S(ω): JONSWAP γ 3.3 (the runs') or Bretschneider, both of peak period ``tp``."""
    if spectrum == "jonswap":
        return jonswap(w, hs=hs, wp=2 * math.pi / tp, gamma=3.3)
    return bretschneider(w, hs=hs, wm=2 * math.pi / tp)


def spectra(model, db, *, phi: float, tp: float, hs: float, meas, n: int = 3000, spectrum: str = "jonswap"):
    """(ω, {dof: dict of spectra}, {dof: P_post}) of the steady filter on ``model`` against the FD truth."""
    # NOISE is the scenarios' intensity in SI (m²·s, rad²·s) as text; per sample its variance is that / Δt
    rd = np.array([float(re.match(r"[-+0-9.eE]+", NOISE[m]).group()) for m in meas]) / DT
    f = design_discrete(model, measured=meas, V=np.diag(rd * DT), dt=DT)
    w = np.linspace(float(db.freqs[0]), float(db.freqs[-1]), n)
    nyq = np.linspace(float(db.freqs[-1]), math.pi / DT, 1500)[1:]  # the noise's flat tail up to Nyquist
    I = np.eye(model.n_states)
    rows = np.array([model.C[model.output_index(o)] for o in meas])

    def gain(x):
        return rows @ np.linalg.solve(I - f.F * np.exp(-1j * x * DT), f.K)

    T = np.array([gain(x) for x in w])
    Tt = np.array([gain(x) for x in nyq])
    Gm = np.array([np.linalg.solve(1j * x * I - model.A, model.G) for x in w])
    S = truth_spectrum(spectrum, w, hs=hs, tp=tp)
    X = dm.fd_rao(db, w, meas, heading=phi)
    Wn = model.W / math.pi  # one-sided
    out, post = {}, {}
    for j, o in enumerate(meas):
        Ym = np.einsum("n,wnq->wq", rows[j], Gm)
        Em = Ym - np.einsum("wp,pn,wnq->wq", T[:, j, :], f.H, Gm)
        noise = (np.abs(T[:, j, :]) ** 2 * rd * DT / math.pi).sum(1)
        out[o] = dict(actual=np.abs(X[:, j] - np.einsum("wp,wp->w", T[:, j, :], X)) ** 2 * S + noise,
                      predicted=np.einsum("wq,qr,wr->w", Em, Wn, Em.conj()).real + noise,
                      truth=np.abs(X[:, j]) ** 2 * S, model=np.einsum("wq,qr,wr->w", Ym, Wn, Ym.conj()).real,
                      tail=float(np.trapezoid((np.abs(Tt[:, j, :]) ** 2 * rd * DT / math.pi).sum(1), nyq)))
        post[o] = float(rows[j] @ f.P_post @ rows[j])
    return w, out, post


def totals(w: np.ndarray, s: dict) -> dict[str, float]:
    """The variances of one DOF's spectra from :func:`spectra` (the noise tail up to Nyquist in both errors)."""
    return {k: float(np.trapezoid(s[k], w)) + (s["tail"] if k in ("actual", "predicted") else 0.0)
            for k in ("actual", "predicted", "truth", "model")}


def run_filter(name: str, group: str, *, tp: float, heading_deg: float, hs: float, work: Path,
               spectrum: str = "jonswap", pitch_refit: bool = False, sea_model: str = "fitted"):
    """(filter model, database held as the run holds it) of set ``name`` at one sea, its models cached in ``work``
    (``SHIPCAST_CACHE`` is set there for the rest of the process).  ``pitch_refit``: the model built with pitch's
    force refitted by its motion (``build_database_model``'s option, which a vessel file does not set)."""
    os.environ["SHIPCAST_CACHE"] = str(work / "models")
    phi, wm = math.radians(heading_deg), 2 * math.pi / tp
    v = vessel_from_file(vessel_file(name, work, roll_damping_ratio=ROLL_DAMPING.get(name)))
    with builds_with(**build_options(pitch_refit, sea_model)):
        model = v.filter_model(group, speed_m_s=0.0, heading_rad=phi, hs_m=hs, wm_rad_s=wm,
                               design=DesignPoint(0.0, phi, hs, wm, spectrum=spectrum))
    return model, v._held_database(v.station_keeping(group, speed_m_s=0.0))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", default="tanker")
    ap.add_argument("--group", default="heave-pitch", choices=sorted(GROUPS))
    ap.add_argument("--tp", type=float, default=8.0, help="peak period, s (%(default)s)")
    ap.add_argument("--heading", type=float, default=-90.0, help="report heading, deg (%(default)s)")
    ap.add_argument("--hs", type=float, default=3.5, help="significant wave height, m (%(default)s)")
    ap.add_argument("--spectrum", default="jonswap", choices=("jonswap", "bretschneider"),
                    help="the truth's sea; the filter model is built for the same (%(default)s)")
    ap.add_argument("--below", type=float, default=None, help="rad/s; default where the sea's S reaches 1 %% of its peak")
    ap.add_argument("--pitch-refit", action="store_true",
                    help="pitch's force refitted by its effect on the motion (build_database_model's pitch_refit)")
    ap.add_argument("--sea-model", default="fitted", choices=("fitted", "report"),
                    help="the filter model's own sea: fitted to the design sea or the report's filter (%(default)s)")
    a = ap.parse_args(argv)
    phi = math.radians(a.heading)
    meas = GROUPS[a.group]
    with tempfile.TemporaryDirectory() as tmp:
        model, db = run_filter(a.set, a.group, tp=a.tp, heading_deg=a.heading, hs=a.hs, work=Path(tmp),
                               spectrum=a.spectrum, pitch_refit=a.pitch_refit, sea_model=a.sea_model)
        w, out, post = spectra(model, db, phi=phi, tp=a.tp, hs=a.hs, meas=meas, spectrum=a.spectrum)
    Sw = truth_spectrum(a.spectrum, w, hs=a.hs, tp=a.tp)
    band_lo = float(w[Sw >= 0.01 * Sw.max()][0])
    below = a.below if a.below is not None else band_lo
    print(f"{a.set} {a.group}, {a.spectrum} Hs {a.hs:g} m Tp {a.tp:g} s, heading {a.heading:g} deg; the sea's band "
          f"(S ≥ 1 % of its peak) from {band_lo:.3g} rad/s")
    edges = (float(w[0]),) + tuple(e for e in EDGES if w[0] < e < w[-1]) + (float(w[-1]),)
    for o in meas:
        s = out[o]
        tot = totals(w, s)
        print(f"\n{o}: predicted {tot['predicted']:.3g} (c P cᵀ {post[o]:.3g}), actual {tot['actual']:.3g}, "
              f"error/σ {math.sqrt(tot['actual'] / tot['predicted']):.3f}; motion variance truth {tot['truth']:.3g}, "
              f"model {tot['model']:.3g}")
        print("  band rad/s     truth     model    actual predicted")
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = (w >= lo) & (w <= hi)
            print(f"  {lo:4.2f}-{hi:4.2f} " + " ".join(f"{float(np.trapezoid(s[k][m], w[m])):9.3g}"
                                                   for k in ("truth", "model", "actual", "predicted")))
        print(f"  noise above {w[-1]:.2f} rad/s: {s['tail']:.3g}")
        m = w < below
        lo_p, lo_a = float(np.trapezoid(s["predicted"][m], w[m])), float(np.trapezoid(s["actual"][m], w[m]))
        print(f"  below {below:.3g} rad/s: predicted {lo_p:.3g} ({100 * lo_p / tot['predicted']:.0f} % of it), actual "
              f"{lo_a:.3g}; error/σ with both taken out {math.sqrt((tot['actual'] - lo_a) / (tot['predicted'] - lo_p)):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
