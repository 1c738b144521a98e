"""Exciting forces and wave elevation of a truth run, precomputed before stepping.

Every fidelity level produces an :class:`Excitation`: the generalised exciting force on the
six free-joint DOFs (surge, sway, heave, roll, pitch, yaw; surge is always 0) at every
physics step, and the wave elevation η at the origin.  The stepping loop only indexes
these arrays, so its cost does not depend on the number of wave components.

* :func:`model_consistent_excitation` — ``shipcast.models.excitation_model`` (the report's
  shaping filter and force filters) driven by seeded white noise, discretised exactly
  (Van Loan, ``StateSpace.discretize``), started in its stationary distribution.
* :func:`regular_excitation` — one regular wave: for model-consistent runs the steady-state
  response of the same filters, H_F/η(iωe) = H_F/w / H_η/w; for report physics the force
  transfer function at the wave (or encounter) frequency.
* :func:`component_excitation` — the report-physics and realistic-sea seas: ≥ 200
  random-phase components (:mod:`shipcast.sea.realisation`), forces from
  ``shipcast.models.force_rao`` per component (eqs 13, 18, 19); while the ship turns (a
  ``SeaChange`` with a heading) :func:`turning_series` integrates each component's encounter phase
  and follows its force transfer function with the relative heading.  The hull's own coefficients
  stay those of the initial heading (the simulator builds them once).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Callable, Iterator, Mapping

import numpy as np

from ...models import SIX_DOF
from ...linear.recurrence import linear_recurrence
from ...sea.realisation import ComponentSea, component_series, random_phase_components
from ..config import Fidelity, TruthConfig, TruthConfigError

__all__ = ["Excitation", "build_excitation", "model_consistent_excitation", "regular_excitation",
           "component_excitation", "group_force_rao"]

LOG = logging.getLogger(__name__)
G = 9.80665


@dataclass(frozen=True)
class Excitation:
    """Precomputed excitation: ``forces`` (n, 6) N / N·m in free-joint DOF order, ``eta`` (n,) m.

    ``xi0``, ``v0`` (6,): the hull's initial positions and velocities that belong with this
    excitation (model-consistent runs start the ship in the joint stationary distribution of
    the model; None = start from rest).
    """

    forces: np.ndarray | None
    eta: np.ndarray | None
    meta: Mapping[str, object] = field(default_factory=dict)
    xi0: np.ndarray | None = None
    v0: np.ndarray | None = None
    #: lazy excitations (``build_excitation(..., lazy=True)``): ``blocks(chunk)`` yields (forces (c, 6),
    #: eta (c,)) for consecutive blocks of ``chunk`` steps, once; ``forces``/``eta`` are then None
    blocks: Callable[[int], Iterator[tuple[np.ndarray, np.ndarray]]] | None = None
    n_steps: int = 0
    #: the wave components of a component sea (wind sea, swell), for pictures of the sea; () otherwise
    components: tuple[ComponentSea, ...] = ()

    def iter_blocks(self, chunk: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """(forces (c, 6), eta (c,)) for consecutive blocks of ``chunk`` physics steps (the last may be shorter).

        A lazy excitation computes each block when it is asked for (memory of one block, not of the run)
        and can be iterated once; an eager one slices its arrays."""
        if self.blocks is not None:
            yield from self.blocks(chunk)
            return
        n = self.forces.shape[0]
        for k0 in range(0, n, chunk):
            yield self.forces[k0:k0 + chunk], self.eta[k0:k0 + chunk]


def _dd963_g() -> float:
    from ...hydro.dd963 import load_dd963
    return load_dd963().g


def _force_dofs(group: str) -> tuple[str, ...]:
    return {"heave-pitch": ("heave", "pitch"), "sway-roll-yaw": ("sway", "roll", "yaw"),
            "five-dof": ("sway", "heave", "roll", "pitch", "yaw")}[group]


def _embed(group: str, F: np.ndarray) -> np.ndarray:
    out = np.zeros((F.shape[0], 6))
    for j, dof in enumerate(_force_dofs(group)):
        out[:, SIX_DOF.index(dof)] = F[:, j]
    return out


def model_consistent_excitation(config: TruthConfig, rng: np.random.Generator, *, lazy: bool = False) -> Excitation:
    """The report's sea and force filters driven by white noise, exact discretisation at ``config.dt``.

    The initial state is drawn from the stationary distribution of the *full* model (sea,
    force filters and ship): the filter states start where the excitation model's do, and
    the hull starts at the positions and velocities that belong with them.  Why: the sway
    and yaw equations have no restoring, so the truth (the second-order 6-DOF form) keeps
    the invariant (M+A)ẋ + Bx − ∫F of its initial condition for ever, and the report's
    4-state form fixes it to 0 through its ∫F force states.  A hull started at rest
    against a stationary ∫F(0) carries a step of −∫F(0) in the integrated lateral forces,
    which rings out through the slow sway–yaw pole pair (−0.020 ± 0.060j rad/s at the nominal
    condition, time constant 50 s) with an amplitude of many sway RMS, and roll
    (ζ ≈ 0.02) needs ~100 s as well.  Starting stationary removes that transient exactly
    (notes/validation_truth.md, "sway and yaw RMS").
    """
    from ...models import build_model, excitation_model

    sea = config.sea
    kw = {} if sea.sea_variant is None else {"sea_variant": sea.sea_variant}
    if config.group == "sway-roll-yaw" and "sea_variant" not in kw:
        kw["sea_variant"] = "listing"  # excitation_model's default for this group; keep the two identical
    exc = excitation_model(config.group, speed=config.speed, heading=config.heading, hs=sea.hs, wm=sea.wm, **kw)
    full = build_model(config.group, speed=config.speed, heading=config.heading, hs=sea.hs, wm=sea.wm, **kw)
    Phi, Qd = exc.discretize(config.dt)
    n, nx = config.n_steps, exc.n_states
    L = _psd_factor(Qd)
    x_full = _psd_factor(full.stationary_covariance()) @ rng.standard_normal(full.n_states)
    idx = [full.state_index(name) for name in exc.state_names]
    x = x_full[idx]
    xi0, v0 = np.zeros(6), np.zeros(6)
    for dof in config.dofs:
        i = SIX_DOF.index(dof)
        xi0[i] = full.output_rows([dof])[0] @ x_full
        v0[i] = full.output_rows([f"{dof}.vel"])[0] @ x_full
    meta = {"source": "excitation_model", "model_meta": dict(exc.meta), "n_filter_states": nx,
            "start": "stationary (full model)"}
    Cf = exc.output_rows([f"F.{d}" for d in _force_dofs(config.group)])
    ce = exc.output_rows(["eta"])[0]
    if lazy:
        def blocks(chunk: int):
            # the same white-noise stream drawn block by block (numpy fills rows in order, so the draws are
            # those of one (n, nx) draw) and the same recurrence restarted at each block's first state
            x_cur = x
            for k0 in range(0, n, chunk):
                c = min(chunk, n - k0)
                nz = rng.standard_normal((c, nx))
                xs = np.empty((c, nx))
                xs[0] = x_cur
                if c > 1:
                    xs[1:] = linear_recurrence(F=Phi, B=L, u=nz[:c - 1], x_init=x_cur, block=32)
                x_cur = Phi @ xs[-1] + L @ nz[c - 1]
                yield _embed(config.group, xs @ Cf.T), xs @ ce

        return Excitation(forces=None, eta=None, meta=meta, xi0=xi0, v0=v0, blocks=blocks, n_steps=n)
    noise = rng.standard_normal((n, nx))
    # x_{k+1} = Φ x_k + L ν_k (ν_k the k-th row of ``noise``), xs[0] = x.  Solved by the project's
    # block recurrence (block-Toeplitz products; no eigenvectors, which a defective Φ — the cascaded
    # sea sections share one pole — would make ill-conditioned) instead of a Python loop per step:
    # 3.45 -> 0.48 µs per step (sway-roll-yaw, 12 states, block 32), equal to the loop to 6e-15
    # relative over 60 000 steps (measured; tests/test_truth_fast_paths.py checks it).
    xs = np.empty((n, nx))
    xs[0] = x
    if n > 1:
        xs[1:] = linear_recurrence(F=Phi, B=L, u=noise[:n - 1], x_init=x, block=32)
    F = xs @ Cf.T
    eta = xs @ ce
    return Excitation(forces=_embed(config.group, F), eta=eta, meta=meta, xi0=xi0, v0=v0, n_steps=n)


def _psd_factor(S: np.ndarray) -> np.ndarray:
    """L with L Lᵀ = S for a symmetric PSD S (eigen-factor; Cholesky fails on the singular Qd of a chain)."""
    w, V = np.linalg.eigh(0.5 * (S + S.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


def group_force_rao(config: TruthConfig, omega, heading) -> np.ndarray:
    """Force transfer functions (K, ndof) per unit amplitude at ``omega`` (rad/s), one heading (rad) per entry.

    Lateral forces of components within 1° of head/following seas are 0 (they scale with
    sin φ and the report's filters degenerate there).
    """
    from ...models import force_rao

    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    heading = np.broadcast_to(np.asarray(heading, dtype=float), omega.shape)
    dofs = _force_dofs(config.group)
    out = np.zeros((omega.size, len(dofs)), dtype=complex)
    lateral = [j for j, d in enumerate(dofs) if d in ("sway", "roll", "yaw")]
    vertical = [j for j, d in enumerate(dofs) if d in ("heave", "pitch")]
    for h in np.unique(heading):
        sel = heading == h
        small_sin = abs(math.sin(h)) < math.sin(math.radians(1.0))
        if lateral and small_sin:
            if vertical:
                out[np.ix_(sel, vertical)] = force_rao("heave-pitch", omega[sel], speed=config.speed, heading=float(h),
                                                       wm=config.sea.wm)
            continue
        out[sel] = force_rao(config.group, omega[sel], speed=config.speed, heading=float(h), wm=config.sea.wm)
    return out


def regular_excitation(config: TruthConfig) -> Excitation:
    """One regular wave of amplitude ``sea.amplitude`` and wave frequency ``sea.omega``, phase 0 at t = 0."""
    sea = config.sea
    t = config.dt * np.arange(config.n_steps)
    g = _dd963_g()
    we = sea.omega + sea.omega**2 * config.speed * math.cos(config.heading) / g  # eq (12)
    if config.fidelity is Fidelity.MODEL_CONSISTENT:
        from ...models import excitation_model

        kw = {} if sea.sea_variant is None else {"sea_variant": sea.sea_variant}
        exc = excitation_model(config.group, speed=config.speed, heading=config.heading, hs=sea.hs, wm=sea.wm, **kw)
        Hw = exc.freq_response([abs(we)])[0, :, 0]
        H = Hw / Hw[exc.output_index("eta")]
        H = np.array([H[exc.output_index(f"F.{d}")] for d in _force_dofs(config.group)])
        if we < 0:
            H = H.conj()
    else:
        w_eval = sea.omega if config.physics.force_at_wave_frequency else we
        H = group_force_rao(config, [w_eval], config.heading)[0]
    ph = np.exp(1j * we * t)
    F = (sea.amplitude * ph[:, None] * H[None, :]).real
    return Excitation(forces=_embed(config.group, F), eta=sea.amplitude * ph.real,
                      meta={"source": "regular", "omega": sea.omega, "omega_e": we, "force_transfer": H})


def _wind_spectrum(config: TruthConfig, hs: float, wm: float):
    from ...sea import spectra

    sea = config.sea
    if sea.spectrum == "jonswap":
        return lambda w: spectra.jonswap(w, hs=hs, wp=wm, gamma=sea.gamma)
    return lambda w: spectra.bretschneider(w, hs=hs, wm=wm)


def _model_sea_components(config: TruthConfig, rng: np.random.Generator) -> ComponentSea:
    """Components of the model's rational encounter spectrum (eq 43), drawn in encounter frequency."""
    from ...models import excitation_model
    from ...sea.encounter import wave_frequencies

    sea = config.sea
    kw = {} if sea.sea_variant is None else {"sea_variant": sea.sea_variant}
    exc = excitation_model(config.group, speed=config.speed, heading=config.heading, hs=sea.hs, wm=sea.wm, **kw)
    ie = exc.output_index("eta")

    def S_e(we):  # one-sided spectrum of the model's η: |H(iω)|² W / π
        H = exc.freq_response(we)[:, ie, :]
        return np.real(np.einsum("wq,qr,wr->w", H, exc.W, H.conj())) / math.pi

    grid = np.linspace(0.02, 6.0, 3000)
    wp = float(grid[np.argmax(S_e(grid))])
    n = sea.n_components
    comp = random_phase_components(spectrum=S_e, omega_min=0.15 * wp, omega_max=5.0 * wp, n_components=n,
                                   speed=0.0, heading=config.heading, rng=rng)
    we = comp.omega  # drawn directly in encounter frequency (speed 0 above keeps ωe = ω)
    branches = wave_frequencies(we, speed=config.speed, heading=config.heading, g=_dd963_g())
    w = branches[0][0]
    if len(branches) > 1:  # following seas: the rising branch where it exists, else the overtaken one
        w = np.where(np.isfinite(w), w, branches[-1][0])
    return ComponentSea(omega=w, d_omega=comp.d_omega, amplitude=comp.amplitude, phase=comp.phase,
                        heading=comp.heading, omega_e=we)


def _band(config: TruthConfig) -> tuple[float, float]:
    sea = config.sea
    wms = [sea.wm] + [c.wm for c in sea.changes] + ([sea.swell_wm] if sea.swell_wm else [])
    lo = sea.omega_min if sea.omega_min is not None else 0.4 * min(wms)
    hi = sea.omega_max if sea.omega_max is not None else 6.0 * max(wms)
    return lo, hi


def component_excitation(config: TruthConfig, rng: np.random.Generator, *, lazy: bool = False) -> Excitation:
    """Random-phase component sea and forces for report-physics and realistic-sea runs.

    ``lazy``: the series are summed block by block when the stepping loop asks for them (see
    :meth:`Excitation.iter_blocks`), so the memory is that of one block, not of the whole record."""
    sea, ph = config.sea, config.physics
    g = _dd963_g()
    t = None if lazy else config.dt * np.arange(config.n_steps)
    spreading = sea.spreading_s if config.fidelity is Fidelity.REALISTIC_SEA else None
    parts: list[tuple[ComponentSea, object]] = []  # (components, amplitude_scale or None)
    if not ph.exact_spectrum:
        if sea.spectrum != "bretschneider" or spreading is not None:
            raise TruthConfigError("physics.exact_spectrum = false draws from the model's rational Bretschneider fit; "
                                   "it needs sea.spectrum 'bretschneider' and a long-crested sea")
        parts.append((_model_sea_components(config, rng), None))
    else:
        lo, hi = _band(config)
        wind = random_phase_components(spectrum=_wind_spectrum(config, sea.hs, sea.wm), omega_min=lo, omega_max=hi,
                                       n_components=sea.n_components, speed=config.speed, heading=config.heading,
                                       rng=rng, spreading_s=spreading, g=g)
        scale = None
        if sea.changes:
            w_k, dw_k = wind.omega, wind.d_omega
            base = np.where(wind.amplitude > 0, wind.amplitude, 1.0)

            def scale(tb, w_k=w_k, dw_k=dw_k, base=base, knot=1.0):
                # amplitudes a_k(t) = sqrt(2 S(ω_k; Hs(t), ωm(t)) Δω) at 1-s knots, linear in between:
                # a few spectrum evaluations per block instead of one per time step
                k0 = math.floor(tb[0] / knot)
                tk = knot * np.arange(k0, math.floor(tb[-1] / knot) + 2)
                hs_k, wm_k = sea.state_at(tk)
                Ak = np.stack([np.sqrt(2.0 * _wind_spectrum(config, h, w)(w_k) * dw_k) / base
                               for h, w in zip(hs_k, wm_k)])
                pos = tb / knot - k0
                i = np.minimum(pos.astype(int), len(tk) - 2)
                f = (pos - i)[:, None]
                return Ak[i] * (1.0 - f) + Ak[i + 1] * f
        parts.append((wind, scale))
        if sea.spectrum == "two-peak":
            from ...sea import spectra
            sh = config.heading if sea.swell_heading is None else sea.swell_heading
            swell = random_phase_components(
                spectrum=lambda w: spectra.jonswap(w, hs=sea.swell_hs, wp=sea.swell_wm, gamma=sea.swell_gamma),
                omega_min=lo, omega_max=hi, n_components=sea.n_components, speed=config.speed, heading=sh, rng=rng,
                g=g)
            parts.append((swell, None))
    nf = len(_force_dofs(config.group))
    xi0, v0 = np.zeros(6), np.zeros(6)
    if sea.turns and not (ph.exact_spectrum and ph.force_at_wave_frequency):
        raise TruthConfigError("sea.changes with a heading (a ship turn) need physics.exact_spectrum and "
                               "physics.force_at_wave_frequency: the model's encounter-frequency forms have no turn")
    series = []  # (omega_e, coefficients, scale, components) per part
    for comp, scale in parts:
        w_eval = comp.omega if ph.force_at_wave_frequency else comp.omega_e
        H = group_force_rao(config, w_eval, comp.heading)
        c = comp.amplitude * np.exp(1j * comp.phase)
        coef = np.column_stack([c, c[:, None] * H])
        series.append((comp.omega_e, coef, scale, comp))
        s0 = np.ones(comp.n) if scale is None else np.asarray(scale(np.zeros(1)))[0]
        x, v = linear_steady_state(config, comp.omega_e, coef[:, 1:] * s0[:, None])
        xi0 += x
        v0 += v

    def evaluate(tb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F = np.zeros((tb.size, nf))
        eta = np.zeros(tb.size)
        for w_e, coef, scale, comp in series:
            if sea.turns:  # the ship turns: phases integrated over the turn, transfer functions follow it
                e_k, F_k = turning_series(config, comp, tb, scale, g)
                eta += e_k
                F += F_k
                continue
            out = component_series(tb, omega_e=w_e, coefficients=coef, amplitude_scale=scale)
            eta += out[:, 0]
            F += out[:, 1:]
        return F, eta
    meta = {"source": "components", "n_components": int(sum(p[0].n for p in parts)),
            "variance_eta": float(sum(p[0].variance() for p in parts)), "band": _band(config),
            "exact_spectrum": ph.exact_spectrum, "force_at_wave_frequency": ph.force_at_wave_frequency,
            "short_crested": spreading is not None}
    meta["start"] = "linear steady state of the components"
    n = config.n_steps
    if lazy:
        def blocks(chunk: int):
            for k0 in range(0, n, chunk):
                F, eta = evaluate(config.dt * np.arange(k0, min(n, k0 + chunk)))
                yield _embed(config.group, F), eta

        return Excitation(forces=None, eta=None, meta=meta, xi0=xi0, v0=v0, blocks=blocks, n_steps=n,
                          components=tuple(p[0] for p in parts))
    F, eta = evaluate(t)
    return Excitation(forces=_embed(config.group, F), eta=eta, meta=meta, xi0=xi0, v0=v0, n_steps=n,
                      components=tuple(p[0] for p in parts))


def _turn_integral(config: TruthConfig, beta: np.ndarray, t: np.ndarray) -> np.ndarray:
    """∫₀ᵗ cos(β_k + Δ(s)) ds (len(t), K) for the piecewise-linear turn Δ(t) = φ(t) − φ(0) (rad).

    Exact on each linear piece: (sin(β + Δ(t)) − sin(β + Δ_i))/Δ' on a ramp, cos(β + Δ_i)(t − T_i)
    where Δ is constant."""
    sea = config.sea
    knots = sorted({0.0, float(t[-1]) + 1.0, *[c.t_start for c in sea.changes], *[c.t_end for c in sea.changes]})
    T = np.array([k for k in knots if k <= float(t[-1]) + 1.0])
    # Δ is linear on each piece [T_i, T_{i+1}) and right-continuous (a step acts at t >= t_start): its
    # value at T_i and its slope from the piece's midpoint, so a step between pieces is kept exact
    d0 = sea.heading_at(T[:-1], config.heading) - config.heading
    mid = sea.heading_at(0.5 * (T[:-1] + T[1:]), config.heading) - config.heading
    d1 = d0 + 2.0 * (mid - d0)  # the left limit at T_{i+1}
    I_knot = np.zeros((T.size, beta.size))
    for i in range(T.size - 1):
        I_knot[i + 1] = I_knot[i] + _piece(beta, d0[i], d1[i], T[i], T[i + 1], T[i + 1])
    seg = np.clip(np.searchsorted(T, t, side="right") - 1, 0, T.size - 2)
    out = np.empty((t.size, beta.size))
    for i in np.unique(seg):
        sel = seg == i
        out[sel] = I_knot[i] + _piece(beta, d0[i], d1[i], T[i], T[i + 1], t[sel][:, None])
    return out


def _piece(beta, d0, d1, t0, t1, t):
    """∫_{t0}^{t} cos(β + Δ(s)) ds on one linear piece of Δ from d0 at t0 to d1 at t1."""
    b = (d1 - d0) / (t1 - t0) if t1 > t0 else 0.0
    if abs(b) < 1e-12:
        return np.cos(beta + d0) * (t - t0)
    return (np.sin(beta + d0 + b * (t - t0)) - np.sin(beta + d0)) / b


def turning_series(config: TruthConfig, comp: ComponentSea, t: np.ndarray, scale, g: float,
                   block: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """η (n,) and the group's forces (n, ndof) of a component sea while the ship turns.

    Each component's relative heading is β_k(t) = β_k + Δ(t), Δ the turn (``SeaConfig.heading_at``),
    so its encounter phase is ψ_k(t) = ω_k t + (ω_k² U/g) ∫₀ᵗ cos β_k(s) ds + ε_k (eq 12 integrated,
    exact for the piecewise-linear turn), and its force transfer function (eq 13, at the wave
    frequency) follows β_k(t): evaluated on a 1° heading grid and interpolated, held over each block
    of ``block`` steps (1 s at dt = 0.01 s; a turn of a few degrees per minute moves it by < 0.1°).
    ``scale`` is the changing sea state's amplitude factor (as :func:`component_series` takes it).
    """
    n, K = t.size, comp.n
    dofs = _force_dofs(config.group)
    D_all = config.sea.heading_at(t, config.heading) - config.heading
    step = math.radians(1.0)
    lo = float(comp.heading.min() + D_all.min()) - step
    hi = float(comp.heading.max() + D_all.max()) + step
    grid = np.arange(lo, hi + step, step)
    H_grid = np.stack([group_force_rao(config, comp.omega, h) for h in grid])  # (n_g, K, ndof)
    kk = np.arange(K)
    eta = np.empty(n)
    F = np.empty((n, len(dofs)))
    cU = comp.omega**2 * config.speed / g
    for i0 in range(0, n, block):
        i1 = min(i0 + block, n)
        tb = t[i0:i1]
        I = _turn_integral(config, comp.heading, tb)
        psi = comp.omega[None, :] * tb[:, None] + cU[None, :] * I + comp.phase[None, :]
        A = np.broadcast_to(comp.amplitude, psi.shape) if scale is None else comp.amplitude * np.asarray(scale(tb))
        pos = (comp.heading + D_all[(i0 + i1) // 2] - lo) / step
        j = np.clip(pos.astype(int), 0, grid.size - 2)
        f = (pos - j)[:, None]
        H = H_grid[j, kk] * (1.0 - f) + H_grid[j + 1, kk] * f  # (K, ndof)
        ac, as_ = A * np.cos(psi), A * np.sin(psi)
        eta[i0:i1] = ac.sum(axis=1)
        F[i0:i1] = ac @ H.real - as_ @ H.imag
    return eta, F


def linear_steady_state(config: TruthConfig, omega_e: np.ndarray, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities at t = 0 (6,) of the linear ship's steady response to the components.

    ``omega_e`` (K,) signed encounter frequencies, ``forces`` (K, ndof) complex force amplitudes
    at t = 0 in the group's force order; the response of component k is
    X_k = (C + iωe B − ωe² (M + A))⁻¹ F_k with the model's coefficients (linear roll damping
    B44·FBV).  Why: a hull started at rest carries, for ever, the invariant (M+A)ẋ + Bx − ∫F of
    the start in sway and yaw (no restoring), i.e. a constant offset of many RMS (13 σ in sway
    at the nominal condition), plus a slowly ringing transient.  Starting on the linear steady
    state makes the linear truth stationary from t = 0; the nonlinear truth starts within
    its (small) nonlinear correction.  Components with |ωe| < 1e-3 rad/s (a following-sea
    component the ship rides with; its response has no steady state without restoring) are
    left out of the start.
    """
    from ...models import ship_matrices

    mats = ship_matrices(config.group, speed=config.speed, heading=config.heading)
    Mt, B, C = mats.total_inertia, mats.B, mats.C
    we = np.asarray(omega_e, dtype=float)
    Fk = np.asarray(forces, dtype=complex)
    keep = np.abs(we) >= 1e-3
    we, Fk = we[keep], Fk[keep]
    Z = C[None] + 1j * we[:, None, None] * B[None] - (we**2)[:, None, None] * Mt[None]
    X = np.linalg.solve(Z, Fk[:, :, None])[:, :, 0]
    x = X.sum(axis=0).real
    v = (1j * we[:, None] * X).sum(axis=0).real
    xi0, v0 = np.zeros(6), np.zeros(6)
    for j, dof in enumerate(mats.dofs):
        xi0[SIX_DOF.index(dof)] = x[j]
        v0[SIX_DOF.index(dof)] = v[j]
    return xi0, v0


def linear_motion_rao(config: TruthConfig, omega: np.ndarray, *, force_at_wave_frequency: bool = True,
                      roll_damping_factor: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(ωe (K,), X (K, ndof) complex): the linear ship's motion per unit wave amplitude at wave frequencies ``omega``.

    Long-crested sea at ``config.heading``; forces from the report's transfer functions at the
    wave frequency (eq 13) or at the encounter frequency (the model's filters); the ship block
    with the model's coefficients, roll damping B44⁰·``roll_damping_factor`` (None = the model's
    FBV).  Used for the spectral (sampling-free) predictions of the attribution and for the
    calibration of the quadratic roll damping.
    """
    from ...models import ship_matrices

    omega = np.asarray(omega, dtype=float)
    g = _dd963_g()
    we = omega + omega**2 * config.speed * math.cos(config.heading) / g
    H = group_force_rao(config, omega if force_at_wave_frequency else np.abs(we), config.heading)
    if not force_at_wave_frequency:
        H = np.where((we < 0)[:, None], H.conj(), H)
    mats = ship_matrices(config.group, speed=config.speed, heading=config.heading)
    B = np.array(mats.B)
    if roll_damping_factor is not None and "roll" in mats.dofs:
        r = mats.dofs.index("roll")
        B[r, r] = mats.extras["b44_potential"] * roll_damping_factor
    Z = mats.C[None] + 1j * we[:, None, None] * B[None] - (we**2)[:, None, None] * mats.total_inertia[None]
    return we, np.linalg.solve(Z, H[:, :, None])[:, :, 0]


def build_excitation(config: TruthConfig, rng: np.random.Generator, *, lazy: bool = False) -> Excitation:
    """Dispatch on the sea and fidelity of ``config``.  ``lazy``: computed block by block as the stepping
    loop consumes it (:meth:`Excitation.iter_blocks`; the regular wave stays precomputed)."""
    if config.sea.spectrum == "regular":
        return regular_excitation(config)
    if config.fidelity is Fidelity.MODEL_CONSISTENT:
        return model_consistent_excitation(config, rng, lazy=lazy)
    return component_excitation(config, rng, lazy=lazy)
