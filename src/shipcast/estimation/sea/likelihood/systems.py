"""A second long-crested wave system in adaptive-kf's model: a wind sea plus a swell driving one ship.

The report's model has one wave input: the sway, roll and yaw responses are all driven by one scalar
wave elevation, so their spectral matrix (minus noise) has rank one per frequency and the filter believes
the motions' estimation errors as correlated as that one input makes them.  A real sea at sea is often a
wind sea and a swell from another direction (the "wave buoy analogy" literature fits ship motions with a
bimodal directional sea).  Two systems give rank two, and the yaw, which the yaw sensor's noise hides, is
no longer tied to roll and sway by one fixed transfer-function ratio.

:func:`combine_systems` builds the filter model: the excitation states (sea shaping filter and force
filters) of both systems, their sum driving the primary system's ship block.  The ship block of the
report's models depends weakly on the design point (its coefficients are read at the encounter frequency
of the design: for the DD-963 sway-roll-yaw group < 1 % in most entries between 45°/0.72 rad/s and
80°/0.40 rad/s, up to ~10 % in the roll-to-sway coupling between 30°/0.85 rad/s and 135°/0.45 rad/s), so
the primary's ship block is kept (the larger system's) and the secondary system's forces enter it with the
secondary model's own force-to-ship coupling.  Why not the sum of two whole models: the sway position has
no restoring force, so two copies of it would leave an undetectable (marginally stable, unobservable)
difference mode and no steady Kalman filter.

:func:`secondary_lr_threshold` is the likelihood-ratio threshold under which a second system is dropped:
the search over a lattice of (ωm₂, |φ₂|) nodes with a boundary scale s₂ ≥ 0 (its docstring).
:func:`search_given_base` and :func:`fit_two_systems` are the fit; adaptive-kf calls them from
:mod:`~shipcast.estimation.sea.identifier`.

Pure numpy; SI and radians.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.stats import chi2

from ....linear.statespace import StateSpace
from ...kalman import EstimationError
from .whittle import SeaLattice, fit_scale_and_model_error, hill_climb, profile_hs, whittle_loglik

LOG = logging.getLogger(__name__)

__all__ = ["combine_systems", "sum_directions", "DIRECTION_PREFIX", "secondary_lr_threshold", "SECONDARY_PREFIX", "search_given_base", "TwoSystemFit",
           "fit_two_systems"]

#: the prefix of the secondary system's state names
SECONDARY_PREFIX = "swell."


def _excitation_slice(model: StateSpace) -> tuple[slice, slice]:
    blocks = dict(model.blocks)
    ship = blocks.get("ship")
    if ship is None or ship.stop != model.n_states:
        raise EstimationError(f"model {model.group!r}: combine_systems needs a 'ship' block of the last states, "
                              f"got blocks {sorted(blocks)}")
    exc = slice(0, ship.start)
    if np.any(model.A[exc, ship] != 0) or np.any(model.G[ship] != 0):
        raise EstimationError(f"model {model.group!r}: the excitation states must not depend on the ship's, nor the "
                              "noise enter the ship block directly")
    return exc, ship


def combine_systems(primary: StateSpace, secondary: StateSpace) -> StateSpace:
    """One model of two wave systems driving one ship: states [primary excitation (n_e), secondary
    excitation (n_e2, named ``swell.<name>``), primary ship block].

    Both are models of the same group at their own design point and Hs (W carries Hs²); the inputs are
    [primary's, secondary's] with W = blockdiag(W₁, W₂).  The outputs are the primary's (the secondary's
    excitation adds to them through its own output columns, e.g. the accelerations' force terms).  The
    primary's ``blocks`` and meta are kept; ``blocks["swell"]`` is the secondary excitation."""
    if primary.output_names != secondary.output_names or primary.group != secondary.group:
        raise EstimationError(f"combine_systems: the two systems must be models of one group with the same outputs, "
                              f"got {primary.group!r} / {secondary.group!r}")
    e1, sh = _excitation_slice(primary)
    e2, sh2 = _excitation_slice(secondary)
    n1, n2, ns = e1.stop, e2.stop, sh.stop - sh.start
    if sh2.stop - sh2.start != ns:
        raise EstimationError("combine_systems: the two systems' ship blocks differ in size")
    n = n1 + n2 + ns
    A = np.zeros((n, n))
    A[:n1, :n1] = primary.A[e1, e1]
    A[n1:n1 + n2, n1:n1 + n2] = secondary.A[e2, e2]
    A[n1 + n2:, :n1] = primary.A[sh, e1]
    A[n1 + n2:, n1:n1 + n2] = secondary.A[sh2, e2]
    A[n1 + n2:, n1 + n2:] = primary.A[sh, sh]
    r1, r2 = primary.G.shape[1], secondary.G.shape[1]
    G = np.zeros((n, r1 + r2))
    G[:n1, :r1] = primary.G[e1]
    G[n1:n1 + n2, r1:] = secondary.G[e2]
    W = sla.block_diag(primary.W, secondary.W)
    C = np.hstack([primary.C[:, e1], secondary.C[:, e2], primary.C[:, sh]])
    names = (tuple(primary.state_names[e1]) + tuple(SECONDARY_PREFIX + s for s in secondary.state_names[e2])
             + tuple(primary.state_names[sh]))
    blocks = {}
    for k, s in dict(primary.blocks).items():
        blocks[k] = slice(s.start + n2, s.stop + n2) if s.start >= sh.start else s
    blocks["swell"] = slice(n1, n1 + n2)
    meta = {**dict(primary.meta), "secondary": {k: secondary.meta[k] for k in ("wm", "heading", "hs")
                                               if k in secondary.meta}}
    return StateSpace(A=A, G=G, W=W, C=C, state_names=names, output_names=primary.output_names,
                      output_units=primary.output_units, group=primary.group, blocks=blocks, meta=meta)


def secondary_lr_threshold(n_nodes: int, *, p_false: float = 2e-3) -> float:
    """Log-likelihood-ratio threshold for keeping a second wave system found by a search over ``n_nodes``
    lattice nodes (each a boundary test of one scale s₂ ≥ 0), at a family-wise false-keep probability
    ``p_false`` per fit under a one-system truth.

    At one node, under the null, twice the ratio is asymptotically ½χ²₀ + ½χ²₁ (s₂ on its boundary), so
    P(ratio > c) = ½ P(χ²₁ > 2c).  The search takes the maximum over the nodes; neighbouring nodes' spectra
    overlap, so they are far from independent and a Bonferroni bound over all ``n_nodes`` is conservative
    (it overstates the threshold).  Bonferroni: c = ½ χ²₁⁻¹(1 − 2 p_false / n_nodes).  With the 35 × 23 = 805
    nodes of adaptive-kf's sway-roll-yaw lattice and p_false = 2e-3 (the model-error term's per-fit rate)
    c = 10.42."""
    if n_nodes < 1 or not (0.0 < p_false < 1.0):
        raise EstimationError(f"secondary_lr_threshold: need n_nodes >= 1 and 0 < p_false < 1, got {n_nodes}, {p_false}")
    return 0.5 * float(chi2.isf(2.0 * p_false / n_nodes, df=1))


def _dominant(lattice: SeaLattice, i: int, k: int, cache: dict | None = None) -> np.ndarray:
    """v (J, p): the dominant eigen-component of node (i, k)'s smoothed unit spectrum, M ≈ v vᴴ per bin
    (from the lattice's cached eigen-form of N^{-1/2} M N^{-1/2}: v = N^{1/2} q_max √λ_max); kept in
    ``cache`` under (i, k, record length) when one is given."""
    key = (i, k, lattice.m)
    if cache is not None and key in cache:
        return cache[key]
    lam, W = lattice._eigen(i, k)  # the lattice's own cache (sea_fit.SeaLattice), shared with its search
    J, p = W.shape[0], W.shape[1]
    lam = lam.reshape(J, p)
    v = lattice.Nd[None, :] * W[:, :, -1] * np.sqrt(lam[:, -1])[:, None]
    if cache is not None:
        if cache and next(iter(cache))[2] != lattice.m:
            cache.clear()  # another record length: the lattice dropped its spectra too
        cache[key] = v
    return v


def _whitened_ratio(lattice: SeaLattice, nodes: list[tuple[int, int]], Li: np.ndarray, dw: np.ndarray,
                    weight: float, cache: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(s (G,), ℓ(s) − ℓ(0) (G,)) of S = B + s v vᴴ for each node, B = L Lᴴ per bin (``Li`` = L⁻¹ (J, p, p),
    ``dw`` (J, p, K) the whitened data L⁻¹ d), v the node's dominant component (:func:`_dominant`).  With
    x = L⁻¹ v: ℓ(s) − ℓ(0) = −weight Σ_j [log(1 + s a_j) − s b_j / (1 + s a_j)], a_j = |x_j|²,
    b_j = mean_k |x_jᴴ d̃_jk|², the lattice's rank-one form (:func:`~shipcast.estimation.sea.likelihood.whittle.profile_hs`)
    with N replaced by B.  Why the dominant component and not the whole smoothed spectrum: a batched 3×3
    eigh per node and bin made the search 15× dearer (profiled: 3.5 ms per 70-node batch, 330 µs per
    measurement over a record) and the search only ranks nodes; the kept system's θ and log-likelihood
    ratio come from the whole spectra (:func:`fit_two_systems`)."""
    V = np.stack([_dominant(lattice, i, k, cache) for i, k in nodes])  # (G, J, p)
    X = (Li[None] @ V[..., None])[..., 0]  # batched matmuls (einsum with these shapes is several times slower)
    a = np.sum(X.real ** 2 + X.imag ** 2, axis=2)  # (G, J)
    c = (X.conj()[:, :, None, :] @ dw[None])[:, :, 0, :]  # (G, J, K)
    b = np.mean(c.real ** 2 + c.imag ** 2, axis=2)
    return profile_hs(a, b, weight=weight)


def search_given_base(lattice: SeaLattice, B: np.ndarray, d: np.ndarray, *, weight: float,
                      start: tuple[int, int] | None, global_search: bool, exclude: tuple[int, int] | None = None,
                      max_steps: int = 40, climb_if: float = -math.inf,
                      dominant: dict | None = None) -> tuple[tuple[int, int], float, float, int]:
    """The lattice node whose unit spectrum, scaled by its own ML s ≥ 0, best adds to the base spectral
    matrix ``B`` (J, p, p) (noise plus the other, fixed, components): the coarse sub-lattice (if
    ``global_search``) and ``start``, then a hill-climb on the full lattice (8 neighbours).  ``d`` (K, J, p)
    the segments' Fourier coefficients; ``exclude`` a node not to return (the other system's); ``climb_if``: no hill-climb where the best of the
    first candidates has a ratio below it (a screen: the coarse nodes' spectra are the primary's global search's,
    already built, and climbing builds new ones); ``dominant`` a cache of the nodes' dominant components.

    Returns (node, s = Hs² m², log-likelihood ratio against s = 0, models evaluated)."""
    L = np.linalg.cholesky(B)
    Li = np.linalg.inv(L)
    dw = Li @ np.transpose(d, (1, 2, 0))  # (J, p, K)
    nI, nK = lattice.wm_nodes.size, lattice.phi_nodes.size
    cache: dict[tuple[int, int], tuple[float, float]] = {}

    def ev(nodes):
        new = [n for n in dict.fromkeys(nodes) if n not in cache and 0 <= n[0] < nI and 0 <= n[1] < nK and n != exclude]
        if new:
            s, ll = _whitened_ratio(lattice, new, Li, dw, weight, dominant)
            cache.update({n: (float(si), float(li)) for n, si, li in zip(new, s, ll)})

    cand = []
    if global_search or start is None:
        ci, ck = lattice.coarse_step
        cand += [(i, k) for i in range(ci // 2, nI, ci) for k in range(ck // 2, nK, ck)]
    if start is not None:
        cand.append(start)
    ev(cand)
    if not cache:
        return (-1, -1), 0.0, 0.0, 0
    best = max(cache, key=lambda n: cache[n][1])
    best = hill_climb(ev, cache, best, max_steps if cache[best][1] >= climb_if else 0)
    return best, cache[best][0], cache[best][1], len(cache)


@dataclass(frozen=True)
class TwoSystemFit:
    """A fit of two long-crested systems plus the model-error forces: the primary's and the secondary's
    lattice nodes (i_wm, i_phi), θ = (s₁, s₂, q …) (m², m², force intensities), the log-likelihood ratio
    against the one-system fit, and the models evaluated."""

    primary: tuple[int, int]
    secondary: tuple[int, int]
    theta: np.ndarray
    lr: float
    fisher: np.ndarray
    n_evaluated: int


def fit_two_systems(lattice: SeaLattice, M1: np.ndarray, E: list[np.ndarray], Nd: np.ndarray, d: np.ndarray, *,
                    weight: float, theta1: np.ndarray, node1: tuple[int, int], start2: tuple[int, int] | None,
                    global_search: bool, rounds: int = 8, gate: float = 0.0, cache: dict | None = None) -> TwoSystemFit:
    """Add a second long-crested system to a one-system fit and re-fit both.

    ``M1`` (J, p, p) the primary's smoothed unit spectrum at its fitted point, ``E`` the model-error inputs'
    spectra (unit intensity), ``theta1`` = (s₁, q …) the one-system fit, ``node1`` its lattice node.
    Alternates up to ``rounds`` times (until neither node moves): the secondary's node given the primary, then
    the primary's node given the secondary (coordinate ascent: on a 60-min two-system record two rounds
    stopped at (0.84 rad/s, 37.5°) + (0.40, 67.5°), six reached the truth's nodes (0.72, 45°) + (0.37, 97.5°)
    for a sea of (0.72, 45°) + (0.40, 110°)); then θ = (s₁, s₂, q) jointly by Whittle ML (:func:`fit_scale_and_model_error`).  The
    primary's first round uses ``M1`` (its off-lattice point); once it moves it is a lattice node.
    ``lr`` = ℓ(two systems) − ℓ(``theta1``), the statistic :func:`secondary_lr_threshold` bounds.  ``gate``: where
    the last secondary search's own ratio (against the primary alone, q = 0, the dominant components) is below
    it, the joint fit is skipped and that ratio returned (with the secondary node, θ₂ = 0): the joint fit
    costs ~13 ms and a record with one system rarely needs it."""
    Nd = np.asarray(Nd, dtype=float)
    N = np.diag(Nd).astype(complex)[None]
    q = np.asarray(theta1[1:], dtype=float)
    n_ev = 0
    # the searches leave the model-error forces out (q = 0): white forcing per DOF is full rank and would
    # absorb part of what a second system explains; the joint fit below re-fits q with both systems
    s1, Mp, node_p, node_s = float(theta1[0]), M1, node1, start2
    s2, last_s, lr_s = 0.0, None, 0.0
    for r in range(rounds):
        node_s, s2, lr_s, n = search_given_base(lattice, N + s1 * Mp, d, weight=weight, start=node_s,
                                                global_search=global_search, exclude=node_p,
                                                climb_if=0.5 * gate if r == 0 else -math.inf, dominant=cache)
        n_ev += n
        if node_s[0] < 0 or s2 <= 0.0 or lr_s < gate:
            break  # no candidate: the primary is not re-fitted
        M2 = lattice.spectrum(*node_s)
        new_p, s1n, _, n = search_given_base(lattice, N + s2 * M2, d, weight=weight, start=node_p,
                                             global_search=global_search, exclude=node_s, dominant=cache)
        n_ev += n
        s1 = s1n
        if new_p == node_p and node_s == last_s:
            break  # converged: neither node moved in this round
        last_s = node_s
        if new_p != node_p:
            node_p, Mp = new_p, lattice.spectrum(*new_p)
        LOG.debug("fit_two_systems round %d: secondary %s s2 %.3g, primary %s s1 %.3g", r, node_s, s2, node_p, s1)
    if node_s[0] < 0 or s2 <= 0.0 or lr_s < gate:
        return TwoSystemFit(primary=node1, secondary=node_s, theta=np.concatenate([theta1[:1], [0.0], q]),
                            lr=0.0 if node_s[0] < 0 else float(lr_s), fisher=np.zeros((0, 0)), n_evaluated=n_ev)
    ll1 = whittle_loglik([M1] + list(E), theta1, Nd, d, weight=weight)
    Ms = [Mp, lattice.spectrum(*node_s)] + list(E)
    # the joint fit: q starts at 0 in fit_scale_and_model_error, so the search's (s1, s2) and q seed a
    # scoring from (s1, 0, …): its first steps restore s2 and q (projected gradient, θ ≥ 0)
    th, Fi = fit_scale_and_model_error(Ms, Nd, d, weight=weight, s0=s1)
    ll2 = whittle_loglik(Ms, th, Nd, d, weight=weight)
    return TwoSystemFit(primary=node_p, secondary=node_s, theta=th, lr=float(ll2 - ll1), fisher=Fi, n_evaluated=n_ev)


#: the prefix of the k-th extra direction's state names in :func:`sum_directions`
DIRECTION_PREFIX = "dir{k}."


def sum_directions(models: list[StateSpace], weights) -> StateSpace:
    """One model of a short-crested sea: ``models`` the long-crested models of one group at the directions of a
    spreading quadrature (θ_k and weights w_k, Σ w = 1, e.g. :func:`shipcast.models.directions.spreading_quadrature`),
    each its own excitation (shaping filter and force filters) driven by independent white noise of intensity
    w_k W_k, their forces summed into the first model's ship block (:func:`combine_systems`, chained; put the
    central direction first).  States [first's excitation, direction 1's (``dir1.<name>``), …, ship block];
    ``blocks["direction.k"]`` the k-th extra direction's excitation.

    Why independent: the wave components of different directions have independent phases, so their forces
    add in power, and the sway, roll and yaw forces (each with its own dependence on the heading) are no longer
    one scalar wave's transfer-function ratios: the spectral matrix has rank up to N_d, where one long-crested
    input gives rank one.  The ship block is the first's (its coefficients depend weakly on the design heading,
    :func:`combine_systems`)."""
    w = np.asarray(weights, dtype=float)
    if len(models) != w.size or w.size < 1 or np.any(w <= 0):
        raise EstimationError(f"sum_directions: need one positive weight per model, got {len(models)} models and "
                              f"weights {w.tolist()}")
    m = models[0]
    r = m.G.shape[1]
    for k, other in enumerate(models[1:], start=1):
        m = combine_systems(m, other)
        pre = DIRECTION_PREFIX.format(k=k)
        names = tuple(pre + s[len(SECONDARY_PREFIX):] if s.startswith(SECONDARY_PREFIX) else s for s in m.state_names)
        blocks = dict(m.blocks)
        blocks[f"direction.{k}"] = blocks.pop("swell")
        meta = dict(m.meta)
        meta.pop("secondary", None)
        m = StateSpace(A=m.A, G=m.G, W=m.W, C=m.C, state_names=names, output_names=m.output_names,
                       output_units=m.output_units, group=m.group, blocks=blocks, meta=meta)
    if m.G.shape[1] != r * w.size:
        raise EstimationError("sum_directions: the models must have the same number of noise inputs")
    sw = np.sqrt(np.repeat(w, r))
    W = m.W * np.outer(sw, sw)  # block-diagonal: block k times w_k
    return StateSpace(A=m.A, G=m.G, W=W, C=m.C, state_names=m.state_names, output_names=m.output_names,
                      output_units=m.output_units, group=m.group, blocks=m.blocks,
                      meta={**dict(m.meta), "direction_weights": [float(v) for v in w]})
