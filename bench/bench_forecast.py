"""How far ahead can the motion be predicted: every built-in forecaster on measured records and shipped scenarios.

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python bench/bench_forecast.py [--hours 6] [--out bench/bench_forecast.md]
        [--scenarios dd963_sry_ss5_physics,dd963_sry_ss5_model] [--estimators default,identified,long-ar,ar,persistence,zero] [--adaptive]

Measured records (``--data``, default ../shared/data/measured), replayed sample by sample through
:func:`shipcast.testbench.replay.replay_log` (the per-sample path, scored against the log's own future):

* the Datawell Waverider buoy: heave, north, west at 1.28 Hz (0.78125 s) with a missing sample at each
  half-hourly file join, the first ``--hours`` of the 6 h; scored from 1200 s (the AR's window and as long
  again for the combination to learn);
* the semi-submersible basin run: heave and the wave probe, **one row per sample taken as Δt = 1 s** (the
  record does not state its step; the horizons are then in samples); scored from 1200 samples.

Per estimator, channel and horizon (2, 5, 10 s): the normalised error (RMS error / RMS of the target about
its mean), its paired difference to ``default`` with the paired SE (``testbench.statistics.paired_difference``
on the two error series, normalised by the same RMS), the 95 % coverage of the estimator's own band (σ alone:
the records carry no sensor-noise figure), and the estimator's cost in µs of process CPU time per sample of
``update`` + ``predict`` (the replay's horizons: the scored ones and its error-curve grid), refits included.

Shipped scenarios (``--scenarios``), through the existing command line ``shipcast compare NAME --estimators
… --json``: its normalised errors with the 95 % coverage of each estimator's band against the truth (where
it gives a σ), its paired differences X − default with their SE and its µs per sample (the testbench's
batch path; the estimators listed plus ``report-kf`` and, with ``--adaptive``, ``adaptive-kf``).

Writes the markdown tables to ``--out`` and prints them.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shipcast.estimation.registry import load
from shipcast.io.logs import MotionLog, read_log
from shipcast.conventions import horizon_label
from shipcast.testbench.replay.log_replay import log_context, replay_log
from shipcast.testbench.scoring.statistics import StatisticsError, paired_difference

ROOT = Path(__file__).resolve().parents[1]
H = np.array([2.0, 5.0, 10.0])


class Timed:
    """An estimator proxy that adds up the process CPU time of ``update`` and ``predict``."""

    def __init__(self, est):
        self.est, self.cpu_s, self.n = est, 0.0, 0

    def start(self, ctx, *, rng):
        return self.est.start(ctx, rng=rng)

    def update(self, t_s, z):
        c = time.process_time()
        out = self.est.update(t_s, z)
        self.cpu_s += time.process_time() - c
        self.n += 1
        return out

    def predict(self, horizons_s):
        c = time.process_time()
        out = self.est.predict(horizons_s)
        self.cpu_s += time.process_time() - c
        return out


def measured_logs(data: Path, hours: float) -> dict[str, tuple[MotionLog, float]]:
    """{record name: (log, score_from_s)}."""
    buoy = read_log(data / "waverider_00-06h.csv", columns="t=time_s,heave=heave_m,north=north_m,west=west_m")
    n = int(np.searchsorted(buoy.t, hours * 3600.0))
    buoy = MotionLog(t=buoy.t[:n], channels={k: v[:n] for k, v in buoy.channels.items()}, units=buoy.units,
                     meta=buoy.meta)
    semi = read_log(data / "semisub_run1.csv", columns="t=sample,heave=heave,wave=wave_probe")  # Δt = 1 s assumed
    return {f"buoy ({hours:g} h, 0.78125 s)": (buoy, 1200.0), "semi-sub (Δt = 1 s assumed)": (semi, 1200.0)}


def batch_cost(est, log: MotionLog, grid: np.ndarray, block: int = 1000) -> float:
    """µs of process CPU per sample of ``update_many`` over ``log`` in blocks, at the replay's horizons."""
    est.start(log_context(log), rng=np.random.default_rng(0))
    many = getattr(est, "update_many", None)
    if many is None:
        return float("nan")
    h = np.concatenate([H, grid])
    Z = log.matrix()
    c = time.process_time()
    for a in range(0, log.t.size, block):
        many(log.t[a:a + block], Z[a:a + block], h)
    return 1e6 * (time.process_time() - c) / log.t.size


def replay_table(name: str, log: MotionLog, score_from: float, estimators: list[str]) -> list[str]:
    res, cost, batch = {}, {}, {}
    dt = float(np.median(np.diff(log.t)))
    lags = np.maximum(1, np.rint(H / dt)).astype(int)  # the replay scores whole steps of the log's clock
    hs = lags * dt
    for e in estimators:
        est = Timed(load(e))
        res[e] = replay_log(log, est, horizons_s=hs, score_from_s=score_from, rng=np.random.default_rng(0),
                            curve_max_s=10.0)
        cost[e] = 1e6 * est.cpu_s / max(est.n, 1)
        batch[e] = batch_cost(load(e), log, res[e].curve_tau)
        print(f"  {name}: {e} done ({cost[e]:.0f} µs/sample, batch {batch[e]:.0f})", file=sys.stderr, flush=True)
    ref = res[estimators[0]]
    Z = ref.z
    n = Z.shape[0]
    targets = np.full((n, lags.size, Z.shape[1]), np.nan)  # the log lag slots later, NaN in empty slots
    for j, lag in enumerate(lags):
        targets[: n - lag, j] = Z[lag:]
    sc = ref.t >= score_from
    rms = np.nanstd(np.where(sc[:, None], Z, np.nan), axis=0)
    chans = log.names
    head = ["estimator"] + [f"{h:.3g}s {c}" for h in hs for c in chans] + ["µs/sample", "batch µs/sample"]
    lines = [f"### {name}", "", f"Scored from t = {score_from:g} s, {int(sc.sum())} forecasts. "
             "Normalised error (95 % coverage); µs of CPU per sample, per-sample path (`update` + `predict`) and "
             "batch path (`update_many`, blocks of 1000); below: X − default ± paired SE (`*`: beyond 2 SE).", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in estimators:
        cells = []
        for h in hs:
            for c in chans:
                v = res[e].scores.to_dict()["prediction"][horizon_label(h)][c]
                cov = "" if v["coverage95"] is None else f" ({v['coverage95']:.3f})"
                cells.append(f"{v['normalised_error']:.3f}{cov}")
        lines.append(f"| {e} | " + " | ".join(cells) + f" | {cost[e]:.0f} | " + ("-" if not np.isfinite(batch[e]) else f"{batch[e]:.0f}") + " |")
    lines += ["", "| X − default | " + " | ".join(head[1:-2]) + " |", "|" + "---|" * (len(head) - 2)]
    ref = (targets - res["default"].pred)[sc] if "default" in res else None
    for e in estimators:
        if e == "default" or ref is None:
            continue
        err = (targets - res[e].pred)[sc]
        cells = []
        for hi in range(H.size):
            for j in range(len(chans)):
                try:
                    pd = paired_difference(err[:, hi, j], ref[:, hi, j], normaliser=rms[j])
                    star = " *" if abs(pd.diff) > 2 * pd.se else ""
                    cells.append(f"{pd.diff:+.3f} ± {pd.se:.3f}{star}")
                except StatisticsError:
                    cells.append("-")
        lines.append(f"| {e} | " + " | ".join(cells) + " |")
    return lines + [""]


def _cell(entry: dict) -> str:
    """One (horizon, channel) of compare's JSON as the log tables print it: ``0.650 (0.953)``."""
    cov = entry.get("coverage95")
    return f"{entry['normalised_error']:.3f}" + ("" if cov is None else f" ({cov['value']:.3f})")


def compare_table(scenario: str, estimators: list[str], duration: str | None) -> list[str]:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "shipcast", "compare", scenario, "--estimators", ",".join(estimators), "--json",
               "--no-figures", "--out", tmp]
        if duration:
            cmd += ["--duration", duration]
        out = subprocess.run(cmd, capture_output=True, text=True, check=True, env=os.environ | {"PYTHONPATH": str(ROOT / "src")})
    d = json.loads(out.stdout)["scenarios"][scenario]
    ests = d["estimators"]
    chans = list(ests[estimators[0]]["prediction"]["2s"])
    head = ["estimator"] + [f"{h:g}s {c}" for h in H for c in chans] + ["µs/sample"]
    lines = [f"### `shipcast compare {scenario}`", "", "Normalised error (95 % coverage of the truth); below: "
             "X − default ± paired SE (`*`: beyond 2 SE).", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in estimators:
        p = ests[e]["prediction"]
        cells = [_cell(p[f"{h:g}s"][c]) for h in H for c in chans]
        lines.append(f"| {e} | " + " | ".join(cells) + f" | {ests[e]['cost_us_per_sample']:.1f} |")
    lines += ["", "| X − default | " + " | ".join(head[1:-1]) + " |", "|" + "---|" * (len(head) - 1)]
    paired = d.get("paired", {}).get("default", {})
    for e in estimators[1:]:
        p = paired.get(e, {}).get("prediction", {})
        cells = []
        for h in H:
            for c in chans:
                v = p.get(f"{h:g}s", {}).get(c)
                # compare's JSON holds default − X under paired/default/X
                cells.append("-" if v is None else f"{-v['diff']:+.3f} ± {v['se']:.3f}" + (" *" if abs(v["diff"]) > 2 * v["se"] else ""))
        lines.append(f"| {e} | " + " | ".join(cells) + " |")
    return lines + [""]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    shared = next((d for d in (ROOT.parent / "shared", ROOT.parents[1] / "shared") if d.is_dir()), ROOT.parent / "shared")
    ap.add_argument("--data", default=str(shared / "data" / "measured"),
                    help="folder of the measured records (default ../shared/data/measured)")
    ap.add_argument("--hours", type=float, default=6.0, help="hours of the buoy record (default 6)")
    ap.add_argument("--estimators", default="default,identified,long-ar,ar,persistence,zero")
    ap.add_argument("--scenarios", default="dd963_sry_ss5_physics,dd963_sry_ss5_model")
    ap.add_argument("--adaptive", action="store_true", help="add adaptive-kf to the scenario comparisons")
    ap.add_argument("--duration", default=None, help="override the scenarios' truth duration, e.g. 1800s")
    ap.add_argument("--out", default=str(ROOT / "bench" / "bench_forecast.md"))
    args = ap.parse_args(argv)
    ests = [e.strip() for e in args.estimators.split(",") if e.strip()]
    if ests[0] != "default":
        ests = ["default"] + [e for e in ests if e != "default"]
    lines = ["# Forecasts of every built-in: measured records and shipped scenarios", "",
             "Made by `bench/bench_forecast.py` (OPENBLAS_NUM_THREADS=1).", ""]
    data = Path(args.data)
    if data.is_dir():
        for name, (log, s0) in measured_logs(data, args.hours).items():
            lines += replay_table(name, log, s0, ests)
    else:
        print(f"bench_forecast: --data {data}: no such folder; the measured records are skipped", file=sys.stderr)
    for scn in [s for s in args.scenarios.split(",") if s]:
        scn_ests = ests[:1] + ["report-kf"] + (["adaptive-kf"] if args.adaptive else []) + ests[1:]
        lines += compare_table(scn, scn_ests, args.duration)
        print(f"  {scn} done", file=sys.stderr, flush=True)
    text = "\n".join(lines)
    Path(args.out).write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
