"""Does the growing refit schedule forecast worse than the uniform clock? ``identified`` with its default schedule
(``refit_growth`` 0.25: points from 60 s, every model the fit at a point) against the uniform clock t₀ + k·1800 s
(``refit_growth`` = 0, which reproduces the earlier schedule), the same fit_until, on the same log and the same
scored samples (from ``--score-from``, default fit_until), paired sample by sample as ``shipcast compare --log``
pairs estimators (the SE from the paired series' autocovariance).  Records: the buoy and the semi-submersible,
the test extracts by default (``--shared`` for the longer records of ../shared/data/measured).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/identified_schedule.py [--shared] [--fit-until 600]
"""

from __future__ import annotations

import argparse

from shipcast.io.logs import read_log
from shipcast.testbench.replay.log_compare import compare_log
from shipcast.testbench.replay.log_replay import horizons_on_clock

from identified_window import RECORDS, ROOT, SHARED  # bench/ is on the path of a script run from it


def schedule_table(log, *, fit_until_s: float, score_from_s: float, horizons_s=(2.0, 5.0, 10.0)) -> list[dict]:
    """Rows {channel, horizon_s, a (growing), b (uniform), diff, se}."""
    h, _ = horizons_on_clock(log, horizons_s)
    names = ["growing", "uniform"]
    comp = compare_log(log, names, horizons_s=h, score_from_s=score_from_s,
                       kinds={n: "identified" for n in names},
                       params={"growing": {"fit_until": fit_until_s},
                               "uniform": {"fit_until": fit_until_s, "refit_growth": 0.0}})
    return [{"channel": c, "horizon_s": float(hh), "a": d.a, "b": d.b, "diff": d.diff, "se": d.se}
            for hh, per in comp.paired["growing"]["uniform"]["prediction"].items() for c, d in per.items()]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", action="store_true", help="the records of ../shared/data/measured")
    ap.add_argument("--records", default=",".join(RECORDS))
    ap.add_argument("--fit-until", type=float, default=1800.0, help="s (default 1800, the estimator's)")
    ap.add_argument("--score-from", type=float, default=None, help="s (default fit_until)")
    a = ap.parse_args(argv)
    folder = SHARED / "data" / "measured" if a.shared else ROOT / "tests" / "data" / "measured"
    s0 = a.fit_until if a.score_from is None else a.score_from
    for rec in a.records.split(","):
        extract, full, columns, _ = RECORDS[rec]
        log = read_log(folder / (full if a.shared else extract), columns=columns)
        rows = schedule_table(log, fit_until_s=a.fit_until, score_from_s=s0)
        print(f"\n{rec} ({log.t.size} samples), fit_until {a.fit_until:g} s, scored from {s0:g} s: growing − uniform")
        print("| channel | horizon s | growing | uniform | diff ± paired SE | diff / SE |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            z = r["diff"] / r["se"] if r["se"] > 0 else float("nan")
            print(f"| {r['channel']} | {r['horizon_s']:.4g} | {r['a']:.4f} | {r['b']:.4f} | "
                  f"{r['diff']:+.4f} ± {r['se']:.4f} | {z:+.2f}{' *' if abs(z) >= 2 else ''} |")


if __name__ == "__main__":
    main()
