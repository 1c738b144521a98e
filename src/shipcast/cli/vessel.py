"""``shipcast vessel info FILE`` and ``shipcast vessel validate FILE [--speed 0] [--headings 90,135,180] [--json]``.

``info`` prints a database's particulars and axes.  ``validate`` runs regular-wave sweeps in
the MuJoCo Cummins truth (``shipcast.truth.cummins``) and compares the steady-state response
(a) with the frequency-domain solution of the same database,
[−ω²(MRB + A(ω)) + iω(B(ω) + Bv) + C]⁻¹F(ω) (``td_vs_fd``), and (b) that frequency-domain
solution with the database's own motion RAOs (``fd_vs_db``).  Errors are taken where |RAO|
> 10 % of its maximum over frequency.  ``--plots DIR`` also writes the radiation figures
(A, B and fits; K(t) and the state-space responses).

Bv in both solves is the one constant matrix the time-domain truth uses (the database's
Bv(ω) at ``--viscous-omega``, default its lowest frequency).  The Cummins truth is a
zero-speed model (eq 79): at ``--speed`` > 0 the ``td_vs_fd`` fields are null and only
``fd_vs_db`` is computed (at the encounter frequency).

Besides the issue's fields each entry has ``n_compared`` (frequencies above the 10 % rule in
the TD-vs-FD comparison, else FD-vs-DB) and ``excited``: false where the wave force on that DOF
at that heading is below 1e-3 of its maximum over all the database's headings — roll in head
seas, pitch of a fore-aft symmetric hull in beam seas — whose RAO is the solver's round-off.
The errors of an unexcited entry are null: a ratio of round-off means nothing.
"""

from __future__ import annotations

import json
import logging
import math
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

LOG = logging.getLogger(__name__)

DEFAULT_DOFS = ("heave", "roll", "pitch")


def register(subparsers) -> None:
    p = subparsers.add_parser("vessel", help="vessel databases: particulars, Cummins-truth validation",
                              description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="vessel_command", metavar="ACTION")
    pi = sub.add_parser("info", help="print the particulars and axes of a vessel database",
                        description="Print a database's particulars and axes.  A file shipcast cannot use (e.g. "
                                    "VERES's .hyd) is named for what it is, with the file to pass instead.")
    pi.add_argument("file", help="vessel database: .mat MSS (ShipX- or WAMIT-derived), .nc Capytaine, .re1/.re8 "
                                 "VERES, or any file of a WAMIT set (.1, .3, .hst with .gdf, .frc)")
    pi.add_argument("--json", action="store_true", help="print JSON")
    pi.set_defaults(func=cmd_info)
    pv = sub.add_parser("validate", help="regular-wave sweeps in the MuJoCo Cummins truth vs FD and the database RAOs")
    pv.add_argument("file", help="vessel database (.mat MSS, .nc Capytaine)")
    pv.add_argument("--speed", default="0", help="forward speed, m/s or with a unit (e.g. 5kn); default 0")
    pv.add_argument("--headings", default="90,135,180", help="headings in degrees, comma separated (default %(default)s)")
    pv.add_argument("--dofs", default=",".join(DEFAULT_DOFS), help="DOFs to report (default %(default)s)")
    pv.add_argument("--band", default="0.3,1.5", help="frequency band lo,hi in rad/s (default %(default)s)")
    pv.add_argument("--dt", type=float, default=0.01, help="MuJoCo physics step, s (default %(default)s)")
    pv.add_argument("--viscous-omega", type=float, default=None, help="frequency (rad/s) at which Bv(ω) is taken")
    pv.add_argument("--json", action="store_true", help="print the JSON result only")
    pv.add_argument("--plots", default=None, metavar="DIR", help="also write the radiation figures (PNG) to DIR")
    pv.set_defaults(func=cmd_validate)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _parse_list(text: str, name: str) -> list[float]:
    try:
        vals = [float(x) for x in str(text).split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--{name} must be comma-separated numbers, got {text!r}") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"--{name} must be comma-separated finite numbers, got {text!r}")
    return vals


def _parse_speed(text: str) -> float:
    from ..units import parse_speed

    return float(parse_speed(text, name="--speed"))


def cmd_info(args) -> int:
    from ..hydro import load_database

    db = load_database(args.file)
    s = db.summary()
    if args.json:
        print(json.dumps(s, indent=1))
        return 0
    print(f"{s['name']}  ({s['source']})")
    print(f"  reference point: {s['reference']}")
    print(f"  mass {s['mass_kg']:.6g} kg, r_cg {s['r_cg_m']} m, rho {s['rho']:g} kg/m^3, g {s['g']:g} m/s^2")
    for k, v in s["main"].items():
        print(f"  {k}: {v}")
    f = s["freqs_rad_s"]
    print(f"  freqs: {f['n']} from {f['min']:.4g} to {f['max']:.4g} rad/s")
    h = s["headings_deg"]
    print(f"  headings: {len(h)} from {h[0]:g} to {h[-1]:g} deg (0 following, 180 head seas)")
    print(f"  velocities: {s['velocities_m_s']} m/s")
    print(f"  fields: {', '.join(s['fields'])}; extras: {', '.join(s['extras']) or '-'}")
    missing = [k for k in ("Lpp", "B", "T") if k not in s["main"]]
    if missing:
        print(f"  warning: no {', '.join(missing)} (m) in the particulars; a scenario that needs them will refuse "
              "this file")
    for n in s["notes"]:
        print(f"  note: {n}")
    return 0


def sweep_frequencies(db, *, lo: float, hi: float, min_count: int = 12, min_spacing: float = 0.06) -> np.ndarray:
    """Sweep frequencies (rad/s) in [lo, hi]: the database's own frequencies, thinned to
    ``min_spacing`` rad/s (so a multi-sine of a few hundred s resolves them), when at least
    ``min_count`` remain; else ``max(min_count, 13)`` equally spaced ones (interpolated)."""
    from ..hydro.frequency_domain import band_frequencies

    try:
        w = band_frequencies(db, lo=lo, hi=hi)
    except ValueError:
        w = np.array([])
    sub: list[float] = []
    for x in w:
        if not sub or x - sub[-1] >= min_spacing:
            sub.append(float(x))
    if len(sub) >= min_count:
        return np.array(sub)
    lo_ = max(lo, float(db.freqs[0]))
    hi_ = min(hi, float(db.freqs[-1]))
    return np.linspace(lo_, hi_, max(min_count, 13))


def validate(db, *, speed: float = 0.0, headings_deg=(90.0, 135.0, 180.0), dofs=DEFAULT_DOFS,
             band=(0.3, 1.5), dt: float = 0.01, viscous_omega: float | None = None, model=None) -> dict:
    """The ``validate`` result (module doc) as a dict; ``model`` a ready ``CumminsModel`` (optional)."""
    from ..hydro.database import dof_index
    from ..hydro.frequency_domain import compare, solve_rao

    dofs = tuple(dofs)
    for d in dofs:
        dof_index(d)
    lo, hi = band
    if not (0 < lo < hi):
        raise ValueError(f"band must be 0 < lo < hi rad/s, got {band!r}")
    db.require("added_mass", "damping", "restoring", "force_rao")
    iu = db.speed_index(speed)
    omega = sweep_frequencies(db, lo=lo, hi=hi)
    td_ok = speed == 0.0
    truth = None
    if td_ok:
        from ..truth.cummins import CumminsModel, CumminsTruth, regular_wave_sweep

        if model is None:
            model = CumminsModel.from_database(db, speed=0.0, viscous_omega=viscous_omega, a_inf_band=(lo, hi))
        truth = CumminsTruth(model, dt=dt)
        Bv = model.Bv
    else:
        w_v = db.freqs[0] if viscous_omega is None else float(viscous_omega)
        Bv = db.matrices(omega=[w_v], speed=db.velocities[iu])["Bv"][0]
    out: dict = {"dof": {d: {"heading_deg": {}} for d in dofs}}
    Fmax = np.abs(db.force_rao[iu]).max(axis=(0, 1))  # (6,) over all headings and frequencies
    for h_deg in headings_deg:
        h = math.radians(h_deg)
        X = solve_rao(db, omega=omega, heading=h, speed=speed, Bv=Bv)
        F = db.rao("force", omega=omega, heading=h, speed=speed)
        R = db.rao("motion", omega=omega, heading=h, speed=speed) if db.motion_rao is not None else None
        sw = regular_wave_sweep(truth, db, omega=omega, heading=h) if td_ok else None
        for d in dofs:
            k = dof_index(d)
            excited = bool(np.abs(F[:, k]).max() >= 1e-3 * Fmax[k]) if Fmax[k] > 0 else False
            entry = {"td_vs_fd_amp_rel_err": None, "td_vs_fd_phase_err_deg": None,
                     "fd_vs_db_amp_rel_err": None, "fd_vs_db_phase_err_deg": None, "n_freqs": int(omega.size),
                     "n_compared": 0, "excited": excited}
            if excited and R is not None:
                b = compare(X[:, k], R[:, k])
                entry["fd_vs_db_amp_rel_err"], entry["fd_vs_db_phase_err_deg"] = _num(b.amp_rel_err), _num(b.phase_err_deg)
                entry["n_compared"] = int(b.n_freqs)
            if excited and sw is not None:
                a = compare(sw.td[:, k], X[:, k])
                entry["td_vs_fd_amp_rel_err"], entry["td_vs_fd_phase_err_deg"] = _num(a.amp_rel_err), _num(a.phase_err_deg)
                entry["n_compared"] = int(a.n_freqs)
            out["dof"][d]["heading_deg"][f"{h_deg:g}"] = entry
    return out


def _num(x: float):
    return None if not math.isfinite(x) else float(x)


def cmd_validate(args) -> int:
    from ..hydro import load_database

    headings = _parse_list(args.headings, "headings")
    if any(abs(h) > 360 for h in headings):
        raise ValueError(f"--headings are degrees within ±360, got {args.headings!r}")
    band = _parse_list(args.band, "band")
    if len(band) != 2:
        raise ValueError(f"--band must be lo,hi in rad/s, got {args.band!r}")
    dofs = [d.strip() for d in args.dofs.split(",") if d.strip()]
    speed = _parse_speed(args.speed)
    if not (math.isfinite(args.dt) and args.dt > 0):
        raise ValueError(f"--dt must be a positive step in s, got {args.dt!r}")
    db = load_database(args.file)
    db.speed_index(speed)  # a speed not in the database fails here, before any work
    from ..hydro.database import dof_index

    for d in dofs:
        dof_index(d)
    model = None
    if args.plots and speed == 0.0:
        from ..truth.cummins import CumminsModel

        model = CumminsModel.from_database(db, viscous_omega=args.viscous_omega, a_inf_band=tuple(band))
        from ..viz.vessel_figs import write_radiation_figures

        paths = write_radiation_figures(db, model.radiation, Path(args.plots), Bv=model.Bv)
        for p_ in paths:
            print(f"wrote {p_}", file=sys.stderr)
    if speed != 0.0:
        print("shipcast vessel validate: the Cummins truth is zero-speed (eq 79); td_vs_fd fields are null",
              file=sys.stderr)
    res = validate(db, speed=speed, headings_deg=headings, dofs=dofs, band=tuple(band), dt=args.dt,
                   viscous_omega=args.viscous_omega, model=model)
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    print(f"{db.name}: speed {speed:g} m/s; errors where |RAO| > 10 % of max "
          f"(amplitude relative, phase deg)")
    print(f"  {'dof':<7s}{'heading':>8s}  {'TD vs FD amp':>12s} {'phase':>7s}  {'FD vs DB amp':>12s} {'phase':>7s}  "
          f"n compared / swept")
    f = lambda v, fmt: "-" if v is None else format(v, fmt)  # noqa: E731
    for d, v in res["dof"].items():
        for h, e in v["heading_deg"].items():
            if not e["excited"]:
                print(f"  {d:<7s}{h:>8s}  not excited at this heading (wave force < 1e-3 of its max)")
                continue
            print(f"  {d:<7s}{h:>8s}  {f(e['td_vs_fd_amp_rel_err'], '12.4f')} {f(e['td_vs_fd_phase_err_deg'], '7.2f')}  "
                  f"{f(e['fd_vs_db_amp_rel_err'], '12.4f')} {f(e['fd_vs_db_phase_err_deg'], '7.2f')}  "
                  f"{e['n_compared']} / {e['n_freqs']}")
    return 0
