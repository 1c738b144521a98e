"""Does a wave-probe column help ``identified`` forecast the semi-submersible's heave?  Paired on one clock.

Three rows, each replayed on the same samples and scored on heave alone from ``--score-from`` (1800 s):

* ``heave only``: the log read with its heave column alone;
* ``wave input``: heave and the wave probe, the probe an exogenous input (``inputs = ["wave"]``: its lags are
  regressors of heave's equation, its future comes from its own AR inside the model, it is never forecast);
* ``joint``: heave and the probe as two channels of one model (the probe's equation takes heave's lags too).

The differences are paired sample by sample (:func:`shipcast.testbench.campaign.compare.paired_differences`,
the SE from the autocovariance of the paired series).  One row per sample is taken as 1 s (the basin run's
step is not documented).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/identified_inputs.py [--shared] [--fit-until 1200]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from shipcast.estimation.identify.identified import IdentifiedEstimator
from shipcast.io.logs import read_log
from shipcast.testbench.campaign.compare import paired_differences
from shipcast.testbench.replay.log_replay import replay_log

ROOT = Path(__file__).resolve().parents[1]
#: ../shared beside the checkout (or beside its worktree folder)
SHARED = next((d for d in (ROOT.parent / "shared", ROOT.parents[1] / "shared") if d.is_dir()), ROOT.parent / "shared")
H = (2.0, 5.0, 10.0)


def rows(path: Path, *, fit_until_s: float, score_from_s: float):
    alone = read_log(path, columns="t=sample,heave=heave")
    both = read_log(path, columns="t=sample,heave=heave,wave=wave_probe")
    cases = {"heave only": (alone, {}), "wave input": (both, {"inputs": ["wave"]}), "joint": (both, {})}
    errs, scores = {}, {}
    norm = None
    for name, (log, params) in cases.items():
        res = replay_log(log, IdentifiedEstimator(fit_until=fit_until_s, **params), horizons_s=H,
                         score_from_s=score_from_s, rng=np.random.default_rng(0))
        j = list(res.channels).index("heave")
        errs[name] = {h: {"heave": res.prediction_errors(h)[:, j]} for h in H}
        scores[name] = {h: res.scores.prediction[h]["heave"].normalised_error for h in H}
        if norm is None:
            norm = {"heave": float(res.normaliser()[j])}
    return scores, paired_differences(errs, normaliser=norm)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", action="store_true", help="the whole run in ../shared/data/measured")
    ap.add_argument("--fit-until", type=float, default=1200.0, help="s")
    ap.add_argument("--score-from", type=float, default=1800.0, help="s")
    a = ap.parse_args(argv)
    path = (SHARED / "data" / "measured" / "semisub_run1.csv" if a.shared
            else ROOT / "tests" / "data" / "measured" / "semisub_run1_3000.csv")
    scores, paired = rows(path, fit_until_s=a.fit_until, score_from_s=a.score_from)
    print(f"{path.name}: identified fitted on {a.fit_until:g} s, heave scored from {a.score_from:g} s")
    print("| row | " + " | ".join(f"heave {h:g} s" for h in H) + " | " + " | ".join(
        f"{h:g} s: row − heave only" for h in H) + " |")
    print("|---|" + "---|" * (2 * len(H)))
    for name in scores:
        cells = [f"{scores[name][h]:.4f}" for h in H]
        for h in H:
            d = paired.get(name, {}).get("heave only", {}).get("prediction", {}).get(h, {}).get("heave")
            cells.append("-" if d is None else f"{d.diff:+.4f} ± {d.se:.4f}{' *' if abs(d.diff) > 2 * d.se else ''}")
        print(f"| {name} | " + " | ".join(cells) + " |")
    print("`*`: |diff| > 2 paired SE (negative: the row forecasts heave better than heave alone)")


if __name__ == "__main__":
    main()
