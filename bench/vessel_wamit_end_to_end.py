"""The MSS toolbox's WAMIT output sets (``tests/data/wamit``) through the reader, the irregular-frequency
repair and ``vessel validate`` (time domain against frequency domain), one table per set.

    PYTHONPATH=src python bench/vessel_wamit_end_to_end.py [--sets fpso,semisub] [--json OUT.json]

The sets have no low-order ``.gdf`` (their geometry was a subroutine), so the length scale, gravity
and particulars are passed as their ``.out`` files print them (see ``tests/data/wamit/README.md``).
The WAMIT headings 0-180 deg become shipcast's beta = 360 - beta_W, i.e. 180-360 deg: beam seas are
270 deg here, the mirror image of 90 deg for these port-starboard-symmetric hulls.  Both sets carry a
subset of their exciting-force files (four headings, 90-180 deg in WAMIT's terms).

``--run``: the set is given to ``shipcast run`` as a vessel file (``[vessel] file`` and ``[vessel.wamit]``,
the same scales and particulars) in heave-pitch and sway-roll-yaw on a long-crested JONSWAP sea at zero
speed (``--hs``, ``--tp``, ``--heading``: default Hs 3.5 m, Tp 11 s, report heading -45 deg, i.e. beta
225 deg) for ``--duration`` s and each of ``--seeds``; every error/sigma is printed.  ``--roll-damping-ratio``:
the external roll damping (a fraction of critical, ``[vessel] roll_damping_ratio``); default the FPSO vessel
file's 0.05, 0 for the set's potential damping only.  ``--max-fit-error``: the vessel file's ``[vessel]
max_fit_error`` (the largest force-fit error its filter models accept; default unset, i.e. 0.3).  ``--groups``: the
groups of ``--run`` (default both).  ``--pitch-refit``: the filter models with pitch's force refitted by its effect
on the motion (``build_database_model``'s ``pitch_refit``; off by default).  ``--sea-model report``: the filter
models with the report's sea filter as their own sea, not the one fitted to the design sea (the default).
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "wamit"

#: the FPSO's external roll damping as its vessel file gives it (tests/data/wamit/fpso/fpso.toml)
ROLL_DAMPING = {"fpso": 0.05}

#: per set: the .1 file and load_wamit's arguments as the set's .out file prints them
SETS = {
    "fpso": (DATA / "fpso" / "fpso.1",
             dict(ulen=1.0, g=9.81, rho=1025.0, mass_kg=1025.0 * 97960.9, lpp=200.0, beam=44.0, draught=12.0)),
    "semisub": (DATA / "semisub" / "semisub.1", dict(ulen=1.0, g=9.81, lpp=115.0, beam=80.0, draught=21.0)),
    "tanker": (DATA / "tanker" / "tanker.1", dict(ulen=1.0, g=9.80665, lpp=246.0, beam=46.0, draught=10.0)),
}


def run(name: str, *, headings_deg, dt: float, roll_damping_ratio: float | None = None) -> dict:
    from shipcast.cli.data.vessel import format_table, validate
    from shipcast.hydro import load_wamit
    from shipcast.hydro.irregular import repaired_or_refused
    from shipcast.hydro.external.roll_damping import with_roll_damping

    path, kw = SETS[name]
    raw = load_wamit(path, **kw)
    if roll_damping_ratio:
        raw = with_roll_damping(raw, roll_damping_ratio)
    db, rep = repaired_or_refused(raw)
    out = {"set": name, "n_freqs": int(db.freqs.size), "repair": rep.to_dict(), "validate": None}
    print(f"== {name}: {db.freqs.size} frequencies {db.freqs.min():.3g}-{db.freqs.max():.3g} rad/s; "
          f"{rep.summary_line()}")
    print("\n".join(rep.table()))
    if db.force_rao is None:
        print(f"{name}: no exciting forces in the set: validate skipped")
        return out
    t0 = time.perf_counter()
    res = validate(db, headings_deg=headings_deg, dt=dt)
    out["validate"] = res
    out["validate_wall_s"] = time.perf_counter() - t0
    print("\n".join(format_table(res, name=db.name, speed=0.0)))
    print(f"({out['validate_wall_s']:.0f} s)")
    return out


#: load_wamit's argument -> ([vessel.wamit] key, unit) of a vessel file
_WAMIT_KEYS = {"ulen": ("ulen", "m"), "g": ("g", "m/s^2"), "rho": ("rho", "kg/m^3"), "mass_kg": ("mass", "kg"),
               "lpp": ("lpp", "m"), "beam": ("beam", "m"), "draught": ("draught", "m")}


@contextlib.contextmanager
def builds_with(**options):
    """Inside, the filter models a vessel file builds (``shipcast.vessel.database``) take ``options`` of
    ``build_database_model`` that a vessel file does not set (``pitch_refit=True``, ``sea_model="report"``); none:
    as built."""
    from shipcast.vessel import database as vessel_database
    build = vessel_database.database_filter_model
    if options:
        vessel_database.database_filter_model = functools.partial(build, **options)
    try:
        yield
    finally:
        vessel_database.database_filter_model = build


def build_options(pitch_refit: bool = False, sea_model: str = "fitted") -> dict:
    """The options of :func:`builds_with` that differ from the builder's defaults."""
    out = {"pitch_refit": True} if pitch_refit else {}
    return out | ({"sea_model": sea_model} if sea_model != "fitted" else {})


def vessel_file(name: str, work: Path, *, roll_damping_ratio: float | None = None,
                max_fit_error: float | None = None) -> Path:
    """A vessel file (``[vessel] file``, ``roll_damping_ratio``, ``[vessel.wamit]``) of the set ``name``, written
    into ``work``."""
    path, kw = SETS[name]
    lines = ["[vessel]", f'file = "{path.resolve().as_posix()}"']
    if roll_damping_ratio:
        lines.append(f"roll_damping_ratio = {roll_damping_ratio!r}")
    if max_fit_error is not None:
        lines.append(f"max_fit_error = {max_fit_error!r}")
    lines.append("[vessel.wamit]")
    lines += [f'{_WAMIT_KEYS[k][0]} = "{v!r}{_WAMIT_KEYS[k][1]}"' for k, v in kw.items()]
    out = work / f"{name}_vessel.toml"
    out.write_text("\n".join(lines) + "\n")
    return out


def run_groups(name: str, *, duration_s: float, work: Path, hs_m: float, tp_s: float, heading_deg: float,
               spectrum: str = "jonswap", roll_damping_ratio: float | None = None, seed: int = 175,
               max_fit_error: float | None = None, groups=None) -> dict:
    import io

    from database_vessels_end_to_end import GROUPS, scenario_text
    from shipcast.cli import main as shipcast_main

    vfile = vessel_file(name, work, roll_damping_ratio=roll_damping_ratio, max_fit_error=max_fit_error)
    out = {}
    for group in groups or GROUPS:
        stem = f"{name}_{group}_{seed}".replace("-", "_")
        toml = work / f"{stem}.toml"
        text = scenario_text(name=stem, file=vfile.resolve(), group=group, duration_s=duration_s, hs=f"{hs_m:g}m",
                             wm=f"{2 * 3.141592653589793 / tp_s:.4f}rad/s", spreading=0)
        text = text.replace('heading = "45deg"', f'heading = "{heading_deg:g}deg"').replace("seed = 175", f"seed = {seed}")
        if spectrum != "jonswap":
            text = text.replace('spectrum = "jonswap"\ngamma = 3.3\n', f'spectrum = "{spectrum}"\n')
        toml.write_text(text)
        err = io.StringIO()
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            rc = shipcast_main(["run", str(toml), "--out", str(work / f"out_{stem}"), "--no-figures"])
        if rc not in (0, None):
            print(f"{name} {group}: shipcast run exited {rc}: {err.getvalue().strip()[-400:]}")
            continue
        sc = json.loads((work / f"out_{stem}" / "summary.json").read_text())["scores"]
        out[group] = {d: e["ratio"] for d, e in sc["estimation"].items()}
        # a DOF the filter model holds still (the semi-sub's pitch in beam seas) has no sigma and no ratio
        print(f"{name} {group}: error/sigma " + ", ".join(f"{d} {'n/a' if r is None else f'{r:.2f}'}"
                                                         for d, r in out[group].items())
              + f" ({time.perf_counter() - t0:.0f} s)", flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", default="fpso,semisub", help="comma-separated set names (%(default)s)")
    ap.add_argument("--headings", default="180,225,270", help="shipcast headings, deg (%(default)s)")
    ap.add_argument("--dt", type=float, default=0.01, help="MuJoCo step, s (%(default)s)")
    ap.add_argument("--json", default=None, help="write the results to this JSON file")
    ap.add_argument("--run", action="store_true", help="also shipcast run both groups (sets with forces)")
    ap.add_argument("--duration", type=float, default=1800.0, help="sea time of --run, s (%(default)s)")
    ap.add_argument("--hs", type=float, default=3.5, help="significant wave height of --run, m (%(default)s)")
    ap.add_argument("--tp", type=float, default=11.0, help="peak period of --run, s (%(default)s)")
    ap.add_argument("--heading", type=float, default=-45.0, help="report heading of --run, deg (%(default)s)")
    ap.add_argument("--spectrum", default="jonswap", choices=("jonswap", "bretschneider"),
                    help="sea spectrum of --run (%(default)s; JONSWAP with gamma 3.3)")
    ap.add_argument("--max-fit-error", type=float, default=None,
                    help="[vessel] max_fit_error of the vessel file (a fraction; default unset: 0.3)")
    ap.add_argument("--roll-damping-ratio", type=float, default=None,
                    help="external roll damping, a fraction of critical (default the set's vessel file's: "
                         + ", ".join(f"{k} {v:g}" for k, v in ROLL_DAMPING.items()) + "; 0: potential damping only)")
    ap.add_argument("--seeds", default="175", help="comma-separated seeds of --run (%(default)s)")
    ap.add_argument("--groups", default="heave-pitch,sway-roll-yaw", help="groups of --run (%(default)s)")
    ap.add_argument("--no-validate", action="store_true", help="skip vessel validate (--run only)")
    ap.add_argument("--pitch-refit", action="store_true",
                    help="filter models with pitch's force refitted by its effect on the motion (build_database_model's "
                         "pitch_refit, which a vessel file does not set)")
    ap.add_argument("--sea-model", default="fitted", choices=("fitted", "report"),
                    help="the filter models' own sea: fitted to the design sea or the report's filter (%(default)s)")
    ap.add_argument("--work", type=Path, default=None, help="folder for --run's files (default: temporary)")
    args = ap.parse_args(argv)
    builds_with(**build_options(args.pitch_refit, args.sea_model)).__enter__()  # for the rest of this process
    names = [s.strip() for s in args.sets.split(",") if s.strip()]
    bad = [s for s in names if s not in SETS]
    if bad:
        print(f"--sets: unknown set {bad[0]!r}; known: {', '.join(SETS)}", file=sys.stderr)
        return 2
    headings = [float(h) for h in args.headings.split(",")]
    ratio = {s: ROLL_DAMPING.get(s) if args.roll_damping_ratio is None else args.roll_damping_ratio for s in names}
    results = ([{"set": s, "validate": True} for s in names] if args.no_validate
               else [run(s, headings_deg=headings, dt=args.dt, roll_damping_ratio=ratio[s]) for s in names])
    for r in results:
        r["roll_damping_ratio"] = ratio[r["set"]]
    if args.run:
        import tempfile

        sys.path.insert(0, str(Path(__file__).resolve().parent))
        with tempfile.TemporaryDirectory() as tmp:
            work = args.work or Path(tmp)
            work.mkdir(parents=True, exist_ok=True)
            for r in results:
                if r["validate"] is not None:
                    r["run_error_over_sigma"] = {
                        seed: run_groups(r["set"], duration_s=args.duration, work=work, hs_m=args.hs, tp_s=args.tp,
                                         heading_deg=args.heading, spectrum=args.spectrum,
                                         roll_damping_ratio=ratio[r["set"]], seed=int(seed),
                                         max_fit_error=args.max_fit_error, groups=args.groups.split(","))
                        for seed in args.seeds.split(",")}
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
