"""How much the ``identified`` model's scores move with its fit window: fitted on 500 s or on 600 s of a record.

Both fits of one record are replayed on the same log and scored on the same samples (from ``--score-from``, 600 s
by default, so neither model has seen them), and paired sample by sample as ``shipcast compare --log`` pairs
estimators (:func:`shipcast.testbench.replay.log_compare.compare_log`: the SE from the autocovariance of the
paired series).  The claim checked is the robustness criterion of the identified model: every channel and
horizon changes by less than 2 paired SE (a difference of round-off, within 1e-9 of the score, is the same model
and counts as 0).  Records: the buoy and the semi-submersible, the test extracts by
default (``--shared`` for the longer records of ../shared/data/measured).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/identified_window.py [--shared] [--param KEY=VALUE]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from shipcast.io.logs import read_log
from shipcast.testbench.replay.log_compare import compare_log
from shipcast.testbench.replay.log_replay import horizons_on_clock

ROOT = Path(__file__).resolve().parents[1]
#: ../shared beside the checkout (or beside its worktree folder)
SHARED = next((d for d in (ROOT.parent / "shared", ROOT.parents[1] / "shared") if d.is_dir()), ROOT.parent / "shared")
#: a difference within this fraction of the score is round-off: the two runs hold the same model (their SE is
#: round-off too, and the ratio means nothing); counted as 0 SE
SAME = 1e-9
#: (test extract, the shared record, columns, estimator params) of each record
RECORDS = {
    "buoy": ("waverider_00-01h.csv", "waverider_00-06h.csv", "t=time_s,heave=heave_m,north=north_m,west=west_m", {}),
    "semi-sub": ("semisub_run1_3000.csv", "semisub_run1.csv", "t=sample,heave=heave,wave=wave_probe", {}),
}


def json_params(items) -> dict:
    """``--param KEY=VALUE`` options, each value read as JSON where it parses (lists, numbers), else as text."""
    params = {}
    for kv in items:
        k, v = kv.split("=", 1)
        try:
            params[k] = json.loads(v)
        except json.JSONDecodeError:
            params[k] = v
    return params


def window_table(log, *, fits_s=(500.0, 600.0), score_from_s: float = 600.0, horizons_s=(2.0, 5.0, 10.0),
                 params=None) -> list[dict]:
    """Rows {channel, horizon_s, a, b, diff, se} of the fit on ``fits_s[0]`` s against ``fits_s[1]`` s."""
    h, _ = horizons_on_clock(log, horizons_s)
    names = [f"fit{f:g}" for f in fits_s]
    comp = compare_log(log, names, horizons_s=h, score_from_s=score_from_s,
                       kinds={n: "identified" for n in names},
                       params={n: dict(params or {}, fit_until=f) for n, f in zip(names, fits_s)})
    out = []
    for hh, per in comp.paired[names[0]][names[1]]["prediction"].items():
        for c, d in per.items():
            out.append({"channel": c, "horizon_s": float(hh), "a": d.a, "b": d.b, "diff": d.diff, "se": d.se})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", action="store_true", help="the records of ../shared/data/measured")
    ap.add_argument("--records", default=",".join(RECORDS))
    ap.add_argument("--param", action="append", default=[], help="KEY=VALUE for identified (JSON value)")
    a = ap.parse_args(argv)
    params = json_params(a.param)
    folder = SHARED / "data" / "measured" if a.shared else ROOT / "tests" / "data" / "measured"
    worst = 0.0
    for rec in a.records.split(","):
        extract, full, columns, rec_params = RECORDS[rec]
        log = read_log(folder / (full if a.shared else extract), columns=columns)
        rows = window_table(log, params=rec_params | params)
        print(f"\n{rec} ({log.t.size} samples), identified {rec_params | params or ''}: fit 500 s vs 600 s, "
              f"scored from 600 s")
        print("| channel | horizon s | fit 500 s | fit 600 s | diff ± paired SE | |diff| / SE |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            zz = abs(r["diff"]) / r["se"] if r["se"] > 0 else float("inf")
            if abs(r["diff"]) <= SAME * max(abs(r["a"]), abs(r["b"])):
                zz = 0.0  # the same model: round-off, where the SE is round-off too
            worst = max(worst, zz)
            print(f"| {r['channel']} | {r['horizon_s']:.4g} | {r['a']:.4f} | {r['b']:.4f} | "
                  f"{r['diff']:+.4f} ± {r['se']:.4f} | {zz:.2f}{' **' if zz >= 2 else ''} |")
    print(f"\nlargest |diff| / SE: {worst:.2f} ({'within' if worst < 2 else 'NOT within'} 2 paired SE)")


if __name__ == "__main__":
    main()
