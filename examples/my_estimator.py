"""A 30-line estimator plugin: exponential smoothing of each measured motion, forecast decaying to 0.

Score it without touching shipcast:  shipcast run SCENARIO --estimator examples/my_estimator.py:Smoother
(a file path), or with this folder on PYTHONPATH:  --estimator my_estimator:Smoother.
"""
import numpy as np

from shipcast.estimation.protocol import Estimate, EstimatorInfo, Forecast


class Smoother:
    def __init__(self, alpha: float = 0.3, decay_s: float = 4.0):
        self.alpha, self.decay_s = float(alpha), float(decay_s)  # smoothing weight (-), forecast decay (s)

    def start(self, ctx, *, rng):
        self.cols = [j for j, o in enumerate(ctx.outputs) if o in ctx.channels]  # the measured outputs
        self.chan = [ctx.channels.index(ctx.outputs[j]) for j in self.cols]
        self.x = np.full(len(ctx.outputs), np.nan)
        self.x[self.cols] = 0.0  # the mean motion until the first sample
        return EstimatorInfo(name="smoother", estimates=tuple(ctx.outputs[j] for j in self.cols))

    def update(self, t_s, z):
        zc = np.asarray(z, float)[self.chan]
        ok = np.isfinite(zc)  # a dropout keeps the last estimate
        cols = np.asarray(self.cols, dtype=int)[ok]
        self.x[cols] = self.alpha * zc[ok] + (1 - self.alpha) * self.x[cols]
        return Estimate(mean=self.x.copy())

    def predict(self, horizons_s):
        h = np.asarray(horizons_s, float)[:, None]
        return Forecast(mean=np.exp(-h / self.decay_s) * self.x[None, :])
