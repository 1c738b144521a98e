"""The run's estimation and scoring, segment by segment: what :func:`~shipcast.testbench.run.runner.run_scenario`
does with each segment of truth, and the typed scores at the end.

:class:`Pipeline` takes consecutive segments of the truth record (:class:`~shipcast.truth.record.TruthData`
pieces: the whole record is one segment for short runs, a compare's shared truth or the linear engine).
Each segment's series go to the sink (:mod:`shipcast.testbench.run.sink`) and the estimator is driven over it
(:class:`~shipcast.testbench.run.drive.Driver`), so nothing of the record's length is held here:

* the scores that are sums (RMS errors, the claimed σ, the truth's RMS, the error curve, the bound) are
  accumulated as sufficient statistics (:mod:`shipcast.testbench.scoring.running`);
* the scores that need a whole series — the NEES and NIS means with their band (the effective sample
  count from the series' autocorrelation), the landing window (runs of W samples) and the adaptive
  estimator's sea errors — read their series back from the sink, one (or, for the landing window, three)
  at a time: 8 bytes × N each, 6.9 MB for 24 h at 10 Hz.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from ...estimation.kalman.predictor import Predictor
from ...estimation.protocol import derive_deck
from ...measures import horizon_at
from ...truth.record import TruthData
from ..scoring import metrics as sc
from .drive import Driver, deck_flag_key
from .result import Result
from ..scoring.typed import ConsistencyScore, EstimationScore, HorizonScore, LandingScore, PredictionScore, Scores
from .series import CURVE_TAU, FAN_T, FAN_T0, NEES, TIME, SeriesKey
from .sink import SeriesSink
from ..scoring.running import Moments, chi2_summary_stream
from ..scenario.truth_adapter import truth_sea_track

LOG = logging.getLogger(__name__)
#: a motion whose posterior variance is at most this × the largest of the scored motions' is still in the model
#: (round-off of an exact zero: ~1e-17 of it; a real one, e.g. yaw in rad² beside sway in m², is > 1e-8 of it)
NOT_EXCITED_REL = 1e-12

__all__ = ["Pipeline", "tau_grid", "write_truth", "model_based"]

#: internal sink keys of the candidate NEES series (one becomes ``nees``) and of the true landing-window flags
_NEES_MOTIONS, _NEES_COV, _NEES_DIAG, _DECK_TRUE = "nees.motions", "nees.cov", "nees.diag", "deck_true"


def tau_grid(scn) -> tuple[np.ndarray, np.ndarray]:
    """Horizon grid (s) and lags (samples) for the error curve: every 0.25 s (a multiple of the sensor
    period) up to tmax, plus the scored horizons."""
    dt = scn.sensors.period_s
    step = max(1, int(round(0.25 / dt)))
    lmax = int(round(scn.predictor.tmax_s / dt))
    lags = set(range(0, lmax + 1, step)) | {int(round(h / dt)) for h in scn.predictor.horizons_s}
    lags = np.array(sorted(lags))
    return lags * dt, lags


def model_based(est) -> bool:
    """An estimator with a linear model and a discrete filter design (report-kf, oracle): the theory applies."""
    return getattr(est, "model", None) is not None and getattr(est, "design", None) is not None


def write_truth(sink: SeriesSink, dofs, td: TruthData) -> int:
    """Append a segment's sample times, truth (``dofs``, the wave elevation, the deck outputs), measurements and
    hull poses to ``sink`` (the hull mesh and wave components once); returns the segment's first sample."""
    i0 = sink.rows(TIME)
    sink.write(TIME, i0, np.asarray(td.t, float))
    for name in (*dofs, "eta", "deck.vertical", "deck.lateral"):
        if name in td.truth:
            sink.write(SeriesKey("truth", name), i0, np.asarray(td.truth[name], float))
    for ch, v in td.meas.items():
        sink.write(SeriesKey("meas", ch), i0, np.asarray(v, float))
    for name, v in td.aux_arrays(per_sample=True).items():  # named by the truth
        sink.write(SeriesKey("truth_aux", name), i0, np.asarray(v))
    for name, v in td.aux_arrays(per_sample=False).items():
        if SeriesKey("truth_aux", name) not in sink:
            sink.put(SeriesKey("truth_aux", name), np.asarray(v))
    return i0


class Pipeline:
    """Estimate and score a record fed in segments (module doc).  ``n_total``: the record's planned samples."""

    def __init__(self, scn, est, info, ctx, *, sink: SeriesSink, n_total: int, chunk: int, progress,
                 per_sample: bool, est_record: dict):
        self.scn, self.est, self.info, self.ctx, self.sink = scn, est, info, ctx, sink
        self.est_record = est_record
        dt = self.dt = scn.sensors.period_s
        self.N = N = int(n_total)
        self.skip = max(scn.scoring.skip_s, float(info.ready_after_s))
        self.outs = outs = tuple(ctx.outputs)
        self.tau, self.lags = tau_grid(scn)
        self.scored_lags = np.array([int(round(h / dt)) for h in scn.predictor.horizons_s])
        dp = self.dp = scn.predictor.deck_point
        self.W = max(1, int(round(dp.window_s / dt))) if dp is not None and "deck.vertical" in outs else 0
        self.deck_rows = derive_deck(outs, ctx.deck_points[0]) if ctx.deck_points else {}
        self.k0 = k0 = int(round((scn.scoring.skip_s + scn.predictor.fan_t0_s) / dt))
        self.fan_len = min(int(round(60.0 / dt)), N - 1 - k0) if k0 < N else 0
        self.fan_tau = np.arange(self.fan_len + 1) * dt
        self.fan_truth = np.full((self.fan_len + 1, len(outs)), np.nan)
        self.fan_state = None
        self.model_based = model_based(est)
        self.est_mask = np.array([o in info.estimates or o in self.deck_rows for o in outs])
        self.jd = [outs.index(o) for o in ctx.dofs if self.est_mask[outs.index(o)]]
        self.truth_moments = Moments(len(outs))
        self.n_valid = 0
        self.segments = 0
        self.cov_ok, self.diag_ok = True, True
        self.still: set[str] = set()  # the outputs the filter model holds still (below)
        if self.model_based:
            Cd = est.model.output_rows([outs[j] for j in self.jd])
            P = Cd @ est.design.P_post @ Cd.T
            # a DOF the model holds no excitation on at this heading (a symmetric hull's pitch in beam seas: its
            # force is below the database model's excitation floor, no states) has a posterior variance of round-off
            # size, ≤ 0: it is known to be still, and the NEES is over the motions the model lets move
            scale = max(float(np.max(np.diag(P), initial=0.0)), 1e-300)
            still = [i for i in range(len(self.jd)) if not P[i, i] > NOT_EXCITED_REL * scale]
            if still:
                LOG.warning("%s: %s not excited in the filter model at this heading (posterior variance %s): left out "
                            "of the NEES", scn.name, ", ".join(outs[self.jd[i]] for i in still),
                            ", ".join(f"{P[i, i]:.3g}" for i in still))
                self.still = {outs[self.jd[i]] for i in still}
                keep = [i for i in range(len(self.jd)) if i not in still]
                self.jd = [self.jd[i] for i in keep]
                P = P[np.ix_(keep, keep)]
            self.nees_P = P
            self._L = np.linalg.cholesky(self.nees_P) if self.jd else None
        W = self.W
        self.driver = Driver(est, info, outputs=outs, n_total=N, scored_horizons_s=tuple(scn.predictor.horizons_s),
                             scored_lags=self.scored_lags, curve_lags=self.lags, dt=dt, sink=sink, deck_lags=W,
                             deck_output="deck.vertical" if W else None, deck_rows=self.deck_rows,
                             deck_threshold=dp.threshold_m if W else 0.0,
                             deck_margins=tuple(sorted({0.0, 1.0, 2.0, 3.0, dp.margin_sigma})) if W else (0.0,),
                             fan_index=k0 if k0 < N else None, fan_tau=self.fan_tau, chunk=chunk, progress=progress,
                             per_sample=per_sample, on_block=self._nees_block, channels=tuple(ctx.channels),
                             channel_units=dict(ctx.channel_units), bad_samples=scn.sensors.bad_samples)
        self._valid_block = None
        self._deck_tail = np.zeros(0)

    # ------------------------------------------------------------------------------------------ segments
    def add_truth(self, td: TruthData) -> tuple[int, np.ndarray | None]:
        """Write a segment's truth, measurements and poses to the sink; (its first sample, truth (n, k) of the
        scored outputs, None where the truth lacks one)."""
        i0 = write_truth(self.sink, self.scn.vessel.dofs, td)
        if not all(o in td.truth for o in self.outs):
            return i0, None
        return i0, np.stack([np.asarray(td.truth[o], float) for o in self.outs], axis=1)

    def feed(self, td: TruthData) -> None:
        """Add one segment of the truth record and drive the estimator over it."""
        i0, truth_y = self.add_truth(td)
        if truth_y is None:
            missing = [o for o in self.outs if o not in td.truth]
            raise ValueError(f"the truth gives no {', '.join(missing)}: the scored outputs are {', '.join(self.outs)}")
        t = np.asarray(td.t, float)
        n = len(t)
        valid = t >= self.skip
        self.n_valid += int(valid.sum())
        self.truth_moments.add(truth_y, valid)
        a, b = max(self.k0, i0), min(self.k0 + self.fan_len + 1, i0 + n)
        if b > a:  # the fan's truth, which may straddle segments
            self.fan_truth[a - self.k0: b - self.k0] = truth_y[a - i0: b - i0]
        if td.states is not None and i0 <= self.k0 < i0 + n:
            self.fan_state = np.asarray(td.states[self.k0 - i0], float)
        if self.W:  # the true landing-window flag of each issue time whose window ends in this segment
            z = np.concatenate([self._deck_tail, truth_y[:, self.outs.index("deck.vertical")]])
            if z.size >= self.W:
                self.sink.write(_DECK_TRUE, i0 - self._deck_tail.size,
                                sc.landing_window_flags(z, threshold=self.dp.threshold_m, window=self.W))
            self._deck_tail = z[-(self.W - 1):] if self.W > 1 else z[:0]
        Z = np.stack([td.meas[c] for c in self.scn.sensors.channels], axis=1)
        self._valid_block = (i0, valid)
        self.segments += 1
        self.driver.feed(t, Z, truth_y, valid)

    def _nees_block(self, i0, mean, sigma, cov, truth) -> None:
        """Per block: the candidate NEES series (the filter's P on the motions, the estimator's covariance,
        its diagonal σ); which one is the run's NEES is decided at the end, as the whole record allows."""
        jd, s = self.jd, self.sink
        if not jd:
            return
        seg0, valid_seg = self._valid_block
        valid = valid_seg[i0 - seg0: i0 - seg0 + len(mean)]
        err = truth[:, jd] - mean[:, jd]
        if self.model_based:
            yv = np.linalg.solve(self._L, err.T).T
            s.write(_NEES_MOTIONS, i0, np.sum(yv * yv, axis=1))
            return
        if cov is None:
            self.cov_ok = self.cov_ok and not valid.any()
        else:
            Pm = np.asarray(cov, float)[:, jd][:, :, jd]
            ok = np.isfinite(Pm).all(axis=(1, 2))
            self.cov_ok = self.cov_ok and bool(ok[valid].all())
            v = np.full(len(mean), np.nan)
            if ok.any():
                v[ok] = np.einsum("ni,ni->n", err[ok], np.linalg.solve(Pm[ok], err[ok][:, :, None])[:, :, 0])
            s.write(_NEES_COV, i0, v)
        sg = sigma[:, jd]
        self.diag_ok = self.diag_ok and bool(np.isfinite(sg[valid]).all() and (sg[valid] > 0).all())
        with np.errstate(divide="ignore", invalid="ignore"):  # σ may be 0 or NaN outside the scored window
            e = err / sg
        s.write(_NEES_DIAG, i0, np.sum(e * e, axis=1))

    # ------------------------------------------------------------------------------------------ scores
    def _valid(self) -> np.ndarray:
        return self.sink.read(TIME) >= self.skip

    def score(self, result: Result, td_whole: TruthData | None) -> None:
        """The typed scores (``result.scores``), the curve and the fan, once every
        segment was fed.  ``td_whole``: the TruthData when the record was one segment (its full states)."""
        scn, d, outs, sink, dt = self.scn, self.driver, self.outs, self.sink, self.dt
        est, thr = self.est, scn.predictor.threshold
        self.est_record["cost_us_per_sample"] = 1e6 * d.cost_s / max(d.done, 1)
        truth_rms = self.truth_moments.std()
        est_mask = self.est_mask
        pred_scores: dict[float, dict[str, PredictionScore]] = {}
        if self.model_based:
            pred_th = Predictor(est.model, tau=self.tau, outputs=list(outs))
            sig_tau = pred_th.sigma(P0=est.design.P_post)  # (T, k) eq 80b
            sig_perfect = pred_th.sigma(P0=None)            # (T, k) eq 80a
            model_rms = pred_th.rms()
        with np.errstate(divide="ignore", invalid="ignore"):
            curve_rms = np.sqrt(d.curve_sse / d.curve_n)  # (T, k): the RMS error at each lag
        for s, h in enumerate(scn.predictor.horizons_s):
            c = int(np.flatnonzero(self.lags == self.scored_lags[s])[0])
            entry = {}
            for j, o in enumerate(outs):
                if not est_mask[j]:
                    continue
                rms = float(curve_rms[c, j]) if d.curve_n[c, j] > 0 else math.nan
                ok = d.bound_finite[s, j] and d.bound_n[s, j] > 0
                bound = float(np.sqrt(d.bound_ss[s, j] / d.bound_n[s, j])) if ok else math.nan
                nb = float(sig_tau[c, j] / model_rms[j]) if self.model_based else bound / float(truth_rms[j])
                entry[o] = PredictionScore(rms_error=rms, bound=bound, ratio=rms / bound if bound > 0 else math.nan,
                                           normalised_error=rms / float(truth_rms[j]), normalised_bound=nb)
            pred_scores[float(h)] = entry
        # ---- error curve and horizons
        sink.put(CURVE_TAU, self.tau)
        emp = curve_rms / truth_rms
        emp[d.curve_n == 0] = np.nan
        horizons = {}
        for j, o in enumerate(outs):
            if not est_mask[j]:
                continue
            sink.put(SeriesKey("curve_empirical", o), emp[:, j])
            th = pf = math.nan
            if self.model_based:
                sink.put(SeriesKey("curve_theory", o), sig_tau[:, j] / model_rms[j])
                th = horizon_at(self.tau, sig_tau[:, j] / model_rms[j], thr)
                pf = horizon_at(self.tau, sig_perfect[:, j] / model_rms[j], thr)
            horizons[o] = HorizonScore(empirical=horizon_at(self.tau, emp[:, j], thr), theory=th,
                                       perfect_state_theory=pf, threshold=thr)
        # ---- estimation error against the claimed σ (sums over the scored samples with a finite error)
        estimation = {}
        tr = d.est_truth.std()
        for j, o in enumerate(outs):
            if not est_mask[j]:
                continue
            n = d.est_n[j]
            rms = float(np.sqrt(d.est_se[j] / n)) if n else math.nan
            sg = float(np.sqrt(d.est_ss[j] / n)) if n else math.nan
            if o in self.still:  # held still by the model: its σ is round-off (≤ 0 or 1e-10 of the others'), 0
                sg = 0.0
            estimation[o] = EstimationScore(rms_error=rms, sigma=sg, ratio=rms / sg if sg > 0 else math.nan,
                                            truth_rms=float(tr[j]) if n else math.nan)
        nees = self._nees_score(td_whole)
        nis = None
        ks, kd = SeriesKey("estimator", "nis"), SeriesKey("estimator", "nis_dof")
        if ks in sink and kd in sink:
            nis = ConsistencyScore.from_dict(self._chi2(ks, kd))
        self._fan(td_whole)
        deck = self._deck(result)
        extra_scores = {}
        if callable(getattr(est, "sea_estimate", None)):
            extra_scores["sea_estimate"] = self._sea_estimate_scores(est.sea_estimate(), self._valid())
        typed = Scores(estimation=estimation, prediction=pred_scores, horizon=horizons, nees=nees, nis=nis, deck=deck,
                       scoring_window={"skip_s": self.skip, "n_samples": self.n_valid,
                                       "duration_s": float(self.n_valid * dt)},
                       estimator=self.est_record, extra=extra_scores)
        result.scores = typed

    def _scored(self) -> tuple[int, int]:
        """(first, end) sample of the scored window (a suffix of the record)."""
        n = self.sink.rows(TIME)
        s0 = self.driver._s0
        return (n if s0 is None else min(s0, n)), n

    def _chi2(self, key, dof) -> dict:
        """:func:`~shipcast.testbench.scoring.metrics.nis_score` of a series over the scored window, read in chunks
        (``dof``: a number or the key of a per-sample dof series)."""
        a, b = self._scored()

        def chunks():
            for r0 in range(a, b, 1 << 16):
                r1 = min(r0 + (1 << 16), b)
                d = dof if isinstance(dof, (int, float)) else self.sink.read_rows(dof, r0, r1)
                yield self.sink.read_rows(key, r0, r1), d

        return chi2_summary_stream(chunks)

    def _nees_score(self, td: TruthData | None) -> ConsistencyScore | None:
        """The run's NEES series (written as ``nees``) and its score: the full state where the truth is the
        filter's own model (one segment), else the motions with the filter's P, the estimator's covariance, or
        its σ."""
        sink, outs, jd, est, scn = self.sink, self.outs, self.jd, self.est, self.scn
        motions = ", ".join(outs[j] for j in jd)
        if self.model_based:
            states = getattr(est, "states", None)
            full = (td is not None and td.states is not None and states is not None
                    and tuple(td.state_names) == est.model.state_names
                    and td.info.get("model_meta") == dict(est.model.meta))
            if full:
                L = np.linalg.cholesky(est.design.P_post)
                yv = np.linalg.solve(L, (td.states - states).T).T
                sink.write(NEES, 0, np.sum(yv * yv, axis=1))
                dof, over = est.model.n_states, "full state"
            else:
                sink.rename(_NEES_MOTIONS, NEES)
                dof, over = len(jd), f"motions ({motions})"
            nd = self._chi2(NEES, dof)
            nd["over"] = over
            if scn.filter.mode == "time-varying" and self.est_record.get("kind") in ("report-kf", "oracle"):
                nd["note"] = "P is the steady posterior covariance (the time-varying P has converged after the skip)"
            return ConsistencyScore.from_dict(nd)
        if jd and self.driver.has_cov and self.cov_ok and _NEES_COV in sink:
            sink.rename(_NEES_COV, NEES)
            nd = self._chi2(NEES, len(jd))
            nd["over"] = f"motions ({motions}), the estimator's covariance"
            return ConsistencyScore.from_dict(nd)
        if jd and self.diag_ok and _NEES_DIAG in sink:
            sink.rename(_NEES_DIAG, NEES)
            nd = self._chi2(NEES, len(jd))
            nd["over"] = f"motions ({motions}), diagonal: the estimator gives σ, not a covariance"
            return ConsistencyScore.from_dict(nd)
        return None

    def _fan(self, td: TruthData | None) -> None:
        d, s, outs = self.driver, self.sink, self.outs
        if d.fan is None:
            return
        t0 = float(s.read(TIME)[self.k0])
        s.put(FAN_T, t0 + self.fan_tau)
        s.put(FAN_T0, np.array(t0))
        fm = np.asarray(d.fan.mean, float)
        fs = None if d.fan.sigma is None else np.asarray(d.fan.sigma, float)
        for j, o in enumerate(outs):
            if not self.est_mask[j]:
                continue
            s.put(SeriesKey("fan", o, part="mean"), fm[:, j])
            s.put(SeriesKey("fan", o, part="sigma"), fs[:, j] if fs is not None else np.full(self.fan_tau.size, np.nan))
            s.put(SeriesKey("fan", o, part="truth"), self.fan_truth[:, j].copy())
        est = self.est
        if self.model_based and self.fan_state is not None and getattr(est, "states", None) is not None \
                and td is not None and tuple(td.state_names) == est.model.state_names:
            fp = Predictor(est.model, tau=self.fan_tau, outputs=list(outs))
            mp, sp = fp.predict(self.fan_state), fp.sigma(P0=None)
            for j, o in enumerate(outs):
                s.put(SeriesKey("fan", o, part="perfect_mean"), mp[:, j])
                s.put(SeriesKey("fan", o, part="perfect_sigma"), sp[:, j])

    def _deck(self, result: Result) -> LandingScore | None:
        """The landing-window scores: counts over the scored issue times of the predicted flags (per σ margin)
        against the true flags, both read in chunks (``scores.landing_flag_scores``, streamed)."""
        W, d, dp, sink = self.W, self.driver, self.dp, self.sink
        if not W:
            return None
        a, n = self._scored()
        b = max(a, n - W + 1)  # issue times whose window lies inside the record
        margins = sorted(d.deck_margins) if d.deck_has_sigma else [0.0]
        m_used = dp.margin_sigma if dp.margin_sigma in margins else 0.0
        by_k, false_safe = {}, []
        for k in margins:
            c = np.zeros(5, np.int64)  # agree, false safe, false unsafe, truly safe, called safe
            for r0 in range(a, b, 1 << 16):
                r1 = min(r0 + (1 << 16), b)
                t, p = sink.read_rows(_DECK_TRUE, r0, r1), sink.read_rows(deck_flag_key(k), r0, r1)
                c += [np.count_nonzero(t == p), np.count_nonzero(p & ~t), np.count_nonzero(~p & t),
                      np.count_nonzero(t), np.count_nonzero(p)]
                if k == m_used:
                    false_safe.append(p & ~t)
            m = b - a
            by_k[k] = ({"accuracy": math.nan, "n_issue_times": 0} if m == 0 else
                       {"accuracy": float(c[0] / m), "false_safe": float(c[1] / m), "false_unsafe": float(c[2] / m),
                        "true_safe_rate": float(c[3] / m), "predicted_safe_rate": float(c[4] / m),
                        "n_issue_times": int(m),
                        "margin_sigma": float(k)})
        main = by_k[m_used]
        # the gates' auto tolerance reads this indicator (1 where the flag said "safe" and the deck was not)
        result.score_series["deck.false_safe"] = np.concatenate(false_safe) if false_safe else np.zeros(0, bool)
        values = dict(main, threshold_m=dp.threshold_m, window_s=dp.window_s)
        if not d.deck_has_sigma:
            values["note"] = "the estimator gives no σ for the deck: the flag thresholds the mean alone (margin 0)"
        return LandingScore(values=values, by_margin={f"{k:g}": {key: by_k[k][key] for key in
                                                                 ("accuracy", "false_safe", "predicted_safe_rate")}
                                                     for k in margins if k in (0.0, 1.0, 2.0, 3.0)})

    def _sea_estimate_scores(self, final: dict, valid: np.ndarray) -> dict:
        """``scores.sea_estimate``: the estimator's final values (heading as |φ|, the report's convention), the
        truth's at the end, and the time-averaged absolute errors over the scored window."""
        scn, sink = self.scn, self.sink
        t = sink.read(TIME)
        track = truth_sea_track(scn, t)
        phi = np.abs((track["heading_rad"] + np.pi) % (2 * np.pi) - np.pi)  # |φ| in [0, π]: port/starboard alike
        truth_end = {"wm_rad_s": float(track["wm_rad_s"][-1]), "hs_m": float(track["hs_m"][-1]),
                     "heading_abs_rad": float(phi[-1])}
        errs = {}
        for key, extra, ref in (("wm_rad_s", "sea.wm", track["wm_rad_s"]), ("hs_m", "sea.hs", track["hs_m"]),
                                ("heading_rad", "sea.heading", phi)):
            k = SeriesKey("estimator", extra)  # the adaptive estimator's own extras
            if k in sink:
                e = np.abs(sink.read(k) - ref)[valid]
                e = e[np.isfinite(e)]
                errs[key] = float(e.mean()) if e.size else None
        out = {k: (float(v) if isinstance(v, (int, float, np.floating)) else v) for k, v in dict(final).items()}
        out["heading_convention"] = "|φ| (rad): the report's relative heading, 0 = head seas; port and starboard alike"
        out["truth_at_end"] = truth_end
        out["mean_abs_error"] = errs
        return out

