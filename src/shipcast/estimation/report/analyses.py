"""The report's covariance analyses (chapters 4–5), as functions of StateSpace models.

* :func:`prediction_error_curve` — RMS prediction error over RMS motion versus horizon
  (Figs 5.6, 5.7), from P(τ) = X − e^{Aτ}(X − P0)e^{Aᵀτ}; :func:`horizon_at` its first
  crossing of a threshold (default 25 %).
* :func:`mismatch_prediction_curve` — the predictor uses a model (A*, C*) different from
  the truth (A, C) (eqs 81–86; Figs 5.12–5.14 with ωm 0.72 against a 0.52 sea; Fig 5.15
  with the non-minimum-phase zeros omitted). The predictor state may have fewer states
  than the truth, mapped by name or by a matrix (eqs 90–96).
* :func:`reduced_state_model`, :func:`reduced_prediction_curve` — keep m of the n states,
  chosen by name, through the permutation S of eq 97 and eqs 99–100.
* :func:`filter_sensitivity` — a filter designed at the nominal point, run against another
  truth model or with miscalibrated sensors: the stationary covariance of the augmented
  (truth, filter) system from one Lyapunov equation (Table 4.3).
  :func:`discrete_filter_sensitivity` does the same for a sampled filter.

Closed forms used for the mismatch predictor (equivalent to integrating eq 86): with
x_p(0) = M x(0) (or any joint initial covariance Σ0 of [x_p(0); x(0)]),

    x_p(τ) = e^{A*τ} x_p(0),   x(τ) = e^{Aτ} x(0) + ξ(τ),  Cov ξ(τ) = X − e^{Aτ} X e^{Aᵀτ},

so the output error e = C* x_p − C x has covariance Ê Σ0 Êᵀ + C Cov ξ Cᵀ with
Ê = [C* e^{A*τ}, −C e^{Aτ}].
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla

from ...measures import horizon_at  # the one definition (inf beyond the grid); re-exported here
from ...linear.statespace import StateSpace
from ..kalman import ContinuousFilter, DiscreteFilter, EstimationError
from ..kalman.predictor import Predictor, _check_tau, transition_matrices

LOG = logging.getLogger(__name__)

__all__ = [
    "PredictionCurve", "ReducedModel", "SensitivityResult", "horizon_at", "prediction_error_curve",
    "mismatch_prediction_curve", "reduced_state_model", "reduced_prediction_curve", "state_map_by_name",
    "filter_sensitivity", "discrete_filter_sensitivity",
]


# ---------------------------------------------------------------------------- curves and horizons
@dataclass(frozen=True, eq=False)
class PredictionCurve:
    """RMS prediction error against horizon.

    ``tau`` (n_h,) s; ``outputs`` names; ``sigma`` (n_h, k) RMS error, SI; ``rms`` (k,) RMS
    motion of the truth, SI; ``label`` what was computed.
    """

    tau: np.ndarray
    outputs: tuple[str, ...]
    sigma: np.ndarray
    rms: np.ndarray
    label: str = ""

    @property
    def ratio(self) -> np.ndarray:
        """σ(τ) / RMS motion, (n_h, k)."""
        return self.sigma / self.rms[None, :]

    def horizon(self, threshold: float = 0.25) -> dict[str, float]:
        """{output: first τ (s) with σ/RMS ≥ threshold} (NaN beyond the grid)."""
        r = self.ratio
        return {nm: horizon_at(self.tau, r[:, j], threshold) for j, nm in enumerate(self.outputs)}

    def to_dict(self) -> dict:
        return {"label": self.label, "tau_s": self.tau.tolist(),
                "ratio": {nm: self.ratio[:, j].tolist() for j, nm in enumerate(self.outputs)},
                "rms": {nm: float(v) for nm, v in zip(self.outputs, self.rms)}}


def prediction_error_curve(model: StateSpace, *, tau, outputs: Sequence[str] | None = None, P0=None,
                           C_extra=None, extra_names: Sequence[str] = (), label: str = "") -> PredictionCurve:
    """RMS prediction error with the exact model (eqs 79–80).

    ``P0`` (n, n): None = perfect state knowledge (eq 80a), or the filter's error covariance (eq 80b).
    """
    pred = Predictor(model, tau=tau, outputs=outputs, C_extra=C_extra, extra_names=extra_names)
    return PredictionCurve(tau=pred.tau, outputs=pred.output_names, sigma=pred.sigma(P0), rms=pred.rms(),
                           label=label or ("perfect state" if P0 is None else "filter estimate"))


# ---------------------------------------------------------------------------- model error
def state_map_by_name(*, truth: StateSpace, predictor: StateSpace) -> np.ndarray:
    """M (m, n) with M[i, j] = 1 where predictor state i has the name of truth state j (x_p(0) = M x(0))."""
    M = np.zeros((predictor.n_states, truth.n_states))
    for i, nm in enumerate(predictor.state_names):
        if nm not in truth.state_names:
            raise EstimationError(f"predictor state {nm!r} has no state of that name in the truth model; "
                                  f"give state_map explicitly")
        M[i, truth.state_index(nm)] = 1.0
    return M


def mismatch_prediction_curve(*, truth: StateSpace, predictor: StateSpace, tau, outputs: Sequence[str],
                              state_map: np.ndarray | None = None, joint0: np.ndarray | None = None,
                              label: str = "") -> PredictionCurve:
    """RMS prediction error when the predictor's model (A*, C*) differs from the truth (A, C) (eqs 81–86).

    Parameters
    ----------
    truth, predictor : StateSpace
        The true model (n states) and the model the predictor propagates (m states). Outputs are
        taken by name from each (C for the truth, C* for the predictor).
    tau : (n_h,) horizons, s.
    outputs : names of the outputs compared.
    state_map : (m, n), optional
        x_p(0) = M x(0) (perfect state knowledge, Figs 5.12–5.14 assume it). Default: by state name.
    joint0 : (m + n, m + n), optional
        Covariance of [x_p(0); x(0)] instead, e.g. a mismatched filter's estimate
        (:attr:`SensitivityResult.joint` reordered); its x-block must be the truth's X.

    Returns a :class:`PredictionCurve` normalised by the truth's RMS motion.
    """
    tau = _check_tau(tau)
    names = tuple(outputs)
    n, m = truth.n_states, predictor.n_states
    X = truth.stationary_covariance()
    if joint0 is None:
        M = state_map_by_name(truth=truth, predictor=predictor) if state_map is None else np.asarray(state_map, float)
        if M.shape != (m, n):
            raise EstimationError(f"state_map must be ({m}, {n}), got {M.shape}")
        MX = M @ X
        joint0 = np.block([[MX @ M.T, MX], [MX.T, X]])
    joint0 = np.asarray(joint0, dtype=float)
    if joint0.shape != (m + n, m + n):
        raise EstimationError(f"joint0 must be ({m + n}, {m + n}), got {joint0.shape}")
    C = truth.output_rows(names)
    Cs = predictor.output_rows(names)
    Phi = transition_matrices(truth.A, tau)
    Phis = transition_matrices(predictor.A, tau)
    E = np.concatenate([Cs @ Phis, -(C @ Phi)], axis=2)  # (n_h, k, m+n)
    CPhi = C @ Phi
    var = (np.einsum("hkn,nm,hkm->hk", E, joint0, E)
           + np.einsum("kn,nm,km->k", C, X, C)[None] - np.einsum("hkn,nm,hkm->hk", CPhi, X, CPhi))
    rms = np.sqrt(np.einsum("kn,nm,km->k", C, X, C))
    return PredictionCurve(tau=tau, outputs=names, sigma=np.sqrt(np.maximum(var, 0.0)), rms=rms,
                           label=label or "model error")


# ---------------------------------------------------------------------------- reduced states
@dataclass(frozen=True, eq=False)
class ReducedModel:
    """A model keeping m of its n states (eqs 90–100).

    ``S`` (n, n) permutation putting the kept states first (eq 97); ``W`` (m, n) = [I_m 0] (eq 91);
    ``A_p = S A Sᵀ`` (eq 100a); ``model`` the m-state StateSpace with A* = W A_p Wᵀ,
    G* = W S G, C* = C Sᵀ Wᵀ; ``state_map`` = W S so that x* = W S x (eq 90).
    """

    S: np.ndarray
    W: np.ndarray
    A_p: np.ndarray
    model: StateSpace

    @property
    def state_map(self) -> np.ndarray:
        return self.W @ self.S


def reduced_state_model(model: StateSpace, *, keep: Sequence[str]) -> ReducedModel:
    """Keep the named states (in model order); the others are omitted from the predictor."""
    keep = tuple(keep)
    idx = [model.state_index(nm) for nm in keep]
    if len(set(idx)) != len(idx) or not idx:
        raise EstimationError(f"keep must name distinct states, got {keep}")
    kept = sorted(idx)
    dropped = [i for i in range(model.n_states) if i not in set(kept)]
    order = kept + dropped
    n, m = model.n_states, len(kept)
    S = np.zeros((n, n))
    S[np.arange(n), order] = 1.0  # z = S x: row i picks state order[i]  (eq 97)
    W = np.hstack([np.eye(m), np.zeros((m, n - m))])  # eq 91
    A_p = S @ model.A @ S.T  # eq 100b
    B_p = S @ model.G  # eq 100c
    C_p = model.C @ S.T  # eq 100d
    red = StateSpace(A=W @ A_p @ W.T, G=W @ B_p, W=model.W, C=C_p @ W.T,
                     state_names=tuple(model.state_names[i] for i in kept), output_names=model.output_names,
                     output_units=model.output_units, group=model.group,
                     meta={**dict(model.meta), "reduced_from": model.n_states})
    return ReducedModel(S=S, W=W, A_p=A_p, model=red)


def reduced_prediction_curve(model: StateSpace, *, keep: Sequence[str], tau, outputs: Sequence[str]) -> PredictionCurve:
    """Prediction error when the predictor keeps only the named states (eqs 94–96, perfect knowledge)."""
    red = reduced_state_model(model, keep=keep)
    return mismatch_prediction_curve(truth=model, predictor=red.model, tau=tau, outputs=outputs,
                                     state_map=red.state_map, label=f"{len(tuple(keep))} of {model.n_states} states")


# ---------------------------------------------------------------------------- filter sensitivity
@dataclass(frozen=True, eq=False)
class SensitivityResult:
    """Stationary estimation error of a filter against a truth model.

    ``joint`` covariance of [x_truth; x̂] (n_t + n_f square); ``error_cov`` (k, k) of
    C_t x − C_f x̂ for ``outputs``; ``error_rms`` and ``truth_rms`` {output: value, SI}.
    """

    outputs: tuple[str, ...]
    joint: np.ndarray
    error_cov: np.ndarray
    error_rms: dict
    truth_rms: dict


def _sensitivity_inputs(filt, truth, outputs, calibration, V_true):
    model = filt.model
    truth = model if truth is None else truth
    if not isinstance(truth, StateSpace):
        raise EstimationError(f"truth must be a StateSpace, got {type(truth).__name__}")
    names = tuple(model.output_names if outputs is None else outputs)
    p = len(filt.measured)
    if calibration is None:
        c = filt.calibration.copy()
    elif isinstance(calibration, Mapping):
        bad = set(calibration) - set(filt.measured)
        if bad:
            raise EstimationError(f"calibration names unmeasured channels {sorted(bad)}; measured {list(filt.measured)}")
        c = np.array([float(calibration.get(nm, filt.calibration[i])) for i, nm in enumerate(filt.measured)])
    else:
        c = np.atleast_1d(np.asarray(calibration, dtype=float))
        if c.shape != (p,):
            raise EstimationError(f"calibration must have {p} entries, got shape {c.shape}")
    if not np.all(np.isfinite(c)):
        raise EstimationError(f"calibration must be finite, got {c.tolist()}")
    Vt = filt.V if V_true is None else np.asarray(V_true, dtype=float)
    if Vt.ndim == 1:
        Vt = np.diag(Vt)
    if Vt.shape != (p, p):
        raise EstimationError(f"V_true must be ({p}, {p}), got {Vt.shape}")
    Ht = truth.output_rows(filt.measured)  # what the sensors see: c · (y + v)
    return truth, names, c, Vt, Ht


def _result(truth, filt_model, names, joint):
    n_t = truth.n_states
    E = np.hstack([truth.output_rows(names), -filt_model.output_rows(names)])
    ec = E @ joint @ E.T
    Xt = joint[:n_t, :n_t]
    Ct = truth.output_rows(names)
    tv = np.diag(Ct @ Xt @ Ct.T)
    return SensitivityResult(outputs=names, joint=joint, error_cov=ec,
                             error_rms={nm: float(np.sqrt(max(v, 0.0))) for nm, v in zip(names, np.diag(ec))},
                             truth_rms={nm: float(np.sqrt(max(v, 0.0))) for nm, v in zip(names, tv)})


def filter_sensitivity(filt: ContinuousFilter, *, truth: StateSpace | None = None,
                       outputs: Sequence[str] | None = None, calibration=None, V_true=None,
                       calibration_scales_noise: bool = True) -> SensitivityResult:
    """Stationary error of a continuous filter (designed on ``filt.model``) run against ``truth``.

    The sensors deliver z = c ⊙ (H_t x_t + v) (the report's calibration factor c is the ratio
    of the measurement fed to the filter over the actual one; ``calibration_scales_noise=False``
    gives z = c ⊙ H_t x_t + v instead). Augmented system (x_t, x̂):

        d/dt [x_t; x̂] = [[A_t, 0], [K D H_t, A_f − K H_f]] [x_t; x̂] + [[G_t, 0], [0, K D_v]] [w; v]

    and its stationary covariance solves one Lyapunov equation.

    Parameters
    ----------
    filt : ContinuousFilter
    truth : StateSpace, optional (default: the design model). Must measure the same output names.
    outputs : outputs whose error is reported (default all of the filter model's).
    calibration : (p,) or {channel: c}: actual sensor gains (default: as the filter assumes).
    V_true : (p, p) or (p,): actual noise intensity, SI (default: the filter's V).
    """
    if not isinstance(filt, ContinuousFilter):
        raise EstimationError(f"filt must be a ContinuousFilter, got {type(filt).__name__}")
    truth, names, c, Vt, Ht = _sensitivity_inputs(filt, truth, outputs, calibration, V_true)
    n_t, n_f = truth.n_states, filt.model.n_states
    D = np.diag(c)
    Dv = D if calibration_scales_noise else np.eye(len(c))
    K = filt.K
    Aa = np.block([[truth.A, np.zeros((n_t, n_f))], [K @ D @ Ht, filt.A_filter]])
    Ga = np.block([[truth.G, np.zeros((n_t, len(c)))], [np.zeros((n_f, truth.G.shape[1])), K @ Dv]])
    Wa = sla.block_diag(truth.W, Vt)
    if np.max(np.linalg.eigvals(Aa).real) >= 0:
        raise EstimationError("the augmented (truth, filter) system is unstable; no stationary error exists")
    joint = sla.solve_continuous_lyapunov(Aa, -(Ga @ Wa @ Ga.T))
    return _result(truth, filt.model, names, 0.5 * (joint + joint.T))


def discrete_filter_sensitivity(filt: DiscreteFilter, *, truth: StateSpace | None = None,
                                outputs: Sequence[str] | None = None, calibration=None, V_true=None,
                                calibration_scales_noise: bool = True) -> SensitivityResult:
    """As :func:`filter_sensitivity` for a sampled steady-gain filter (posterior error, after the update).

    x_t,k = Φ_t x_t,k−1 + w_k; z_k = D (H_t x_t,k + v_k), Cov v_k = V_true/dt;
    x̂_k = F x̂_{k−1} + K z_k with F = (I − K H_f) Φ_f. Discrete Lyapunov of the augmented system.
    """
    if not isinstance(filt, DiscreteFilter):
        raise EstimationError(f"filt must be a DiscreteFilter, got {type(filt).__name__}")
    truth, names, c, Vt, Ht = _sensitivity_inputs(filt, truth, outputs, calibration, V_true)
    n_t, n_f = truth.n_states, filt.model.n_states
    D = np.diag(c)
    Dv = D if calibration_scales_noise else np.eye(len(c))
    Phi_t, Qd_t = truth.discretize(filt.dt)
    K = filt.K
    KDH = K @ D @ Ht
    Aa = np.block([[Phi_t, np.zeros((n_t, n_f))], [KDH @ Phi_t, filt.F]])
    Gw = np.vstack([np.eye(n_t), KDH])
    Gv = np.vstack([np.zeros((n_t, len(c))), K @ Dv])
    Qa = Gw @ Qd_t @ Gw.T + Gv @ (Vt / filt.dt) @ Gv.T
    if np.max(np.abs(np.linalg.eigvals(Aa))) >= 1.0:
        raise EstimationError("the augmented (truth, filter) system is unstable; no stationary error exists")
    joint = sla.solve_discrete_lyapunov(Aa, Qa)
    return _result(truth, filt.model, names, 0.5 * (joint + joint.T))
