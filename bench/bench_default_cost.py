"""Cost of the ``default`` forecaster per sample, beside the costs of its own components.

Two records, each replayed through ``update_many`` in blocks (as the testbench's driver feeds it) at the
horizons a replay asks for (the scored 2/5/10 s and the error curve's whole steps up to 20 s):

* the buoy extract ``tests/data/measured/waverider_00-01h.csv`` (heave, north, west at 1.28 Hz, 1 h);
* a simulated sway-roll-yaw log: three narrow-band resonant motions (AR(2), poles at 0.4 / 0.6 / 0.3 rad/s)
  plus white sensor noise at Δt = 0.25 s, 1 h (seeded), the same shape of problem as the DD-963 physics runs.

For each, on both paths (``--path``): the batch path (``update_many`` in blocks, as a replay feeds it) and the
per-sample path (``update`` then ``predict`` after every sample, as a stream feeds it), it prints the default's
µs of process CPU per sample, each component's own cost (the same estimator, parameters and context, run
alone on the same path), and the ratio default / Σ components: the combination's own share is what the
ratio exceeds 1 by (the components asked inside the default also answer its grid's query times, so the
difference overstates it a little; the bench also times the default outside its components' calls directly,
in a second run with each call's two timer reads included: the first run, the total, has no timer inside).  What is counted: everything from ``start`` to the last sample, divided by the record's
samples, so every refit of the AR and long-AR components (and the identified model's one-off fit, its CPU
time reported apart as it varies with the optimiser's path) is amortised over the record.  Each figure is
the best of ``--repeat`` runs (default 3).  Run with OPENBLAS_NUM_THREADS=1 for comparable numbers.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/bench_default_cost.py [--path both] [--repeat 3] [--horizons replay]

``--horizons stream`` asks instead what ``shipcast stream`` asks after every sample (its default 2 s, 5 s, 10 s),
``--horizons both`` runs each record at both sets.

``--save FILE`` writes the default's outputs (estimate, σ, forecasts and their σ on both records, on the paths of
``--path``) to an .npz;
``--compare FILE`` reads one written by another version of the code (e.g. ``PYTHONPATH=`` another checkout) and
prints the largest difference of each, relative to its largest magnitude: an optimisation must leave them at
round-off (1e-9 relative at most).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import scipy.signal as ss

from shipcast.estimation.baselines.combination import DefaultForecaster
from shipcast.estimation.protocol import EstimatorContext
from shipcast.io.logs import read_log
from shipcast.testbench.replay.log_replay import log_context

ROOT = Path(__file__).resolve().parents[1]
H = np.array([2.0, 5.0, 10.0])
#: from when the default's every component forecasts (identified's first fit is at 1800 s, with a margin)
STEADY_S = 2400.0
#: what ``shipcast stream`` asks after every sample: its ``--horizons`` default, 2s,5s,10s (src/shipcast/cli/data/stream.py)
STREAM_H = np.array([2.0, 5.0, 10.0])


def horizon_sets(which: str, dt: float) -> dict[str, np.ndarray]:
    """The horizon sets of ``--horizons``: "replay" (:func:`replay_horizons`), "stream" (:data:`STREAM_H`) or both."""
    sets = {"replay": replay_horizons(dt), "stream": STREAM_H}
    return {k: v for k, v in sets.items() if which in (k, "both")}


def replay_horizons(dt: float, curve_max_s: float = 20.0) -> np.ndarray:
    """The scored horizons and the error curve's whole steps of ``dt`` up to ``curve_max_s`` (s)."""
    step = max(1, int(round(0.5 / dt)))
    grid = step * np.arange(int(np.floor(curve_max_s / (step * dt) + 0.5)) + 1)
    return np.union1d(np.rint(H / dt), grid) * dt


BUOY = ROOT / "tests" / "data" / "measured" / "waverider_00-01h.csv"


def buoy(path: Path = BUOY) -> tuple[np.ndarray, np.ndarray, EstimatorContext]:
    log = read_log(path, columns="t=time_s,heave=heave_m,north=north_m,west=west_m")
    return log.t, log.matrix(), log_context(log)


def simulated_sry(seed: int = 3, dt: float = 0.25, hours: float = 1.0) -> tuple[np.ndarray, np.ndarray, EstimatorContext]:
    rng = np.random.default_rng(seed)
    n = int(hours * 3600 / dt)
    cols = []
    for w, r, scale in ((0.4, 0.995, 0.05), (0.6, 0.99, 0.002), (0.3, 0.995, 0.001)):
        a = [1.0, -2.0 * r * np.cos(w * dt), r * r]
        cols.append(scale * ss.lfilter([1.0], a, rng.standard_normal(n + 4000))[4000:])
    truth = np.column_stack(cols)
    sd = np.array([0.05, 0.0005, 0.0003])
    z = truth + sd * rng.standard_normal(truth.shape)
    ch = ("sway", "roll", "yaw")
    ctx = EstimatorContext(channels=ch, channel_units={"sway": "m", "roll": "rad", "yaw": "rad"},
                           noise_variance=dict(zip(ch, (sd ** 2).tolist())), dt_s=dt, outputs=ch, group="sry",
                           speed_m_s=0.0)
    return dt * np.arange(n), z, ctx


def _timed(est, acc: list) -> None:
    """Wrap ``est``'s update/predict/update_many so that their process CPU adds up in ``acc[0]``; a call made
    from inside another of them (``update_many`` running ``update`` and ``predict`` per sample) is counted once,
    by the outer call."""
    depth = [0]
    for name in ("update", "predict", "update_many"):
        f = getattr(est, name, None)
        if f is None:
            continue

        def g(*a, _f=f, **k):
            if depth[0]:
                return _f(*a, **k)
            depth[0] += 1
            c = time.process_time()
            try:
                return _f(*a, **k)
            finally:
                acc[0] += time.process_time() - c
                depth[0] -= 1
        setattr(est, name, g)


def cost_us(est, t, Z, ctx, h, block: int, path: str = "batch", acc: list | None = None, from_s: float | None = None) -> float:
    """µs of process CPU per sample of ``start`` + the whole record: in blocks through ``update_many`` (``path``
    "batch", where the estimator has one) or ``update`` + ``predict`` per sample ("per-sample").  With ``acc``,
    the default's components are timed apart: ``acc[0]`` gets their CPU in s.  With ``from_s``, only the samples
    from that time on are timed (the ones before run untimed): the steady state, once every component is ready."""
    n0 = 0 if from_s is None else int(np.searchsorted(t, from_s))
    c = time.process_time()
    est.start(ctx, rng=np.random.default_rng(0))
    if acc is not None:
        for comp in getattr(est, "_comps", []):
            _timed(comp, acc)
    many = getattr(est, "update_many", None) if path == "batch" else None
    if n0:
        _run_span(est, many, t, Z, h, 0, n0, block)
        c = time.process_time()
    _run_span(est, many, t, Z, h, n0, t.size, block)
    return 1e6 * (time.process_time() - c) / (t.size - n0)


def _run_span(est, many, t, Z, h, a: int, b: int, block: int) -> None:
    """Samples a … b − 1: ``update_many`` (``many``) in blocks of ``block``, else ``update`` + ``predict`` each."""
    for s0 in range(a, b, block):
        s1 = min(s0 + block, b)
        if many is not None:
            many(t[s0:s1], Z[s0:s1], h)
            continue
        for i in range(s0, s1):
            est.update(float(t[i]), Z[i])
            est.predict(h)


def best_cost(make, t, Z, ctx, h, block: int, path: str, repeat: int) -> tuple[float, float, object, float]:
    """(best µs/sample over ``repeat`` runs, that run's one-off identified fits in µs/sample, the estimator, the
    least µs/sample spent outside the components' own calls: the combination's own share measured directly)."""
    best, own = None, None
    for _ in range(repeat):
        est = make()
        us = cost_us(est, t, Z, ctx, h, block, path)  # uninstrumented: the timer reads below cost ~1 µs per call
        fits = sum(fit_us(c, t.size) for c in getattr(est, "_comps", [est]))
        if best is None or us - fits < best[0] - best[1]:
            best = (us, fits, est)
        if hasattr(est, "_comps"):  # a second run, its components' calls timed
            acc = [0.0]
            us2 = cost_us(make(), t, Z, ctx, h, block, path, acc)
            o = us2 - 1e6 * acc[0] / t.size
            own = o if own is None else min(own, o)
    return best + (own,)


def fit_us(est, n: int) -> float:
    """µs per sample of the one-off model fits an ``identified`` estimator ran (their own CPU time)."""
    return 1e6 * sum(f["fit_cpu_s"] for f in getattr(est, "fits", None) or []) / n if isinstance(
        getattr(est, "fits", None), list) else 0.0


def outputs(t, Z, ctx, block: int, path: str = "batch", h: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The default's outputs over the record at horizons ``h`` (default :func:`replay_horizons`): ``update_many``
    in blocks ("batch") or ``update`` + ``predict`` after every sample ("per-sample")."""
    d = DefaultForecaster()
    d.start(ctx, rng=np.random.default_rng(0))
    h = replay_horizons(float(ctx.dt_s)) if h is None else h
    if path == "batch":
        parts = [d.update_many(t[a:a + block], Z[a:a + block], h) for a in range(0, t.size, block)]
        return {k: np.concatenate([getattr(o, k) for o in parts]) for k in ("mean", "sigma", "pred_mean", "pred_sigma")}
    out = {k: [] for k in ("mean", "sigma", "pred_mean", "pred_sigma")}
    for i in range(t.size):
        e = d.update(float(t[i]), Z[i])
        f = d.predict(h)
        for k, x in zip(out, (e.mean, e.sigma, f.mean, f.sigma)):
            out[k].append(np.array(x, float))
    return {k: np.stack(v) for k, v in out.items()}


def report(name: str, t, Z, ctx, block: int, components: tuple[str, ...] | None, path: str, repeat: int,
           h: np.ndarray, hname: str = "replay", steady_s: float | None = STEADY_S) -> None:
    make = (lambda: DefaultForecaster()) if components is None else (lambda: DefaultForecaster(components=components))
    total, fits, d, own = best_cost(make, t, Z, ctx, h, block, path, repeat)
    print(f"{name}: {t.size} samples, {Z.shape[1]} channels, {h.size} horizons ({hname}), {path} path"
          + (f" in blocks of {block}" if path == "batch" else "") + f", best of {repeat}")
    print(f"  default {d._comp_names}: {total:.1f} µs/sample, of which the identified model's one-off fits "
          f"{fits:.1f} (streaming {total - fits:.1f})")
    # each component alone: the same estimator the default made (its parameters and start context)
    comp_sum = comp_fits = 0.0
    q = np.unique(np.concatenate([d._gsteps * float(ctx.dt_s), h]))
    for cname in d._comp_names:
        us, f_us, _, _ = best_cost(lambda: d._make(cname, float(ctx.dt_s)), t, Z, ctx, q, block, path, repeat)
        comp_sum += us
        comp_fits += f_us
        print(f"  component {cname}: {us:.1f} µs/sample (one-off fits {f_us:.1f})")
    stream, comp_stream = total - fits, comp_sum - comp_fits
    print(f"  Σ components {comp_sum:.1f} µs/sample; default / Σ = {total / comp_sum:.2f}")
    print(f"  without the one-off fits: default {stream:.1f}, Σ components {comp_stream:.1f} µs/sample, ratio "
          f"{stream / comp_stream:.2f}; the combination's own share ≈ {stream - comp_stream:.1f} µs/sample")
    print(f"  the combination's own share measured directly (outside its components' calls, timer reads "
          f"included): {own:.1f} µs/sample")
    if steady_s is not None and t[-1] > steady_s:  # once every component forecasts (identified: after its first fit)
        us = min(cost_us(make(), t, Z, ctx, h, block, path, from_s=steady_s) for _ in range(repeat))
        print(f"  steady state, the samples from t = {steady_s:g} s on (every component ready; its refits "
              f"included): default {us:.1f} µs/sample")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--block", type=int, default=1000, help="samples per update_many call (default 1000)")
    ap.add_argument("--record", choices=("buoy", "sry", "both"), default="both")
    ap.add_argument("--components", default=None, help="comma-separated components (default: the default's own)")
    ap.add_argument("--save", type=Path, default=None, help="write the default's outputs to this .npz and stop")
    ap.add_argument("--compare", type=Path, default=None, help="compare the default's outputs with this .npz and stop")
    ap.add_argument("--hours", type=float, default=1.0, help="the simulated log's length (default 1 h)")
    ap.add_argument("--path", choices=("batch", "per-sample", "both"), default="both")
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure, the best kept (default 3)")
    ap.add_argument("--horizons", choices=("replay", "stream", "both"), default="replay",
                    help="the horizons asked: a replay's (default), the stream's 2/5/10 s, or both")
    ap.add_argument("--buoy", type=Path, default=BUOY,
                    help="the buoy record (default the 1-h extract; ../shared/data/measured/waverider_00-06h.csv "
                         "gives the long-run steady state, where the identified model refits every 30 min)")
    ap.add_argument("--steady-s", type=float, default=STEADY_S,
                    help=f"the steady state's samples start here, s (default {STEADY_S:g})")
    a = ap.parse_args(argv)
    comps = None if a.components is None else tuple(a.components.split(","))
    records = {"buoy": lambda: buoy(a.buoy), "sry": lambda: simulated_sry(hours=a.hours)}
    if a.save is not None or a.compare is not None:
        paths = ("batch", "per-sample") if a.path == "both" else (a.path,)
        out = {}
        for r, f in records.items():
            t, Z, ctx = f()
            for hn, h in horizon_sets(a.horizons, float(ctx.dt_s)).items():
                tag = "" if hn == "replay" else f"{hn}_"  # the replay's keys as before this option
                for p in paths:
                    out |= {f"{r}_{p}_{tag}{k}": v for k, v in outputs(t, Z, ctx, a.block, p, h).items()}
        if a.save is not None:
            np.savez(a.save, **out)
            return 0
        ref = np.load(a.compare)
        for k, v in out.items():
            if k not in ref:
                print(f"{k}: not in {a.compare}")
                continue
            x = ref[k]
            if not np.array_equal(np.isnan(x), np.isnan(v)):
                print(f"{k}: the NaN patterns differ")
                continue
            ok = np.isfinite(x)
            scale = float(np.max(np.abs(x[ok]))) if ok.any() else 0.0
            scale = scale if scale > 0 else 1.0  # all zero: the difference itself
            print(f"{k} {x.shape}: max |Δ| / max |x| = {np.max(np.abs(v[ok] - x[ok])) / scale:.3g}")
        return 0
    paths = ("batch", "per-sample") if a.path == "both" else (a.path,)
    names = {"buoy": f"buoy ({a.buoy.stem})", "sry": f"simulated sway-roll-yaw (Δt 0.25 s, {a.hours:g} h)"}
    for path in paths:
        for r in ("buoy", "sry"):
            if a.record not in (r, "both"):
                continue
            t, Z, ctx = records[r]()
            for hn, h in horizon_sets(a.horizons, float(ctx.dt_s)).items():
                report(names[r], t, Z, ctx, a.block, comps, path, a.repeat, h, hn, a.steady_s)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
