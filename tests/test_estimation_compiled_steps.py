"""The compiled per-sample steps against the numpy per-sample paths they replace: the ``default`` forecaster's
(:mod:`shipcast.estimation.baselines.combination_step` against ``DefaultForecaster._segment``, ``_estimate``
and ``_combine`` at one sample: the batch path's code)
and the AR baselines' (:mod:`shipcast.estimation.baselines.ar_step` against ``ARPredictor.update``/``predict``).

Both run the same recursions in the same order but for the 4×4 solves (Cholesky against LU) and the order of a
few short sums, so they agree to round-off: N ε relative to each output's largest magnitude over N samples (the
worst-case growth of an EW sum's round-off), as the per-sample and batch paths do
(tests/test_estimation_default_paths.py).  The records have what the step must hand back to numpy or handle
itself: components becoming ready (the moments restart), dropouts of one channel and of all, gaps in the time
stamps, horizons off the sample grid, beyond the weights' grid and 0.
"""

import numpy as np
import pytest

from shipcast.estimation.baselines.combination import DefaultForecaster
from shipcast.estimation.baselines.estimators import compiled
from test_estimation_default_paths import COMPONENTS, _buoy, _run, _simulated


def _per_sample(t, Z, ctx, h, jit):
    """The per-sample outputs with or without the compiled step, and how many samples went through it."""
    mod = compiled("combination_step")
    assert mod is not None, "numba is a dependency: the compiled step must load"
    kernel, calls = mod.step, [0]

    def counted(*a):
        calls[0] += 1
        return kernel(*a)
    mod.step = counted
    try:
        return _run(t, Z, ctx, h, "per-sample", jit=jit), calls[0]
    finally:
        mod.step = kernel


@pytest.mark.parametrize("record", ["buoy", "simulated"])
def test_the_compiled_step_gives_the_numpy_steps_numbers(record):
    t, Z, ctx = _buoy(n=2600) if record == "buoy" else _simulated()
    dt = float(ctx.dt_s)
    h = np.unique(np.concatenate([[0.0, 0.37 * dt, 2.0, 3.3, 5.0, 10.0, 40.0], dt * np.arange(1, 4)]))
    ref, calls_ref = _per_sample(t, Z, ctx, h, jit=False)
    got, calls = _per_sample(t, Z, ctx, h, jit=True)
    assert calls_ref == 0
    gaps = int(np.sum(np.round(np.diff(t) / dt) > 1))
    assert calls >= t.size - gaps - 1  # every regular sample went through the compiled step
    for name, r, g in zip(("estimate", "sigma", "forecast", "forecast sigma"), ref, got):
        assert np.array_equal(np.isnan(r), np.isnan(g)), name
        ok = np.isfinite(r)
        assert ok[t.size // 2:].all(), name
        tol = t.size * 2.2e-16 * np.max(np.abs(r[ok]))
        assert np.max(np.abs(g[ok] - r[ok])) <= tol, name


def test_the_compiled_weights_shrink_toward_the_model_as_the_numpy_ones():
    """A model component (prior weight a₀ = 1 on it) takes the pooled shrink toward the model: the compiled
    solve against ``DefaultForecaster._solve`` on random moments, with a channel whose moments are empty (its
    ratios NaN, left out of the pool) and one with a near-singular Gram matrix."""
    from shipcast.estimation.baselines.combination_step import _solve_weights

    _, _, ctx = _simulated()
    est = DefaultForecaster(components=COMPONENTS)
    est.start(ctx, rng=np.random.default_rng(0))
    rng = np.random.default_rng(7)
    Gn, m, C = est._a.shape
    for a0 in (np.zeros(C), np.eye(C)[0]):
        est._a0, est._has_a0 = a0, bool(a0.any())
        A = np.zeros((Gn, m, C + 2, C + 2))
        for g in range(Gn):
            for j in range(m):
                n = 50 + rng.integers(0, 400)
                d = rng.standard_normal((n, C)) @ rng.standard_normal((C, C))
                if j == 1:
                    d[:, 2] = d[:, 1] * (1 + 1e-7)  # two components nearly equal
                y = d @ rng.uniform(-0.2, 1.0, C) + 0.5 * rng.standard_normal(n)
                u = np.column_stack([d, y, np.ones(n)])
                A[g, j] = u.T @ u
        A[:, 2] = 0.0  # a channel with no pair yet
        v = rng.uniform(0.5, 2.0, m)
        G, b, Y, cw = A[..., :C, :C], A[..., :C, C], A[..., C, C], A[..., C + 1, C + 1]
        ref = est._solve(G, b, Y, cw, v)
        got = np.zeros((Gn, m, C))
        _solve_weights(A, got, v, est._R, a0, est._g1v, est._ridge, est._has_a0)
        assert np.array_equal(np.isnan(ref), np.isnan(got))
        ok = np.isfinite(ref)
        assert ok[:, :2].all()
        # each solve loses ~cond(G + εI) ε of the weights' size (LU or Cholesky alike): the near-singular channel
        # ~10⁻⁷ here, the others ~10⁻¹⁴
        eps = 1e-9 * est._n0 * v + 1e-200
        for g in range(Gn):
            for j in range(2):
                cond = np.linalg.cond(G[g, j] + eps[j] * np.eye(C))
                err = np.max(np.abs(got[g, j] - ref[g, j]))
                assert err <= 10 * cond * 2.2e-16 * max(np.max(np.abs(ref[g, j])), 1.0), (g, j, err, cond)


def test_a_component_of_another_shape_takes_the_numpy_path(monkeypatch):
    """The compiled step reads its inputs unchecked: components' forecasts of another shape (here one query time
    more than asked, which the numpy path's indexing ignores) never reach it."""
    t, Z, ctx = _simulated()
    t, Z = t[:600], Z[:600]
    h = np.array([2.0, 5.0])
    ref, _ = _per_sample(t, Z, ctx, h, jit=False)
    calls = [0]
    mod = compiled("combination_step")
    kernel = mod.step

    def counted(*a):
        calls[0] += 1
        return kernel(*a)
    monkeypatch.setattr(mod, "step", counted)
    est = DefaultForecaster(components=COMPONENTS)
    est.start(ctx, rng=np.random.default_rng(0))
    for c in est._comps:
        orig = c.predict

        def longer(q, _orig=orig):
            f = _orig(q)
            return type(f)(mean=np.vstack([f.mean, f.mean[-1:]]), sigma=None)
        monkeypatch.setattr(c, "predict", longer)
    for i in range(t.size):
        est.update(float(t[i]), Z[i])
        f = est.predict(h)
        assert np.array_equal(np.isnan(f.mean), np.isnan(ref[2][i]))
        np.testing.assert_array_equal(np.nan_to_num(f.mean), np.nan_to_num(ref[2][i]))
    assert calls[0] == 0


@pytest.mark.parametrize("name", ["ar", "long-ar"])
def test_the_compiled_ar_step_gives_the_numpy_steps_numbers(name, monkeypatch):
    """``ar`` and ``long-ar`` per sample (:mod:`shipcast.estimation.baselines.ar_step`) against their numpy
    per-sample path, through refits, dropouts, gaps and forecasts at 0, on and off the sample grid."""
    from shipcast.estimation.baselines import estimators
    from shipcast.estimation.registry import load

    t, Z, ctx = _simulated()
    h = np.array([0.0, 0.25, 0.3, 2.0, 5.0, 10.0, 40.0])
    params = {"first_fit_s": 300.0}  # as the default forecaster starts them: a fit within the record

    def run():
        est = load(name, params)
        est.start(ctx, rng=np.random.default_rng(0))
        out = []
        for i in range(t.size):
            e = est.update(float(t[i]), Z[i])
            f = est.predict(h)
            out.append(np.concatenate([e.mean, e.sigma, f.mean.ravel(), f.sigma.ravel()]))
        return np.array(out)

    mod = compiled("ar_step")
    assert mod is not None
    calls = {"update": 0, "forecast": 0}
    for fn in calls:
        def counted(*a, _f=getattr(mod, fn), _n=fn):
            calls[_n] += 1
            return _f(*a)
        monkeypatch.setattr(mod, fn, counted)
    got = run()
    assert min(calls.values()) > t.size // 2  # the compiled step served most samples (not refits, gaps, the start)
    monkeypatch.setitem(estimators._COMPILED, "ar_step", None)
    ref = run()
    assert np.array_equal(np.isnan(ref), np.isnan(got))
    ok = np.isfinite(ref)
    assert ok[t.size // 2:].all()
    # the lags' products summed in the same order: equal but for the matmul's own summation order
    assert np.max(np.abs(got[ok] - ref[ok])) <= t.size * 2.2e-16 * np.max(np.abs(ref[ok]))


def test_without_numba_the_numpy_paths_serve_with_one_warning(monkeypatch, caplog):
    """Where numba cannot load, ``compiled`` says so once and gives None; the default and the AR then run their
    numpy paths (the same numbers: the tests above)."""
    import importlib
    import logging

    from shipcast.estimation.baselines import estimators

    real = importlib.import_module

    def no_numba(name, *a, **k):
        if name.endswith(("ar_step", "combination_step")):
            raise ImportError("No module named 'numba'")
        return real(name, *a, **k)
    monkeypatch.setattr(importlib, "import_module", no_numba)
    monkeypatch.setattr(estimators, "_COMPILED", {})
    t, Z, ctx = _simulated()
    with caplog.at_level(logging.WARNING, logger=estimators.LOG.name):
        est = DefaultForecaster(components=COMPONENTS)
        est.start(ctx, rng=np.random.default_rng(0))
        for i in range(1500):
            est.update(float(t[i]), Z[i])
            f = est.predict(np.array([2.0]))
    assert np.isfinite(f.mean).all()
    assert estimators._COMPILED == {"ar_step": None, "combination_step": None}
    msgs = [r.getMessage() for r in caplog.records if "unavailable" in r.getMessage()]
    assert len(msgs) == 2 and all("No module named 'numba'" in m and "using numpy" in m for m in msgs)
