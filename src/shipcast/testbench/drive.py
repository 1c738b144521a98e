"""Drive any estimator (:mod:`shipcast.estimation.protocol`) over a record and collect what the scores need.

One pass over the samples, in blocks: each block is filtered by the estimator's ``update_many`` where it
has one (else ``update`` + ``predict`` per sample), and what the scores need is kept as it goes, so memory
does not grow with the number of horizons:

* the estimate and σ of every output, per sample (N, k);
* the prediction (and σ) at each *scored* horizon, aligned to the issue time (N, k) per horizon;
* for the error curve, the sum of squared prediction errors and their count per (horizon, output),
  against the truth ``lag`` samples later, over the scored issue times;
* for a deck point, the landing-window flag issued at each sample at each σ margin, from the predicted deck
  displacement at lags 0 … W−1 (formed block by block: the (N, W) predictions are never held);
* the forecast issued at one sample (the prediction fan), with its own horizons;
* the estimator's named extras per sample (``nis``, ``sea.wm`` …).

Every output is checked: shape, and NaN after ``ready_after_s`` in an output the estimator says it
estimates — an :class:`~shipcast.estimation.protocol.EstimatorError` naming the estimator and the sample
time.  An exception inside the estimator becomes the same error.  A ``KeyboardInterrupt`` leaves the
arrays filled up to the last complete block (``Drive.done``, ``Drive.interrupted``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..estimation.protocol import BatchOutput, Estimate, EstimatorError, EstimatorInfo, Forecast

__all__ = ["Drive", "drive_estimator"]


@dataclass
class Drive:
    """What :func:`drive_estimator` kept (see the module doc).  ``done``: samples processed."""

    outputs: tuple[str, ...]
    est: np.ndarray                     # (N, k)
    sig: np.ndarray                     # (N, k), NaN where no σ
    scored_lags: np.ndarray             # (S,) int
    pred: np.ndarray                    # (S, N, k) prediction issued at i for i + lag (indexed by issue time)
    pred_sig: np.ndarray                # (S, N, k)
    curve_lags: np.ndarray              # (T,) int
    curve_sse: np.ndarray               # (T, k)
    curve_n: np.ndarray                 # (T, k)
    deck_flags: dict[float, np.ndarray]  # margin k -> (N,) bool: |ẑ| + k σ < threshold over lags 0 … W−1
    deck_has_sigma: bool
    fan: Forecast | None
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    cov: np.ndarray | None = None        # (N, k, k) where the estimator gives a covariance
    done: int = 0
    cost_s: float = 0.0
    ready_index: int = 0
    interrupted: bool = False


def _err(name, t, what):
    return EstimatorError(f"estimator {name!r}: {what} at t = {t:.6g} s")


def drive_estimator(est, info: EstimatorInfo, *, t: np.ndarray, Z: np.ndarray, truth: np.ndarray,
                    valid: np.ndarray, outputs: tuple[str, ...], scored_lags: np.ndarray, curve_lags: np.ndarray,
                    dt: float, deck_lags: int = 0, deck_output: str | None = None, deck_rows=None,
                    deck_threshold: float = 0.0, deck_margins: tuple[float, ...] = (0.0,),
                    fan_index: int | None = None, fan_tau: np.ndarray | None = None, chunk: int = 4096,
                    progress: Callable[[str, int, int], None] | None = None, per_sample: bool = False) -> Drive:
    """Run ``est`` over the record; see the module doc.

    ``t`` (N,) s, ``Z`` (N, p) measurements, ``truth`` (N, k) true outputs (for the error curve), ``valid``
    (N,) the scored issue times, ``outputs`` (k,) names, ``scored_lags``/``curve_lags`` horizons in samples
    of ``dt``; ``deck_lags`` W > 0 flags the landing window of ``deck_output`` over lags 0 … W−1 against
    ``deck_threshold`` (m) at each of ``deck_margins`` (σ; only margin 0 where the forecast has no σ); ``deck_rows``:
    {deck output: (k,) row} to derive a deck output the estimator leaves NaN from its rigid-body estimates;
    ``fan_index``/``fan_tau``: the sample after which the fan is issued and its horizons (s);
    ``per_sample`` forces the per-sample path even where ``update_many`` exists.
    """
    name = info.name
    N, k = truth.shape
    scored_lags = np.asarray(scored_lags, int)
    curve_lags = np.asarray(curve_lags, int)
    all_lags = np.union1d(np.union1d(scored_lags, curve_lags), np.arange(deck_lags))
    horizons = all_lags * dt
    H = all_lags.size
    pos_scored = np.searchsorted(all_lags, scored_lags)
    pos_curve = np.searchsorted(all_lags, curve_lags)
    pos_deck = np.searchsorted(all_lags, np.arange(deck_lags))
    est_mask = np.array([o in info.estimates for o in outputs])
    deck_rows = deck_rows or {}
    j_deck = outputs.index(deck_output) if deck_output in outputs else None
    # deck outputs the estimator leaves NaN: derived from its rigid-body estimates (rows over the DOF columns)
    derived = [(outputs.index(o), row) for o, row in deck_rows.items() if o in outputs and not est_mask[outputs.index(o)]]
    dof_cols = np.array([not o.startswith("deck.") for o in outputs])
    s0 = int(np.argmax(valid)) if valid.any() else N
    if not valid[s0:].all():
        raise ValueError("drive_estimator: the scored samples must be a suffix of the record (t ≥ skip)")
    truth_finite = bool(np.isfinite(truth).all())
    ready = info.ready_after_s
    ready_index = int(np.searchsorted(t, ready, side="left"))

    d = Drive(outputs=outputs, est=np.full((N, k), np.nan), sig=np.full((N, k), np.nan), scored_lags=scored_lags,
              pred=np.full((scored_lags.size, N, k), np.nan), pred_sig=np.full((scored_lags.size, N, k), np.nan),
              curve_lags=curve_lags, curve_sse=np.zeros((curve_lags.size, k)), curve_n=np.zeros((curve_lags.size, k)),
              deck_flags={k: np.zeros(N, bool) for k in deck_margins} if deck_lags else {}, deck_has_sigma=True,
              fan=None, ready_index=ready_index)
    batch = getattr(est, "update_many", None) if not per_sample else None
    extras_acc: dict[str, np.ndarray] = {}

    def check_block(i0, mean, sig, pm, ps):
        if mean.shape != (len(mean), k):
            raise _err(name, t[i0], f"estimate of shape {mean.shape[1:]}, expected ({k},) for outputs {outputs}")
        if pm.shape[1:] != (H, k):
            raise _err(name, t[i0], f"forecast of shape {pm.shape[1:]}, expected ({H}, {k})")
        if sig is not None and sig.shape != mean.shape:
            raise _err(name, t[i0], f"sigma of shape {sig.shape[1:]}, expected ({k},)")
        lo = max(0, ready_index - i0)
        if lo < len(mean):
            bad = ~np.isfinite(mean[lo:, est_mask]).all(axis=1) | ~np.isfinite(pm[lo:][:, :, est_mask]).all(axis=(1, 2))
            if bad.any():
                i = i0 + lo + int(np.argmax(bad))
                raise _err(name, t[i], f"non-finite estimate or forecast after it declared itself ready "
                                       f"(ready_after_s = {ready:g} s)")

    def store(i0, mean, sig, pm, ps, extras):
        n = len(mean)
        sl = slice(i0, i0 + n)
        if derived:
            mean, pm = mean.copy(), pm.copy()
            for j, row in derived:
                mean[:, j] = mean[:, dof_cols] @ row[dof_cols]
                pm[:, :, j] = pm[:, :, dof_cols] @ row[dof_cols]
        d.est[sl] = mean
        if sig is not None:
            d.sig[sl] = sig
        d.pred[:, sl] = np.moveaxis(pm[:, pos_scored], 1, 0)
        if ps is not None:
            d.pred_sig[:, sl] = np.moveaxis(np.broadcast_to(ps, pm.shape)[:, pos_scored], 1, 0)
        if deck_lags:
            z = np.abs(pm[:, pos_deck, j_deck])  # (n, W)
            s_ = None if ps is None else np.broadcast_to(ps, pm.shape)[:, pos_deck, j_deck]
            if s_ is None or not np.isfinite(s_).all():
                d.deck_has_sigma = False
            for margin, flags in d.deck_flags.items():
                if margin == 0.0:
                    flags[sl] = np.all(z < deck_threshold, axis=1)
                elif d.deck_has_sigma:
                    flags[sl] = np.all(z + margin * s_ < deck_threshold, axis=1)
        # error curve: issue times i of this block that are scored and whose target i + lag exists; the scored
        # issue times are a suffix (t ≥ skip), so each lag's pairs are two contiguous slices (no gathers)
        a0 = max(i0, s0)
        finite = np.isfinite(pm).all() and truth_finite
        for c, (lag, p) in enumerate(zip(curve_lags, pos_curve)):
            b0 = min(i0 + n, N - lag)
            if b0 <= a0:
                continue
            e = pm[a0 - i0: b0 - i0, p] - truth[a0 + lag: b0 + lag]
            if finite:
                d.curve_sse[c] += np.einsum("ik,ik->k", e, e)
                d.curve_n[c] += b0 - a0
            else:
                fin = np.isfinite(e)
                e = np.where(fin, e, 0.0)
                d.curve_sse[c] += np.einsum("ik,ik->k", e, e)
                d.curve_n[c] += fin.sum(axis=0)
        for key, val in extras.items():
            arr = extras_acc.get(key)
            if arr is None:
                arr = extras_acc[key] = np.full(N, np.nan)
            arr[sl] = val

    done = 0
    cuts = set(range(0, N, max(1, chunk))) | {N}
    if fan_index is not None and fan_index + 1 < N:
        cuts.add(fan_index + 1)  # end a block right after the fan's issue sample
    bounds = sorted(cuts)
    try:
        for i0, i1 in zip(bounds[:-1], bounds[1:]):
            t0 = time.perf_counter()
            cur = i0  # the sample being processed, for messages
            try:
                if batch is not None:
                    out: BatchOutput = batch(t[i0:i1], Z[i0:i1], horizons)
                    mean, sig, pm, ps = (np.asarray(out.mean, float), None if out.sigma is None else np.asarray(out.sigma, float),
                                         np.asarray(out.pred_mean, float),
                                         None if out.pred_sigma is None else np.asarray(out.pred_sigma, float))
                    extras = {kk: np.asarray(vv, float) for kk, vv in (out.extras or {}).items()}
                    bcov = getattr(out, "cov", None)
                    if bcov is not None:  # the estimator's covariance, as the per-sample path keeps it
                        if d.cov is None:
                            d.cov = np.full((N, k, k), np.nan)
                        d.cov[i0:i1] = bcov
                else:
                    n = i1 - i0
                    mean = np.full((n, k), np.nan)
                    sig = None
                    pm = np.full((n, H, k), np.nan)
                    ps = None
                    extras = {}
                    for j in range(n):
                        i = cur = i0 + j
                        e: Estimate = est.update(float(t[i]), Z[i])
                        f: Forecast = est.predict(horizons)
                        em = np.asarray(e.mean, float)
                        fm = np.asarray(f.mean, float)
                        if em.shape != (k,):
                            raise _err(name, t[i], f"estimate of shape {em.shape}, expected ({k},) for outputs {outputs}")
                        if fm.shape != (H, k):
                            raise _err(name, t[i], f"forecast of shape {fm.shape}, expected ({H}, {k})")
                        mean[j], pm[j] = em, fm
                        if e.cov is not None:
                            if d.cov is None:
                                d.cov = np.full((N, k, k), np.nan)
                            d.cov[i] = e.cov
                        es = e.sigma if e.sigma is not None else (np.sqrt(np.diag(e.cov)) if e.cov is not None else None)
                        if es is not None:
                            if sig is None:
                                sig = np.full((n, k), np.nan)
                            sig[j] = es
                        if f.sigma is not None:
                            if ps is None:
                                ps = np.full((n, H, k), np.nan)
                            ps[j] = f.sigma
                        for kk, vv in (e.extras or {}).items():
                            if kk not in extras:
                                extras[kk] = np.full(n, np.nan)
                            extras[kk][j] = vv
            except (EstimatorError, KeyboardInterrupt):
                raise
            except Exception as exc:  # noqa: BLE001 - an estimator's failure is reported as the estimator's
                raise _err(name, t[cur], f"raised {type(exc).__name__}: {exc}") from exc
            d.cost_s += time.perf_counter() - t0
            check_block(i0, mean, sig, pm, ps)
            store(i0, mean, sig, pm, ps, extras)
            done = i1
            if fan_index is not None and i1 == fan_index + 1:
                t0 = time.perf_counter()
                try:
                    fan = est.predict(np.asarray(fan_tau, float))
                    fm = np.array(fan.mean, float)
                    for j, row in derived:
                        fm[:, j] = fm[:, dof_cols] @ row[dof_cols]
                    d.fan = Forecast(mean=fm, sigma=fan.sigma)
                except Exception as exc:  # noqa: BLE001
                    raise _err(name, t[fan_index], f"raised {type(exc).__name__} in predict: {exc}") from exc
                d.cost_s += time.perf_counter() - t0
            if progress is not None:
                progress("filter", done, N)
    except KeyboardInterrupt:
        d.interrupted = True
    finally:
        d.done = done
        d.extras = extras_acc
    return d
