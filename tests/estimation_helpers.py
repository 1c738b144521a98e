"""Random stable models shared by the estimation tests (a helper module, not collected by pytest)."""

from __future__ import annotations

import numpy as np

from shipcast.linear.statespace import StateSpace


def random_model(rng: np.random.Generator, *, n: int = 8, q: int = 2, k: int = 4, margin: float = 0.3,
                 oscillatory: bool = True) -> StateSpace:
    """A random stable StateSpace with n states, q noise inputs, k outputs named o0..o{k-1}.

    With ``oscillatory`` the poles are lightly damped complex pairs (like the ship's), built as a
    block-diagonal of 2x2 rotations-with-decay in a random basis.
    """
    if oscillatory and n % 2 == 0:
        blocks = []
        for _ in range(n // 2):
            wn = rng.uniform(0.3, 1.5)
            zeta = rng.uniform(0.05, 0.7)
            blocks.append(np.array([[0.0, 1.0], [-wn * wn, -2 * zeta * wn]]))
        A0 = np.zeros((n, n))
        for i, b in enumerate(blocks):
            A0[2 * i:2 * i + 2, 2 * i:2 * i + 2] = b
        T = rng.normal(size=(n, n)) + 3 * np.eye(n)
        A = T @ A0 @ np.linalg.inv(T)
    else:
        M = rng.normal(size=(n, n))
        A = M - (np.linalg.eigvals(M).real.max() + margin) * np.eye(n)
    G = rng.normal(size=(n, q))
    C = rng.normal(size=(k, n))
    return StateSpace(A=A, G=G, W=np.eye(q), C=C, state_names=[f"s{i}" for i in range(n)],
                      output_names=[f"o{i}" for i in range(k)], group="random")


class ReportModelVessel:
    """A stand-in vessel whose filter model is the report's (:func:`shipcast.models.build_model`): what
    adaptive-kf needs of ``ctx.vessel_object``, without the DD-963 vessel's data."""

    def filter_model(self, group, *, speed_m_s, heading_rad, hs_m, wm_rad_s, sea_variant=None, deck_point=None):
        from shipcast.models import build_model
        return build_model(group, speed=speed_m_s, heading=heading_rad, hs=hs_m, wm=wm_rad_s)


def sway_roll_yaw_context(*, dt: float, speed: float):
    """The estimator context of the sway-roll-yaw channels with the report's sensor noise (eq 81)."""
    from shipcast.estimation import report_noise
    from shipcast.estimation.protocol import EstimatorContext
    dofs = ("sway", "roll", "yaw")
    V = report_noise("sway-roll-yaw")
    return EstimatorContext(channels=dofs, channel_units={"sway": "m", "roll": "rad", "yaw": "rad"},
                            noise_variance={c: V[c] / dt for c in dofs}, dt_s=dt, outputs=dofs,
                            group="sway-roll-yaw", speed_m_s=speed, vessel_object=ReportModelVessel())


def per_sample_outputs(est, t, Z, h) -> list[np.ndarray]:
    """[estimate (N, k), its σ, forecasts (N, H, k), their σ] from ``update`` + ``predict`` sample by sample
    (NaN where the estimator gives no σ)."""
    N, k = Z.shape
    out = [np.full((N, k), np.nan), np.full((N, k), np.nan), np.full((N, h.size, k), np.nan),
           np.full((N, h.size, k), np.nan)]
    for i in range(N):
        e = est.update(float(t[i]), Z[i])
        f = est.predict(h)
        out[0][i], out[2][i] = e.mean, f.mean
        if e.sigma is not None:
            out[1][i] = e.sigma
        if f.sigma is not None:
            out[3][i] = f.sigma
    return out


def batch_outputs(est, t, Z, h, cuts) -> list[np.ndarray]:
    """The same four arrays from ``update_many`` over the blocks that ``cuts`` (sample indices) separate."""
    parts = []
    for a, b in zip([0] + list(cuts), list(cuts) + [len(t)]):
        o = est.update_many(t[a:b], Z[a:b], h)
        nan = np.full(o.mean.shape, np.nan)
        parts.append((o.mean, nan if o.sigma is None else o.sigma, o.pred_mean,
                      np.full(o.pred_mean.shape, np.nan) if o.pred_sigma is None else o.pred_sigma))
    return [np.concatenate([p[j] for p in parts]) for j in range(4)]
