"""``shipcast vessel info FILE`` and ``shipcast vessel validate FILE [--speed 0] [--headings 90,135,180] [--json]``.

``info`` prints a database's particulars and axes, GM_T and GM_L, the natural periods and damping ratios of
heave, roll and pitch (``shipcast.hydro.seakeeping``) and what was repaired; ``--plots DIR`` draws the RAOs
(amplitude and phase against ω, by heading) and the added-mass and damping curves.

Both commands repair a database's irregular frequencies first (``shipcast.hydro.irregular``: negative
damping and narrow spikes of A and B, removed and interpolated or cut above with the β/ω³ tail) and print
what they repaired as a table (``irregular_frequencies`` in the JSON); ``--strict`` refuses such a file in
one line (exit 2), as ``[vessel] strict = true`` does for a run.

``validate`` runs regular-wave sweeps in
the MuJoCo Cummins truth (``shipcast.truth.cummins``) and compares the steady-state response
(a) with the frequency-domain solution of the same database,
[−ω²(MRB + A(ω)) + iω(B(ω) + Bv) + C]⁻¹F(ω) (``td_vs_fd``), and (b) that frequency-domain
solution with the database's own motion RAOs (``fd_vs_db``, on the database's own frequencies
in the band, where its RAOs are data and not interpolations).  Errors are taken where |RAO|
> 10 % of its maximum over frequency.  ``--plots DIR`` also writes the radiation figures
(A, B and fits; K(t) and the state-space responses).

Headings are the database's β in degrees (180 = head seas, 90 = beam seas), not a scenario's
report heading φ = 180° − β (``shipcast.conventions.report_heading``); the table header says so.

The sweep frequencies (``sweep_frequencies``) are the database's own, thinned, plus three within
±2ζω_n of each lightly damped (ζ < 0.1) resonance of heave, roll and pitch, so that the gate
cannot pass by stepping over a peak; ``resonances`` in the result lists them.  Where FD against
the database misses 3 % / 3°, the entry's ``fd_vs_db_data`` says what the database's RAOs leave
unbalanced in the file's own equations (a damping they carry and the file lacks, typically
roll), and the table marks the row ``[data n]`` with a pointer to docs/validation_vessel.md.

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

from ..checks import finite_float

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
    pi.add_argument("--strict", action="store_true", help="refuse a file with irregular frequencies instead of "
                                                           "repairing them")
    pi.add_argument("--plots", default=None, metavar="DIR", help="also draw the RAOs and the added-mass and damping "
                                                                  "curves (PNG) into DIR")
    pi.set_defaults(func=cmd_info)
    pv = sub.add_parser("validate", help="regular-wave sweeps in the MuJoCo Cummins truth vs FD and the database RAOs")
    pv.add_argument("file", help="vessel database (.mat MSS, .nc Capytaine)")
    pv.add_argument("--speed", default="0", help="forward speed, m/s or with a unit (e.g. 5kn); default 0")
    pv.add_argument("--headings", default="90,135,180", help="headings in degrees, comma separated (default %(default)s)")
    pv.add_argument("--dofs", default=",".join(DEFAULT_DOFS), help="DOFs to report (default %(default)s)")
    pv.add_argument("--band", default="0.3,1.5", help="frequency band lo,hi in rad/s (default %(default)s)")
    pv.add_argument("--dt", type=finite_float("--dt", positive=True, unit="s"), default=0.01,
                    help="MuJoCo physics step, s (default %(default)s)")
    pv.add_argument("--viscous-omega", type=finite_float("--viscous-omega", positive=True), default=None, help="frequency (rad/s) at which Bv(ω) is taken")
    pv.add_argument("--json", action="store_true", help="print the JSON result only")
    pv.add_argument("--plots", default=None, metavar="DIR", help="also write the radiation figures (PNG) to DIR")
    pv.add_argument("--strict", action="store_true", help="refuse a file with irregular frequencies instead of "
                                                           "repairing them")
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
    from ...units import parse_speed

    return float(parse_speed(text, name="--speed"))


def _load(args):
    """The database of ``args.file`` with its irregular frequencies repaired (or refused with ``--strict``)."""
    from ...hydro import load_database
    from ...hydro.irregular import repaired_or_refused

    return repaired_or_refused(load_database(args.file), strict=args.strict, where=Path(args.file).name)


def cmd_info(args) -> int:
    from ...hydro.seakeeping import seakeeping_summary, summary_lines

    db, repair = _load(args)
    s = db.summary()
    can_solve = all(getattr(db, k) is not None for k in ("added_mass", "damping", "restoring"))
    s["seakeeping"] = seakeeping_summary(db, speed=float(db.velocities[0])) if can_solve else None
    s["irregular_frequencies"] = repair.to_dict()
    if args.plots:
        from ...viz.vessel_figs import write_database_figures

        for p_ in write_database_figures(db, Path(args.plots)):
            print(f"wrote {p_}", file=sys.stderr)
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
    if s["seakeeping"] is not None:
        print("\n".join(summary_lines(s["seakeeping"])))
    print("\n".join("  " + x for x in repair.table()))
    for n in s["notes"]:
        print(f"  note: {n}")
    return 0


def sweep_frequencies(db, *, lo: float, hi: float, min_count: int = 12, min_spacing: float = 0.06,
                      Bv=None, speed: float = 0.0) -> np.ndarray:
    """The gate's sweep frequencies (rad/s) in [lo, hi]: the database's own frequencies thinned to
    ``min_spacing`` rad/s (else ``max(min_count, 13)`` equally spaced ones), plus three within
    ±2ζω_n of each lightly damped resonance of heave, roll and pitch (ζ < 0.1 from the database's
    M, A, B, C at ``speed`` m/s and ``Bv`` (6, 6); None = the truth's default, Bv(ω) at the lowest
    data frequency).  See ``shipcast.hydro.frequency_domain.gate_frequencies``."""
    from ...hydro.frequency_domain import gate_frequencies, resonances

    if Bv is None:
        Bv = db.matrices(omega=[db.freqs[0]], speed=speed)["Bv"][0]
    peaks = resonances(db, Bv=Bv, speed=speed)
    return gate_frequencies(db, lo=lo, hi=hi, peaks=peaks, min_count=min_count, min_spacing=min_spacing)


#: where the table's data flag points
DATA_FLAG_DOC = "docs/validation_vessel.md, section 'Lightly damped roll'"
#: the gate's bound, also the threshold above which an FD-vs-DB disagreement is explained
GATE_AMP, GATE_PHASE_DEG = 0.03, 3.0


def validate(db, *, speed: float = 0.0, headings_deg=(90.0, 135.0, 180.0), dofs=DEFAULT_DOFS,
             band=(0.3, 1.5), dt: float = 0.01, viscous_omega: float | None = None, model=None,
             time_domain: bool = True) -> dict:
    """The ``validate`` result (module doc) as a dict; ``model`` a ready ``CumminsModel`` (optional);
    ``time_domain=False`` skips the MuJoCo sweeps (the ``td_vs_fd`` fields are then null).

    Headings are the database's β in degrees (180 = head seas).  Besides the per-entry errors the
    result has ``resonances`` (the lightly damped ones the sweep samples densely: DOF, ω_n, ζ) and,
    per entry, ``fd_vs_db_data``: null, or where FD against the database misses the 3 %/3° bound,
    what the database's RAOs leave unbalanced in the file's own equations (``data_residual``).
    """
    from ...hydro.database import dof_index
    from ...hydro.frequency_domain import band_frequencies, compare, data_residual, resonances, solve_rao
    from ...hydro.radiation import DOF_NAMES

    dofs = tuple(dofs)
    for d in dofs:
        dof_index(d)
    lo, hi = band
    if not (0 < lo < hi):
        raise ValueError(f"band must be 0 < lo < hi rad/s, got {band!r}")
    db.require("added_mass", "damping", "restoring", "force_rao")
    iu = db.speed_index(speed)
    td_ok = speed == 0.0 and time_domain
    truth = None
    if td_ok:
        from ...truth.database.cummins import CumminsModel, CumminsTruth, regular_wave_sweep

        if model is None:
            model = CumminsModel.from_database(db, speed=0.0, viscous_omega=viscous_omega, a_inf_band=(lo, hi))
        truth = CumminsTruth(model, dt=dt)
        Bv = model.Bv
    else:
        w_v = db.freqs[0] if viscous_omega is None else float(viscous_omega)
        Bv = db.matrices(omega=[w_v], speed=db.velocities[iu])["Bv"][0]
    omega = sweep_frequencies(db, lo=lo, hi=hi, Bv=Bv, speed=float(db.velocities[iu]))
    peaks = resonances(db, Bv=Bv, speed=float(db.velocities[iu]))
    if td_ok and omega.size > 1 and 6 * np.pi / float(np.min(np.diff(omega))) > 2e4:
        LOG.warning("%s: the sharpest resonance (zeta %.2g) needs a %.0f-s multi-sine window per heading",
                    db.name, min(r.zeta for r in peaks) if peaks else float("nan"),
                    6 * np.pi / float(np.min(np.diff(omega))))
    out: dict = {"headings": "database beta, deg (180 = head seas, 90 = beam seas; report phi = 180 - beta)",
                 "omega_rad_s": omega.tolist(),
                 "resonances": [{"dof": DOF_NAMES[r.dof], "omega_n_rad_s": r.omega_n, "zeta": r.zeta,
                                 "n_within_2_zeta_omega_n": int(np.sum(np.abs(omega - r.omega_n) <= 2 * r.half_width))}
                                for r in peaks],
                 "dof": {d: {"heading_deg": {}} for d in dofs}}
    Fmax = np.abs(db.force_rao[iu]).max(axis=(0, 1))  # (6,) over all headings and frequencies
    try:
        w_db = band_frequencies(db, lo=lo, hi=hi)
    except ValueError:
        w_db = np.array([])
    for h_deg in headings_deg:
        h = math.radians(h_deg)
        X = solve_rao(db, omega=omega, heading=h, speed=speed, Bv=Bv)
        F = db.rao("force", omega=omega, heading=h, speed=speed)
        R = None
        if db.motion_rao is not None and w_db.size:  # on the database's own frequencies: its RAOs are data there
            X_db = solve_rao(db, omega=w_db, heading=h, speed=speed, Bv=Bv)
            R = db.rao("motion", omega=w_db, heading=h, speed=speed)
        sw = regular_wave_sweep(truth, db, omega=omega, heading=h) if td_ok else None
        for d in dofs:
            k = dof_index(d)
            excited = bool(np.abs(F[:, k]).max() >= 1e-3 * Fmax[k]) if Fmax[k] > 0 else False
            entry = {"td_vs_fd_amp_rel_err": None, "td_vs_fd_phase_err_deg": None,
                     "fd_vs_db_amp_rel_err": None, "fd_vs_db_phase_err_deg": None, "n_freqs": int(omega.size),
                     "n_compared": 0, "excited": excited, "fd_vs_db_data": None}
            if excited and R is not None:
                b = compare(X_db[:, k], R[:, k])
                entry["fd_vs_db_amp_rel_err"], entry["fd_vs_db_phase_err_deg"] = _num(b.amp_rel_err), _num(b.phase_err_deg)
                entry["n_compared"] = int(b.n_freqs)
                if b.n_freqs and (b.amp_rel_err > GATE_AMP or b.phase_err_deg > GATE_PHASE_DEG):
                    res = data_residual(db, omega=w_db, heading=h, dof=k, speed=speed, Bv=Bv)
                    entry["fd_vs_db_data"] = {"kind": res.kind, "omega_peak_rad_s": res.omega_peak,
                                              "missing_damping": res.missing_damping, "file_damping": res.file_damping,
                                              "missing_stiffness": res.missing_stiffness, "explained_in": DATA_FLAG_DOC}
            if excited and sw is not None:
                a = compare(sw.td[:, k], X[:, k])
                entry["td_vs_fd_amp_rel_err"], entry["td_vs_fd_phase_err_deg"] = _num(a.amp_rel_err), _num(a.phase_err_deg)
                entry["n_compared"] = int(a.n_freqs)
            out["dof"][d]["heading_deg"][f"{h_deg:g}"] = entry
    return out


def format_table(res: dict, *, name: str, speed: float) -> list[str]:
    """The ``validate`` table (lines of text) of a ``validate`` result; FD-vs-DB disagreements that the
    database's own RAOs cause are marked ``[data]`` in the row and explained below the table."""
    lines = [f"{name}: speed {speed:g} m/s; errors where |RAO| > 10 % of max (amplitude relative, phase deg)",
             "  headings: the database's beta (180 = head seas, 90 = beam seas; a scenario's report heading "
             "phi = 180 - beta)"]
    for r in res.get("resonances", []):
        lines.append(f"  lightly damped {r['dof']}: omega_n {r['omega_n_rad_s']:.4f} rad/s, zeta {r['zeta']:.4f}; "
                     f"{r['n_within_2_zeta_omega_n']} sweep frequencies within +-2 zeta omega_n")
    lines.append(f"  {'dof':<7s}{'beta deg':>8s}  {'TD vs FD amp':>12s} {'phase':>7s}  {'FD vs DB amp':>12s} {'phase':>7s}  "
                 f"n compared / swept")
    f = lambda v, fmt: "-" if v is None else format(v, fmt)  # noqa: E731
    flagged = []
    for d, v in res["dof"].items():
        for h, e in v["heading_deg"].items():
            if not e["excited"]:
                lines.append(f"  {d:<7s}{h:>8s}  not excited at this heading (wave force < 1e-3 of its max)")
                continue
            row = (f"  {d:<7s}{h:>8s}  {f(e['td_vs_fd_amp_rel_err'], '12.4f')} {f(e['td_vs_fd_phase_err_deg'], '7.2f')}  "
                   f"{f(e['fd_vs_db_amp_rel_err'], '12.4f')} {f(e['fd_vs_db_phase_err_deg'], '7.2f')}  "
                   f"{e['n_compared']} / {e['n_freqs']}")
            data = e.get("fd_vs_db_data")
            if data is not None:
                flagged.append((d, h, data))
                row += f"  [data {len(flagged)}]"
            lines.append(row)
    for i, (d, h, data) in enumerate(flagged, 1):
        unit = "N s/m" if d in ("surge", "sway", "heave") else "N m s/rad"
        if data["kind"] == "damping":
            what = (f"the database's RAOs carry a {d} damping {data['missing_damping']:.3g} {unit} that the file lacks "
                    f"(the file has {data['file_damping']:.3g}) at {data['omega_peak_rad_s']:.3g} rad/s")
        else:
            what = (f"the database's RAOs do not solve the file's own {d} equation: missing damping "
                    f"{data['missing_damping']:.3g} {unit} (file {data['file_damping']:.3g}), stiffness/inertia "
                    f"{data['missing_stiffness']:.3g} at {data['omega_peak_rad_s']:.3g} rad/s")
        lines.append(f"  [data {i}] {d} beta {h}: {what}; FD vs DB then measures the data, not shipcast "
                     f"(see {data['explained_in']})")
    return lines


def _num(x: float):
    return None if not math.isfinite(x) else float(x)


def cmd_validate(args) -> int:
    headings = _parse_list(args.headings, "headings")
    if any(abs(h) > 360 for h in headings):
        raise ValueError(f"--headings are degrees within ±360, got {args.headings!r}")
    band = _parse_list(args.band, "band")
    if len(band) != 2:
        raise ValueError(f"--band must be lo,hi in rad/s, got {args.band!r}")
    dofs = [d.strip() for d in args.dofs.split(",") if d.strip()]
    speed = _parse_speed(args.speed)
    db, repair = _load(args)
    db.speed_index(speed)  # a speed not in the database fails here, before any work
    from ...hydro.database import dof_index

    for d in dofs:
        dof_index(d)
    model = None
    if args.plots and speed == 0.0:
        from ...truth.database.cummins import CumminsModel

        model = CumminsModel.from_database(db, viscous_omega=args.viscous_omega, a_inf_band=tuple(band))
        from ...viz.vessel_figs import write_radiation_figures

        paths = write_radiation_figures(db, model.radiation, Path(args.plots), Bv=model.Bv)
        for p_ in paths:
            print(f"wrote {p_}", file=sys.stderr)
    if speed != 0.0:
        print("shipcast vessel validate: the Cummins truth is zero-speed (eq 79); td_vs_fd fields are null",
              file=sys.stderr)
    res = validate(db, speed=speed, headings_deg=headings, dofs=dofs, band=tuple(band), dt=args.dt,
                   viscous_omega=args.viscous_omega, model=model)
    res["irregular_frequencies"] = repair.to_dict()
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    print("\n".join(format_table(res, name=db.name, speed=speed) + ["  " + x for x in repair.table()]))
    return 0
