"""The ``default`` forecaster's two paths and its weights, against references independent of their code.

* The per-sample path (``update`` + ``predict``, what a stream feeds) and the batch path (``update_many`` in
  blocks, what a replay feeds) run the same recursions by different code (in place on a ring, against
  ``lfilter`` over a stretch): on the buoy extract and on a simulated three-channel log they must agree at
  every asked horizon (on and off the sample grid, beyond the weights' grid, and 0) to round-off.  The
  tolerance is N ε relative to each output's largest magnitude (N ≈ 5·10³ samples, ε = 2.2·10⁻¹⁶: the
  worst-case growth of the round-off of an EW sum over the record), about 10⁻¹².
* The weights of one solve step against the module's equations evaluated system by system in plain
  loops: the ridged least squares a = (G + εI)⁻¹(b + ε a₀), the positive-part factor 1 − q/e toward the mean
  and toward the model, and the pooled evidence over the channels.  Each system is independent of the
  others, so a batched evaluation must give the loops' numbers to round-off (10⁻¹² relative to the largest
  weight: a 3×3 solve with the conditions drawn here loses at most 10⁴ ε).
"""

from pathlib import Path

import numpy as np
import pytest
import scipy.signal as ss

from shipcast.estimation.baselines.combination import DefaultForecaster
from shipcast.estimation.baselines.combination_kernels import SPD_STACK, spd_solve
from shipcast.estimation.protocol import EstimatorContext
from shipcast.io.logs import read_log
from shipcast.testbench.replay.log_replay import log_context

DATA = Path(__file__).resolve().parent / "data" / "measured"
COMPONENTS = ("long-ar", "ar", "persistence")


def _buoy(n=None):
    log = read_log(DATA / "waverider_00-01h.csv", columns="t=time_s,heave=heave_m,north=north_m,west=west_m")
    t, z = log.t, log.matrix()
    return (t, z, log_context(log)) if n is None else (t[:n], z[:n], log_context(log))


def _simulated(n=4000, dt=0.25, seed=3):
    rng = np.random.default_rng(seed)
    cols = []
    for w, r, scale in ((0.4, 0.995, 0.05), (0.6, 0.99, 0.002), (0.3, 0.995, 0.001)):
        a = [1.0, -2.0 * r * np.cos(w * dt), r * r]
        cols.append(scale * ss.lfilter([1.0], a, rng.standard_normal(n + 4000))[4000:])
    sd = np.array([0.05, 0.0005, 0.0003])
    z = np.column_stack(cols) + sd * rng.standard_normal((n, 3))
    z[1500:1504, 1] = np.nan  # dropouts of one channel, then of all
    z[2200, :] = np.nan
    ch = ("sway", "roll", "yaw")
    ctx = EstimatorContext(channels=ch, channel_units={"sway": "m", "roll": "rad", "yaw": "rad"},
                           noise_variance=dict(zip(ch, (sd ** 2).tolist())), dt_s=dt, outputs=ch, group="sry",
                           speed_m_s=0.0)
    t = dt * np.arange(n)
    keep = np.ones(n, bool)
    keep[[3000, 3001, 3300]] = False  # gaps in the time stamps
    return t[keep], z[keep], ctx


def _run(t, Z, ctx, h, path, jit=True):
    est = DefaultForecaster(components=COMPONENTS)
    est.start(ctx, rng=np.random.default_rng(0))
    est._jit = jit  # False: the per-sample path without its compiled step (tests/test_estimation_compiled_steps.py)
    if path == "batch":
        outs = [est.update_many(t[a:a + 700], Z[a:a + 700], h) for a in range(0, t.size, 700)]
        return [np.concatenate([getattr(o, k) for o in outs]) for k in ("mean", "sigma", "pred_mean", "pred_sigma")]
    res = [[], [], [], []]
    for i in range(t.size):
        e = est.update(float(t[i]), Z[i])
        f = est.predict(h)
        for r, x in zip(res, (e.mean, e.sigma, f.mean, f.sigma)):
            r.append(np.array(x, float))
    return [np.stack(r) for r in res]


@pytest.mark.parametrize("record", ["buoy", "simulated"])
def test_the_per_sample_path_equals_the_batch_path_at_every_horizon(record):
    t, Z, ctx = _buoy(n=2600) if record == "buoy" else _simulated()
    dt = float(ctx.dt_s)
    # 0, whole steps on the weights' grid and between its points, off the sample grid, beyond the grid
    h = np.unique(np.concatenate([[0.0, 0.37 * dt, 3.3, 40.0], dt * np.arange(1, int(20.0 / dt) + 1)]))
    ref = _run(t, Z, ctx, h, "per-sample")
    got = _run(t, Z, ctx, h, "batch")
    for name, r, g in zip(("estimate", "sigma", "forecast", "forecast sigma"), ref, got):
        assert r.shape == g.shape
        assert np.array_equal(np.isnan(r), np.isnan(g)), name
        ok = np.isfinite(r)
        assert ok[t.size // 2:].all(), name  # the second half is forecast everywhere
        tol = t.size * 2.2e-16 * np.max(np.abs(r[ok]))
        assert np.max(np.abs(g[ok] - r[ok])) <= tol, name


def _naive_weights(G, b, Y, cw, v, a0, R, g_steps, n0):
    """The module docstring's weights, one (grid horizon, channel) system at a time."""
    Gn, m, C = b.shape
    a_ls = np.empty((Gn, m, C))
    e0, em, q = np.empty((Gn, m)), np.empty((Gn, m)), np.empty((Gn, m))
    for g in range(Gn):
        for j in range(m):
            eps = 1e-9 * n0 * v[j] + 1e-200
            Gs = G[g, j] + eps * np.eye(C)
            a = np.linalg.solve(Gs, b[g, j] + eps * a0)
            a_ls[g, j] = a
            n = cw[g, j]
            aGa = a @ Gs @ a
            r_m = max(Y[g, j] / n - aGa / n - R[j], 0.0)
            q[g, j] = C * ((g_steps[g] + 1.0) * r_m + R[j]) / n
            e0[g, j] = aGa / n
            em[g, j] = (a - a0) @ Gs @ (a - a0) / n
    clip = lambda f: min(max(f, 0.0), 1.0)  # noqa: E731
    out = np.empty((Gn, m, C))
    for g in range(Gn):
        s2 = Y[g] / cw[g]
        f_pool = clip(1.0 - np.sum(q[g] / s2) / np.sum(em[g] / s2))
        for j in range(m):
            mean_side = clip(1.0 - q[g, j] / e0[g, j]) * a_ls[g, j]
            model_side = a0 + clip(1.0 - q[g, j] / em[g, j]) * (a_ls[g, j] - a0)
            out[g, j] = mean_side if not np.any(a0) else (1.0 - f_pool) * model_side + f_pool * mean_side
    return out


@pytest.mark.parametrize("model_prior", [0.0, 1.0])
def test_the_batched_weights_are_the_equations_system_by_system(model_prior):
    est = DefaultForecaster(components=COMPONENTS)
    t, Z, ctx = _buoy(n=10)
    est.start(ctx, rng=np.random.default_rng(0))
    Gn, m, C = est._gsteps.size, 3, len(COMPONENTS)
    rng = np.random.default_rng(4)
    # moments of correlated components (condition numbers up to ~10³) and a target that follows them
    n = rng.uniform(50.0, 500.0, (Gn, m))
    X = rng.standard_normal((Gn, m, 40, C)) @ np.array([[1.0, 0.9, 0.5], [0.0, 0.3, 0.4], [0.0, 0.0, 0.6]])
    y = X @ np.array([0.5, 0.3, 0.1]) + 0.5 * rng.standard_normal((Gn, m, 40))
    G = np.einsum("gmsi,gmsj->gmij", X, X) * (n / 40.0)[..., None, None]
    b = np.einsum("gmsi,gms->gmi", X, y) * (n / 40.0)[..., None]
    Y = np.einsum("gms,gms->gm", y, y) * (n / 40.0)
    v = rng.uniform(0.5, 2.0, m)
    est._a0 = np.array([model_prior, 0.0, 0.0])  # the first component in the model's place
    est._has_a0 = bool(model_prior)
    got = est._solve(G, b, Y, n, v)
    ref = _naive_weights(G, b, Y, n, v, est._a0, est._R, est._gsteps, est._n0)
    assert 0.0 < np.abs(ref).max() < 10.0
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-12 * np.abs(ref).max())
    # stacked over solve steps (the batch path): the same numbers step by step
    got2 = est._solve(np.stack([G, 2.0 * G]), np.stack([b, 2.0 * b]), np.stack([Y, 2.0 * Y]), np.stack([n, 2.0 * n]),
                      np.stack([v, v]))
    np.testing.assert_allclose(got2[0], ref, rtol=0.0, atol=1e-12 * np.abs(ref).max())
    # a batch path's stack large enough for the stacked Cholesky (spd_solve) instead of the LU loop
    S = -(-SPD_STACK // (Gn * m)) + 1
    got3 = est._solve(np.stack([G] * S), np.stack([b] * S), np.stack([Y] * S), np.stack([n] * S), np.stack([v] * S))
    for k in (0, S - 1):
        np.testing.assert_allclose(got3[k], ref, rtol=0.0, atol=1e-12 * np.abs(ref).max())


def test_the_stacked_cholesky_solve_is_the_lu_solve():
    rng = np.random.default_rng(7)
    C = 4
    # Gram matrices of correlated columns (conditions up to ~10⁶), one with an exactly zero column (a component
    # that does not give a channel), and a vanishing ridge
    X = rng.standard_normal((600, 30, C)) @ np.array([[1.0, 0.99, 0.9, 0.2], [0.0, 0.1, 0.3, 0.1],
                                                      [0.0, 0.0, 0.2, 0.5], [0.0, 0.0, 0.0, 0.8]])
    X[0, :, 2] = 0.0
    G = np.einsum("ksi,ksj->kij", X, X)
    b = rng.standard_normal((600, C))
    ridge = 1e-9 * rng.uniform(0.5, 2.0, 600)
    ref = np.linalg.solve(G + ridge[:, None, None] * np.eye(C), b[..., None])[..., 0]
    got = spd_solve(G, b, ridge)
    cond = np.linalg.cond(G + ridge[:, None, None] * np.eye(C))
    err = np.linalg.norm(got - ref, axis=-1) / np.linalg.norm(ref, axis=-1)
    assert cond.max() > 1e5
    assert np.all(err <= 1e-14 * cond)  # both backward stable: a difference of cond(G) ε at most
