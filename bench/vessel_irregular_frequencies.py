"""A WAMIT-layout MSS file with irregular frequencies, end to end: repaired at load, validated (TD vs FD), run.

    OPENBLAS_NUM_THREADS=1 nice .venv/bin/python bench/vessel_irregular_frequencies.py [--duration 1500] [--out DIR]

The MSS toolbox's WAMIT-derived FPSO, tanker and semi-submersible are not shipped with shipcast; this builds the
same layout (``write_mss_mat(layout="wamit")``: ω = 0 and ∞ rows, RAOs on their ``.w`` grid, everything about CO)
from the supply vessel (``tests/data/supply.mat``, MIT, ``tests/data/LICENSE-MSS.txt``) with irregular
frequencies injected as a lid-less panel code shows them (``with_injected_spikes``: sway damping negative at
2.09 rad/s, a one-frequency jump of heave added mass and roll damping at 1.57 rad/s), then runs
``shipcast vessel info``, ``vessel validate --headings 90,135,180`` and, through
``bench/vessel_station_keeping.py``'s scenario, ``run`` in heave-pitch and sway-roll-yaw (JONSWAP Hs 3 m,
ωp 0.75 rad/s, φ 60°, zero speed).  Prints what each says.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import sys
import tempfile
from pathlib import Path

from shipcast.cli import main as shipcast_main
from shipcast.hydro import load_database, write_mss_mat
from shipcast.hydro.irregular import with_injected_spikes
from shipcast.hydro.radiation import build_radiation_model

sys.path.insert(0, str(Path(__file__).parent))
from vessel_station_keeping import run_case  # noqa: E402

SUPPLY = Path(__file__).resolve().parents[1] / "tests" / "data" / "supply.mat"
#: in the waves' tail (the run refuses the repair: 1.4-2.5 rad/s carry several % of a 0.75-rad/s sea's energy)
SPIKES_MID = [(2.094, "B", 1, -1.0), (1.571, "A", 2, 0.4), (1.571, "B", 3, 0.6)]
#: above the waves, where the FPSO's and tanker's lie (3-6 rad/s): the last frequency, so the data are cut
SPIKES_HIGH = [(3.142, "B", 1, -1.0), (3.142, "B", 5, -1.0)]


def wamit_file(folder: Path, spikes, name: str) -> Path:
    db = load_database(SUPPLY)
    clean = build_radiation_model(db.freqs, db.added_mass[0], db.damping[0])
    bad = with_injected_spikes(db, spikes)
    bad = dataclasses.replace(bad, added_mass_zero=db.added_mass[:, 0], added_mass_inf=clean.A_inf[None])
    return write_mss_mat(bad, folder / f"{name}.mat", layout="wamit")


def _cli(argv: list[str]) -> str:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = shipcast_main(argv)
    return f"$ shipcast {' '.join(argv)}   (exit {rc})\n{out.getvalue()}" + (err.getvalue() if rc else "")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1500.0, help="sea time of each run, s")
    ap.add_argument("--out", type=Path, default=None, help="folder for the file (kept; default: temporary)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        work = args.out or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        mid = wamit_file(work, SPIKES_MID, "supply_wamit_irregular_mid")
        print(_cli(["vessel", "info", str(mid)]))
        print(_cli(["vessel", "validate", str(mid), "--headings", "90,135,180"]))
        with tempfile.TemporaryDirectory() as case:
            try:
                run_case(Path(case), file=mid, group="heave-pitch", hs=3.0, wm=0.75, heading_deg=60.0,
                         duration_s=args.duration, seed=175)
            except SystemExit as exc:
                print(f"run heave-pitch on {mid.name}: refused as it must be ({exc})")
        high = wamit_file(work, SPIKES_HIGH, "supply_wamit_irregular_high")
        print(_cli(["vessel", "validate", str(high), "--headings", "90,135,180"]))
        for wm in (0.6, 0.75):
            for group in ("heave-pitch", "sway-roll-yaw"):
                with tempfile.TemporaryDirectory() as case:
                    r = run_case(Path(case), file=high, group=group, hs=3.0, wm=wm, heading_deg=60.0,
                                 duration_s=args.duration, seed=175)
                print(f"run {high.name} {group}, wp {wm:g} rad/s: error/σ "
                      + ", ".join(f"{d} {e['ratio']:.3f}" for d, e in r["estimation"].items())
                      + f"; motion check: {r['motion_check'] or 'plausible'}")


if __name__ == "__main__":
    main()
