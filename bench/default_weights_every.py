"""How often must the ``default`` forecaster re-solve its weights: scores against ``weights_every_s``.

The weights are re-solved from moments that forget over ``memory_s`` (1800 s), so holding them a few
seconds between solves should cost nothing measurable, and a solve (48 stacked systems and their
shrinkage, every sample at the buoy's 0.78 s) is the largest single share of the per-sample path.  This
replays the default with each ``--every`` value on the measured records of bench/bench_forecast.py (the
3-h buoy extract and the semi-sub run, Δt = 1 s assumed; scored from 1200 s at the 2/5/10-s horizons) and
prints, per record, horizon and channel: the normalised error and 95 % coverage of each, and its paired
difference to the first value with the paired SE (``testbench.statistics.paired_difference`` on the two error
series, normalised by the target's RMS; ``*`` beyond 2 SE), and the µs of process CPU per sample of the
per-sample replay.

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=src python bench/default_weights_every.py [--every 1,2,5,10] [--hours 3]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_forecast import H, ROOT, Timed, measured_logs  # noqa: E402

from shipcast.conventions import horizon_label  # noqa: E402
from shipcast.estimation.baselines.combination import DefaultForecaster  # noqa: E402
from shipcast.testbench.replay.log_replay import replay_log  # noqa: E402
from shipcast.testbench.scoring.statistics import paired_difference  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--every", default="1,2,5,10", help="weights_every_s values (s), the first the reference")
    ap.add_argument("--hours", type=float, default=3.0, help="hours of the buoy record (default 3)")
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data" / "measured")
    a = ap.parse_args(argv)
    every = [float(x) for x in a.every.split(",")]
    for name, (log, score_from) in measured_logs(a.data, a.hours).items():
        dt = float(np.median(np.diff(log.t)))
        hs = np.maximum(1, np.rint(H / dt)).astype(int) * dt
        res, cost = {}, {}
        for w in every:
            est = Timed(DefaultForecaster(weights_every_s=w))
            res[w] = replay_log(log, est, horizons_s=hs, score_from_s=score_from, rng=np.random.default_rng(0),
                                curve_max_s=10.0)
            cost[w] = 1e6 * est.cpu_s / max(est.n, 1)
        ref = res[every[0]]
        Z, n = ref.z, ref.z.shape[0]
        lags = np.rint(hs / dt).astype(int)
        targets = np.full((n, lags.size, Z.shape[1]), np.nan)
        for j, lag in enumerate(lags):
            targets[: n - lag, j] = Z[lag:]
        sc = ref.t >= score_from
        rms = np.nanstd(np.where(sc[:, None], Z, np.nan), axis=0)
        print(f"### {name}: scored from {score_from:g} s, {int(sc.sum())} forecasts")
        e0 = (targets - ref.pred)[sc]
        for w in every:
            err = (targets - res[w].pred)[sc]
            cells = []
            for hi, h in enumerate(hs):
                for j, c in enumerate(log.names):
                    v = res[w].scores.to_dict()["prediction"][horizon_label(h)][c]
                    cell = f"{h:.3g}s {c} {v['normalised_error']:.4f} ({v['coverage95']:.3f})"
                    if w != every[0]:
                        pd = paired_difference(err[:, hi, j], e0[:, hi, j], normaliser=rms[j])
                        cell += f" {pd.diff:+.5f} ± {pd.se:.5f}" + (" *" if abs(pd.diff) > 2 * pd.se else "")
                    cells.append(cell)
            print(f"weights_every_s = {w:g} ({cost[w]:.0f} µs/sample per-sample path):")
            for cell in cells:
                print("   ", cell)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
