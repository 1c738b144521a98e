"""The linear time-invariant stochastic model that every shipcast filter works on.

    ẋ = A x + G w,    E[w(t) w(s)ᵀ] = W δ(t − s)        (report eq 75a)
    y = C x                                                (eq 75b, without noise)

States and outputs carry names (``"heave"``, ``"sea.eta"``, ``"heave.vel"`` …),
so nobody indexes an anonymous column.  Everything is SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla

from ..units import check_number

__all__ = ["StateSpace", "ModelError", "van_loan"]


class ModelError(ValueError):
    """An inconsistent or unusable state-space model."""


def _as_matrix(name: str, value, shape: tuple[int | None, int | None]) -> np.ndarray:
    arr = np.array(value, dtype=float, copy=True)
    if arr.ndim != 2:
        raise ModelError(f"{name} must be a 2-D matrix, got shape {arr.shape}")
    for axis, want in enumerate(shape):
        if want is not None and arr.shape[axis] != want:
            raise ModelError(f"{name} has shape {arr.shape}, expected {shape} (None = any)")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ModelError(f"{name} has a non-finite entry at {tuple(int(i) for i in bad)}: {arr[tuple(bad)]}")
    arr.setflags(write=False)
    return arr


def van_loan(A: np.ndarray, Qc: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of ẋ = A x + noise of intensity ``Qc`` (= G W Gᵀ) over ``dt`` s.

    Returns ``(Phi, Qd)`` with Φ = e^{AΔt} and Qd = ∫₀^Δt e^{As} Qc e^{Aᵀs} ds, computed
    with Van Loan's block-matrix exponential (one ``scipy.linalg.expm`` call).
    """
    check_number(dt, name="dt", kind="positive", unit="s", error=ModelError)
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = Qc
    M[n:, n:] = A.T
    E = sla.expm(M * dt)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    Qd = 0.5 * (Qd + Qd.T)
    return Phi, Qd


@dataclass(frozen=True, eq=False)
class StateSpace:
    """A named, frozen LTI model driven by white noise.

    Parameters
    ----------
    A : (n, n) array
        System matrix, 1/s.
    G : (n, q) array
        Noise input matrix.
    W : (q, q) array
        Intensity of the continuous white noise ``w`` (two-sided spectral density).
    C : (p, n) array
        Output matrix; the outputs are noise-free linear functions of the state.
    state_names, output_names : sequences of str
        One unique name per state / output.
    output_units : sequence of str, optional
        SI unit of each output (``"m"``, ``"rad"``, ``"m/s^2"`` …), for display.
    group : str
        Which model this is (``"heave-pitch"`` …).
    blocks : mapping of str to slice
        Named contiguous state blocks (``"sea"``, ``"force"``, ``"ship"``).
    meta : mapping
        Design parameters the model was built from (SI), for records.
    """

    A: np.ndarray
    G: np.ndarray
    W: np.ndarray
    C: np.ndarray
    state_names: tuple[str, ...]
    output_names: tuple[str, ...]
    output_units: tuple[str, ...] = ()
    group: str = ""
    blocks: Mapping[str, slice] = field(default_factory=dict)
    meta: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self):
        A = _as_matrix("A", self.A, (None, None))
        n = A.shape[0]
        if A.shape[1] != n:
            raise ModelError(f"A must be square, got shape {A.shape}")
        G = _as_matrix("G", self.G, (n, None))
        W = _as_matrix("W", self.W, (G.shape[1], G.shape[1]))
        C = _as_matrix("C", self.C, (None, n))
        if not np.allclose(W, W.T, rtol=1e-12, atol=0):
            raise ModelError("W (noise intensity) must be symmetric")
        if np.linalg.eigvalsh(W).min() < -1e-12 * max(1.0, abs(W).max()):
            raise ModelError(f"W (noise intensity) must be positive semi-definite, eigenvalues {np.linalg.eigvalsh(W)}")
        sn = tuple(self.state_names)
        on = tuple(self.output_names)
        if len(sn) != n:
            raise ModelError(f"state_names has {len(sn)} names for {n} states")
        if len(on) != C.shape[0]:
            raise ModelError(f"output_names has {len(on)} names for {C.shape[0]} outputs")
        for label, names in (("state", sn), ("output", on)):
            if len(set(names)) != len(names):
                dup = sorted({x for x in names if names.count(x) > 1})
                raise ModelError(f"duplicate {label} names: {dup}")
        ou = tuple(self.output_units) if self.output_units else ("",) * len(on)
        if len(ou) != len(on):
            raise ModelError(f"output_units has {len(ou)} entries for {len(on)} outputs")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "G", G)
        object.__setattr__(self, "W", W)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "state_names", sn)
        object.__setattr__(self, "output_names", on)
        object.__setattr__(self, "output_units", ou)
        object.__setattr__(self, "blocks", MappingProxyType(dict(self.blocks)))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    # ------------------------------------------------------------------ sizes and names
    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_outputs(self) -> int:
        return self.C.shape[0]

    def state_index(self, name: str) -> int:
        try:
            return self.state_names.index(name)
        except ValueError:
            raise KeyError(f"no state named {name!r}; states: {', '.join(self.state_names)}") from None

    def output_index(self, name: str) -> int:
        try:
            return self.output_names.index(name)
        except ValueError:
            raise KeyError(f"no output named {name!r}; outputs: {', '.join(self.output_names)}") from None

    def output_rows(self, names: Sequence[str]) -> np.ndarray:
        """The (len(names), n) rows of C for the named outputs."""
        return self.C[[self.output_index(nm) for nm in names]]

    def with_outputs(self, C_extra, names: Sequence[str], units: Sequence[str] | None = None) -> "StateSpace":
        """A copy with extra output rows appended (e.g. a deck point)."""
        C_extra = np.atleast_2d(np.asarray(C_extra, dtype=float))
        units = tuple(units) if units is not None else ("",) * len(names)
        return replace(self, C=np.vstack([self.C, C_extra]), output_names=self.output_names + tuple(names),
                       output_units=self.output_units + units)

    def select_outputs(self, names: Sequence[str]) -> "StateSpace":
        """A copy whose outputs are only ``names``, in that order."""
        idx = [self.output_index(nm) for nm in names]
        return replace(self, C=self.C[idx], output_names=tuple(names),
                       output_units=tuple(self.output_units[i] for i in idx))

    # ------------------------------------------------------------------ analysis
    @property
    def Qc(self) -> np.ndarray:
        """Process-noise intensity in state space, G W Gᵀ (n, n)."""
        return self.G @ self.W @ self.G.T

    def poles(self) -> np.ndarray:
        """Eigenvalues of A, sorted by imaginary part then real part (1/s)."""
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.real, -np.abs(ev.imag)))]

    def is_stable(self) -> bool:
        return bool(np.all(np.linalg.eigvals(self.A).real < 0))

    def stationary_covariance(self) -> np.ndarray:
        """X solving A X + X Aᵀ + G W Gᵀ = 0 (n, n): the stationary state covariance."""
        if not self.is_stable():
            raise ModelError(f"{self.group or 'model'} is not stable; max Re(pole) = {self.poles().real.max():.3g}")
        # Balance first (diagonal similarity, exact in floating point: powers of 2): the ship
        # models mix states of very different scales, and Bartels-Stewart on the raw A can lose
        # several digits (seen on the five-DOF model before its force states were normalised).
        _, (sc, _) = sla.matrix_balance(self.A, permute=False, separate=True)
        Ab = self.A / sc[:, None] * sc[None, :]
        Qb = self.Qc / sc[:, None] / sc[None, :]
        Xb = sla.solve_continuous_lyapunov(Ab, -Qb)
        X = sc[:, None] * Xb * sc[None, :]
        return 0.5 * (X + X.T)

    def output_covariance(self, X: np.ndarray | None = None) -> np.ndarray:
        X = self.stationary_covariance() if X is None else X
        return self.C @ X @ self.C.T

    def rms(self) -> dict[str, float]:
        """Stationary RMS of every output, SI units."""
        Y = self.output_covariance()
        return {nm: float(np.sqrt(max(Y[i, i], 0.0))) for i, nm in enumerate(self.output_names)}

    def freq_response(self, omega, *, B: np.ndarray | None = None, C: np.ndarray | None = None) -> np.ndarray:
        """C (iωI − A)⁻¹ B at the angular frequencies ``omega`` (rad/s).

        ``B`` defaults to G (response to the driving noise), ``C`` to the model's outputs.
        Returns an array of shape (len(omega), p, q), complex.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        B = self.G if B is None else np.atleast_2d(B)
        C = self.C if C is None else np.atleast_2d(C)
        # eigen-decomposition once, then every frequency is a diagonal solve: exact to
        # rounding for the diagonalisable models here, and O(n²) per frequency.
        ev, V = np.linalg.eig(self.A)
        cond = np.linalg.cond(V)
        if cond < 1e8:
            Vinv_B = np.linalg.solve(V, B.astype(complex))
            CV = C @ V
            return np.einsum("pk,wk,kq->wpq", CV, 1.0 / (1j * w[:, None] - ev[None, :]), Vinv_B)
        n = self.n_states
        out = np.empty((w.size, C.shape[0], B.shape[1]), dtype=complex)
        for i, wi in enumerate(w):
            out[i] = C @ np.linalg.solve(1j * wi * np.eye(n) - self.A, B)
        return out

    def discretize(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact zero-order discretisation: (Φ, Qd) = (e^{AΔt}, Van Loan noise covariance)."""
        return van_loan(self.A, self.Qc, float(dt))

    def summary(self) -> str:
        lines = [f"{self.group or 'model'}: {self.n_states} states, {self.n_outputs} outputs"]
        for k, v in self.meta.items():
            lines.append(f"  {k} = {v}")
        return "\n".join(lines)
