"""Parametric state-space models of the DD-963 (report chapter 3), in SI.

Each builder takes the ship speed U (m/s), the wave heading φ (rad, 0 = head seas),
the significant wave height H (m) and the modal frequency ωm (rad/s), and returns a
:class:`~shipcast.statespace.StateSpace` whose white noise drives the sea filter(s).

* :func:`heave_pitch` — 15 states: sea 6, ship 4, force 5 (eqs 51–60, listing A01EL).
* :func:`sway_roll_yaw` — 16 states: sea 6, force 6, ship 4 (eqs 61–72, listing SRY).
* :func:`five_dof` — both groups on one sea (25 states, see below).
* :func:`two_peak` — a second sea filter for swell (the report's chapter-4 case).

Options of the first three (defaults: the report's): ``spectrum`` "order8" | "order10", a sea filter of 8 or
10 states fitted to the exact encounter spectrum (:mod:`shipcast.sea.rational_spectrum`), and ``forces``
"fitted", force filters fitted to the report-physics truth's transfer functions
(:mod:`shipcast.models.fitted_forces`), each DOF's driven by η; the ship block is the report's.

Five-DOF: the remark after eq (31) says the lateral forces take the same non-minimum-phase
all-pass (s − ωo)/(s + ωo) as pitch when all five motions are modelled together.  The lateral
filters are driven by (s − ωo)/(s + ωo) η̇ = η̇ − 2ωo η + 2ωo² η/(s + ωo), and η/(s + ωo) is
already in the state: it is the pitch all-pass state's mode, recovered exactly as
(f5 − combination of the heave-force states)/r by partial fractions
(:func:`_allpass_mode_row`).  A separate all-pass state would duplicate the −ωo mode and make
the model non-minimal (singular covariance).  So the five-DOF model has 6 + 9 + 10 = 25
states as in the report, and the two-peak five-DOF model 31.

Outputs: "eta" (m), the motions "heave", "pitch", "sway", "roll", "yaw" (m or rad), and
their rates "<dof>.vel" = C A x and accelerations "<dof>.acc" = C A² x.  Those are exact,
because the noise enters only the sea filter (C G = C A G = 0): they equal the listing's
CV and CA matrices.

Heading conventions and degenerate cases:
* φ = 0°/180°: the lateral group is not excited (its forces ∝ sin φ); building it raises
  :class:`~shipcast.models.params.ModelParameterError` (|sin φ| < sin 1°).
* Following seas (cos φ < 0): the report's formulas assume α ≥ 0.  shipcast places the sea
  filter and ωo at the effective encounter modal frequency of the folded encounter spectrum
  (:mod:`shipcast.sea.shaping`) and folds the force corner frequencies (:mod:`.forces`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...sea.rational_spectrum import SPECTRUM_MODELS, rational_sea_filter
from ...sea.shaping import NoiseScaling, SeaVariant, ShapingFilter, shaping_filter
from ...linear.statespace import StateSpace
from ...hydro.dd963 import DD963, load_dd963
from ..fit.fitted_forces import FORCE_MODELS, FittedForces, fitted_forces
from .forces import heave_pitch_force, lateral_force
from .hydro import ship_matrices
from .params import ModelParameterError, check_group, check_lateral_heading, check_sea, check_speed_heading

__all__ = ["heave_pitch", "sway_roll_yaw", "five_dof", "two_peak", "build_model", "excitation_model",
           "deck_point_outputs", "DOF_UNITS"]

DOF_UNITS = {"heave": "m", "sway": "m", "pitch": "rad", "roll": "rad", "yaw": "rad"}
def _sea_names(n: int) -> list[str]:
    return ["eta", "eta_dot"] + [f"x{i}" for i in range(3, n + 1)]


class _Layout:
    """Collects named state blocks and assembles A, G."""

    def __init__(self):
        self.names: list[str] = []
        self.blocks: dict[str, slice] = {}

    def add(self, block: str, names) -> slice:
        start = len(self.names)
        self.names.extend(names)
        sl = slice(start, len(self.names))
        self.blocks[block] = sl
        return sl

    def idx(self, name: str) -> int:
        return self.names.index(name)


def _tu_matrices(total: np.ndarray, B: np.ndarray, c44: float) -> tuple[np.ndarray, np.ndarray]:
    """The T (4×4) and U (4×6) of eqs (35)–(38), exactly as listing SRY builds them.

    State X = [x2, ẋ4, x4, x6]; force vector [∫F2, F2, ∫F4, F4, ∫F6, F6].
    """
    R = np.linalg.inv(total)  # eq (38)
    P = R @ B
    T = np.zeros((4, 4))
    U = np.zeros((4, 6))
    r = R[0, 1] / R[1, 1]
    q = R[2, 1] / R[1, 1]
    T[0] = [r * P[1, 0] - P[0, 0], r, r * P[1, 1] - P[0, 1], r * P[1, 2] - P[0, 2]]
    T[3] = [q * P[1, 0] - P[2, 0], q, q * P[1, 1] - P[2, 1], q * P[1, 2] - P[2, 2]]
    U[0, 0] = R[0, 0] - r * R[1, 0]
    U[0, 4] = R[0, 2] - r * R[1, 2]
    U[3, 0] = R[2, 0] - q * R[1, 0]
    U[3, 4] = R[2, 2] - q * R[1, 2]
    T[2, 1] = 1.0
    T[1, 0] = -P[1, 0] * T[0, 0] - P[1, 2] * T[3, 0]
    T[1, 1] = -P[1, 0] * T[0, 1] - P[1, 2] * T[3, 1] - P[1, 1]
    T[1, 2] = -P[1, 0] * T[0, 2] - P[1, 2] * T[3, 2] - R[1, 1] * c44
    T[1, 3] = -P[1, 0] * T[0, 3] - P[1, 2] * T[3, 3]
    U[1, 0] = -P[1, 0] * U[0, 0] - P[1, 2] * U[3, 0]
    U[1, 1] = R[1, 0]
    U[1, 3] = R[1, 1]
    U[1, 4] = -P[1, 0] * U[0, 4] - P[1, 2] * U[3, 4]
    U[1, 5] = R[1, 2]
    return T, U


@dataclass(frozen=True)
class _Sea:
    prefix: str
    filt: ShapingFilter


def _assemble(groups: tuple[str, ...], seas: list[_Sea], *, speed: float, heading: float, wm: float,
              nmp_zeros: bool, data: DD963, group_name: str, meta: dict, with_ship: bool = True,
              ff: FittedForces | None = None) -> StateSpace:
    """The model's A, G, W, C.  ``ff``: fitted force filters instead of the report's (forces "fitted")."""
    lay = _Layout()
    sea_slices = [lay.add(s.prefix, [f"{s.prefix}.{n}" for n in _sea_names(s.filt.A.shape[0])]) for s in seas]
    lateral = "sway-roll-yaw" in groups
    vertical = "heave-pitch" in groups
    five = lateral and vertical
    if vertical:
        if with_ship:
            hp_ship = lay.add("ship.heave-pitch", ["heave", "heave.vel", "pitch", "pitch.vel"])
        hp_force = lay.add("force.heave-pitch", ["force.hp1", "force.hp2", "force.hp3", "force.hp4", "force.pitch_ap"]
                           if ff is None else [nm for nm in ff.state_names() if nm.split(".")[1] in ("heave", "pitch")])
    if lateral:
        lat_force = lay.add("force.lateral", ["force.int_sway", "force.sway", "force.int_roll", "force.roll",
                                              "force.int_yaw", "force.yaw"]
                            if ff is None else [nm for nm in ff.state_names() if nm.split(".")[1] in _LATERAL])
        if with_ship:
            lat_ship = lay.add("ship.sway-roll-yaw", ["sway", "roll.vel", "roll", "yaw"])
    n = len(lay.names)
    A = np.zeros((n, n))
    G = np.zeros((n, len(seas)))
    eta = np.zeros(n)
    eta_dot = np.zeros(n)
    for k, (s, sl) in enumerate(zip(seas, sea_slices)):
        A[sl, sl] = s.filt.A
        G[sl, k] = s.filt.b[:, 0]
        eta[sl.start] = 1.0
        eta_dot[sl.start + 1] = 1.0
    W = np.diag([s.filt.intensity for s in seas])
    outputs: list[tuple[str, np.ndarray, str]] = [("eta", eta, "m")]
    force_rows: list[tuple[str, np.ndarray, str]] = []
    info = dict(meta)
    if ff is not None:
        info.update(forces="fitted", force_fit=ff.summary())
    if vertical:
        if ff is not None:
            F_hp = _fitted_block(A, ff, ("heave", "pitch"), hp_force, eta)[0]
        else:
            hf = heave_pitch_force(data, speed=speed, heading=heading, wm=wm, nmp_zeros=nmp_zeros)
            A[hp_force, hp_force] = hf.A
            A[hp_force, :] += np.outer(hf.b, eta)  # force filter driven by η (eq 60: B_f C_s)
            F_hp = np.zeros((2, n))
            F_hp[:, hp_force] = hf.C
            info.update(omega_a=hf.omega_a, omega_o=hf.omega_o)
        force_rows += [("F.heave", F_hp[0], "N"), ("F.pitch", F_hp[1], "N*m")]
        if with_ship:
            mats = ship_matrices("heave-pitch", speed=speed, heading=heading, data=data)
            D = np.linalg.inv(mats.total_inertia)  # eq (56)
            i3, v3, i5, v5 = range(hp_ship.start, hp_ship.stop)
            A[i3, v3] = 1.0
            A[i5, v5] = 1.0
            pos, vel = [i3, i5], [v3, v5]
            for r, row in enumerate((v3, v5)):  # eq (57): β = −D [C B]; forcing D F
                A[row, pos] -= D[r] @ mats.C
                A[row, vel] -= D[r] @ mats.B
                A[row, :] += D[r] @ F_hp
            outputs += [("heave", _unit(n, i3), "m"), ("pitch", _unit(n, i5), "rad")]
    if lateral and ff is not None:
        F_lat, I_lat = _fitted_block(A, ff, _LATERAL, lat_force, eta)
        force_rows += [("F.sway", F_lat[0], "N"), ("F.roll", F_lat[1], "N*m"), ("F.yaw", F_lat[2], "N*m")]
        if with_ship:
            mats = ship_matrices("sway-roll-yaw", speed=speed, heading=heading, data=data)
            T, U = _tu_matrices(mats.total_inertia, mats.B, mats.C[1, 1])
            # U acts on [∫F2, F2, ∫F4, F4, ∫F6, F6]; its ∫F4 column is zero (roll has restoring)
            Fvec = np.array([I_lat[0], F_lat[0], np.zeros(n), F_lat[1], I_lat[2], F_lat[2]])
            A[lat_ship, lat_ship] = T  # eq (66), eq (72a)
            A[lat_ship, :] += U @ Fvec
            outputs += [("sway", _unit(n, lat_ship.start), "m"), ("roll", _unit(n, lat_ship.start + 2), "rad"),
                        ("yaw", _unit(n, lat_ship.start + 3), "rad")]
    elif lateral:
        lf = lateral_force(data, speed=speed, heading=heading)
        A[lat_force, lat_force] = lf.A
        drive = eta_dot
        if five and nmp_zeros:
            wo = hf.omega_o
            mode = np.zeros(n)
            mode[hp_force] = _allpass_mode_row(hf)  # η/(s + ωo) as a row over the force states
            drive = eta_dot - 2.0 * wo * eta + 2.0 * wo**2 * mode
        A[lat_force, :] += np.outer(lf.b, drive)  # eq (70): B_F, driven by η̇
        F_lat = np.zeros((3, n))
        F_lat[:, lat_force] = lf.C
        force_rows += [("F.sway", F_lat[0], "N"), ("F.roll", F_lat[1], "N*m"), ("F.yaw", F_lat[2], "N*m")]
        info.update(force_omegas=lf.omegas, force_zetas=lf.zetas, force_gains=lf.gains)
        if with_ship:
            mats = ship_matrices("sway-roll-yaw", speed=speed, heading=heading, data=data)
            T, U = _tu_matrices(mats.total_inertia, mats.B, mats.C[1, 1])
            A[lat_ship, lat_ship] = T  # eq (66), eq (72a)
            A[lat_ship, lat_force] = U * lf.scale[None, :]  # U acts on forces; the states are force/scale
            outputs += [("sway", _unit(n, lat_ship.start), "m"), ("roll", _unit(n, lat_ship.start + 2), "rad"),
                        ("yaw", _unit(n, lat_ship.start + 3), "rad")]
    if not with_ship:
        rows = force_rows + outputs
        return StateSpace(A=A, G=G, W=W, C=np.array([r[1] for r in rows]), state_names=lay.names,
                          output_names=[r[0] for r in rows], output_units=[r[2] for r in rows],
                          group=f"{group_name} excitation", blocks=lay.blocks, meta=info)
    order = [nm for nm in ("heave", "pitch", "sway", "roll", "yaw") if any(o[0] == nm for o in outputs)]
    pos_rows = {o[0]: o[1] for o in outputs}
    C_rows, names, units = [eta], ["eta"], ["m"]
    for nm in order:
        C_rows.append(pos_rows[nm]); names.append(nm); units.append(DOF_UNITS[nm])
    for nm in order:
        C_rows.append(pos_rows[nm] @ A); names.append(f"{nm}.vel"); units.append(DOF_UNITS[nm] + "/s")
    for nm in order:
        C_rows.append(pos_rows[nm] @ A @ A); names.append(f"{nm}.acc"); units.append(DOF_UNITS[nm] + "/s^2")
    return StateSpace(A=A, G=G, W=W, C=np.array(C_rows), state_names=lay.names, output_names=names,
                      output_units=units, group=group_name, blocks=_merge_blocks(lay.blocks), meta=info)


_LATERAL = ("sway", "roll", "yaw")


def _fitted_block(A: np.ndarray, ff: FittedForces, dofs: tuple[str, ...], block: slice,
                  eta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Put the fitted force filters of ``dofs`` into ``A`` at ``block`` (driven by η); return the rows of their
    forces and integrated forces over the model's states: (len(dofs), n) each (zero rows where no ∫F)."""
    n = A.shape[0]
    idx = np.concatenate([np.arange(ff.slices[d].start, ff.slices[d].stop) for d in dofs])
    A[block, block] = ff.A[np.ix_(idx, idx)]
    A[block, :] += np.outer(ff.b[idx], eta)
    F = np.zeros((len(dofs), n))
    I = np.zeros((len(dofs), n))
    nz = ff.n_states
    for j, d in enumerate(dofs):
        F[j, block] = ff.rows[d][idx]
        F[j] += ff.rows[d][nz] * eta  # the feedthrough of η
        if d in ff.int_rows:
            I[j, block] = ff.int_rows[d][idx]
            I[j] += ff.int_rows[d][nz] * eta
    return F, I


def _allpass_mode_row(hf) -> np.ndarray:
    """Row r over the 5 heave-pitch force states with r·x_f = η/(s + ωo) exactly.

    f5 = N(s) η / ((s + ωo) D(s)²) with N = ωa⁴ s² (s − ωo), D = s² + 2ζωa s + ωa².  Write
    N/((s+ωo)D²) = ρ/(s + ωo) + R(s)/D², ρ = N(−ωo)/D(−ωo)², and R = (a + b s) + (c + d s) D;
    with f1 = ωa² η/D², f2 = s f1, f3 = η/D, f4 = s f3 this gives
    η/(s + ωo) = (f5 − (a f1 + b f2)/ωa² − c f3 − d f4)/ρ.
    """
    P = np.polynomial.polynomial
    wa, wo, z = hf.omega_a, hf.omega_o, 0.707
    D = np.array([wa**2, 2 * z * wa, 1.0])  # ascending powers
    N = wa**4 * P.polymul([0.0, 0.0, 1.0], [-wo, 1.0])
    D2 = P.polymul(D, D)
    rho = P.polyval(-wo, N) / P.polyval(-wo, D2)
    R, rem = P.polydiv(P.polysub(N, rho * D2), [wo, 1.0])
    assert np.allclose(rem, 0.0, atol=1e-9 * np.abs(N).max())  # exact division by construction
    cd, ab = P.polydiv(R, D)
    ab = np.pad(ab, (0, 2 - len(ab)))
    cd = np.pad(cd, (0, 2 - len(cd)))
    row = np.array([-ab[0] / wa**2, -ab[1] / wa**2, -cd[0], -cd[1], 1.0]) / rho
    return row


def _merge_blocks(blocks: dict[str, slice]) -> dict[str, slice]:
    """Add the generic "sea", "force", "ship" blocks where they are contiguous."""
    out = dict(blocks)
    for kind in ("sea", "force", "ship"):
        parts = [sl for name, sl in blocks.items() if name == kind or name.startswith(kind + ".")
                 or (kind == "sea" and name in ("wind", "swell"))]
        if parts:
            parts.sort(key=lambda s: s.start)
            if all(a.stop == b.start for a, b in zip(parts[:-1], parts[1:])):
                out[kind] = slice(parts[0].start, parts[-1].stop)
    return out


def _unit(n: int, i: int) -> np.ndarray:
    e = np.zeros(n)
    e[i] = 1.0
    return e


def _common(speed, heading, hs, wm, data):
    U, phi = check_speed_heading(speed=speed, heading=heading)
    H, w = check_sea(hs=hs, wm=wm)
    return U, phi, H, w, (load_dd963() if data is None else data)


def _meta(U, phi, H, w, filt: ShapingFilter, **extra) -> dict:
    return dict(speed=U, heading=phi, hs=H, wm=w, sea_variant=filt.variant, noise_scaling=filt.scaling,
                omega0=filt.omega0, alpha=filt.alpha, **extra)


def _check_options(spectrum: str, forces: str, noise_scaling) -> None:
    if spectrum not in SPECTRUM_MODELS:
        raise ModelParameterError(f"spectrum must be one of {', '.join(SPECTRUM_MODELS)}, got {spectrum!r}")
    if forces not in FORCE_MODELS:
        raise ModelParameterError(f"forces must be one of {', '.join(FORCE_MODELS)}, got {forces!r}")
    if spectrum != "report" and NoiseScaling(noise_scaling) is not NoiseScaling.VARIANCE:
        raise ModelParameterError(f"spectrum {spectrum!r} is scaled to Var(eta) = H^2/16; noise_scaling "
                                  f"{NoiseScaling(noise_scaling).value!r} (eq 46) belongs to the report's filter")


def _sea_filter(spectrum: str, *, hs, wm, speed, heading, g, variant, scaling, spreading_s=None):
    """The report's shaping filter (``spectrum`` "report") or the fitted one (:mod:`shipcast.sea.rational_spectrum`)."""
    if spectrum == "report":
        return shaping_filter(hs=hs, wm=wm, speed=speed, heading=heading, g=g, variant=variant, scaling=scaling)
    try:
        return rational_sea_filter(hs=hs, wm=wm, speed=speed, heading=heading, g=g, model=spectrum,
                                   spreading_s=spreading_s)
    except ValueError as exc:
        raise ModelParameterError(str(exc)) from None


def _force_fit(forces: str, group: str, *, speed, heading, wm, nmp_zeros, data,
               given: FittedForces | None = None) -> FittedForces | None:
    """The force filters of ``forces`` "fitted": ``given`` (fitted beforehand, e.g. on the grid of
    :class:`~shipcast.models.force_filter_cache.ForceFilterCache`) or fitted here; None for "report"."""
    if given is not None:
        want = tuple(d for d in ("sway", "heave", "roll", "pitch", "yaw") if d in _GROUP_FORCE_DOFS[group])
        if forces != "fitted":
            raise ModelParameterError(f"force_filters: given, but forces is {forces!r}; they belong to forces 'fitted'")
        if set(given.dofs) != set(want):
            raise ModelParameterError(f"force_filters: fitted for {list(given.dofs)}, the {group!r} model needs {list(want)}")
        return given
    if forces == "report":
        return None
    return fitted_forces(group, speed=speed, heading=heading, wm=wm, nmp_zeros=nmp_zeros, data=data)


def _sea_and_forces(group: str, *, spectrum: str, forces: str, noise_scaling, sea_variant, spreading_s, nmp_zeros,
                    force_filters: FittedForces | None, U, phi, H, w, d):
    """The options checked, then the sea filter, the fitted force filters (None for "report") and the meta
    entries that name non-default options, shared by the one-sea builders."""
    _check_options(spectrum, forces, noise_scaling)
    filt = _sea_filter(spectrum, hs=H, wm=w, speed=U, heading=phi, g=d.g, variant=sea_variant, scaling=noise_scaling,
                       spreading_s=spreading_s)
    ff = _force_fit(forces, group, speed=U, heading=phi, wm=w, nmp_zeros=nmp_zeros, data=d, given=force_filters)
    extra = {} if spectrum == forces == "report" else {"spectrum": spectrum, "forces": forces,
                                                       "spreading_s": spreading_s}
    return filt, ff, extra


_GROUP_FORCE_DOFS = {"heave-pitch": ("heave", "pitch"), "sway-roll-yaw": ("sway", "roll", "yaw"),
                     "five-dof": ("sway", "heave", "roll", "pitch", "yaw")}


def heave_pitch(*, speed: float, heading: float, hs: float, wm: float,
                sea_variant: SeaVariant | str = SeaVariant.PEAK_MATCH,
                noise_scaling: NoiseScaling | str = NoiseScaling.VARIANCE,
                nmp_zeros: bool = True, data: DD963 | None = None, spectrum: str = "report",
                forces: str = "report", spreading_s: float | None = None,
                force_filters: FittedForces | None = None) -> StateSpace:
    """The 15-state heave-pitch model (eqs 51–60).

    Parameters
    ----------
    speed : float, m/s.   heading : float, rad (0 = head seas).
    hs : float, m (significant wave height).   wm : float, rad/s (modal frequency).
    sea_variant : "peak-match" (default, Table 2.1) or "listing".
    noise_scaling : "variance" (Var η = H²/16, default) or "peak-S0" (eq 46).
    nmp_zeros : False reflects the pitch moment's non-minimum-phase zero to −ωo (Fig 5.15);
        the state count stays 15 (the all-pass state becomes a cancelled mode).
    spectrum : "report" (eq 51, default) or a fitted sea filter, "order8" | "order10"
        (:mod:`shipcast.sea.rational_spectrum`; head to beam seas).
    forces : "report" (eq 53, default) or "fitted" to the report-physics truth's transfer functions
        (:mod:`shipcast.models.fitted_forces`; head to beam seas).
    spreading_s : the cos-2s exponent of a short-crested sea whose encounter density a fitted ``spectrum`` is
        fitted to (None: long-crested); the report's filter and the force fits (at the mean heading) ignore it.
    force_filters : with ``forces`` "fitted", filters fitted beforehand (they are used as given, e.g. those of a
        nearby grid node from :class:`~shipcast.models.force_filter_cache.ForceFilterCache`); None: fitted here.
    """
    U, phi, H, w, d = _common(speed, heading, hs, wm, data)
    filt, ff, extra = _sea_and_forces("heave-pitch", spectrum=spectrum, forces=forces, noise_scaling=noise_scaling,
                                      sea_variant=sea_variant, spreading_s=spreading_s, nmp_zeros=nmp_zeros,
                                      force_filters=force_filters, U=U, phi=phi, H=H, w=w, d=d)
    return _assemble(("heave-pitch",), [_Sea("sea", filt)], speed=U, heading=phi, wm=w, nmp_zeros=nmp_zeros,
                     data=d, group_name="heave-pitch", ff=ff,
                     meta=_meta(U, phi, H, w, filt, nmp_zeros=nmp_zeros, **extra))


def sway_roll_yaw(*, speed: float, heading: float, hs: float, wm: float,
                  sea_variant: SeaVariant | str = SeaVariant.LISTING,
                  noise_scaling: NoiseScaling | str = NoiseScaling.VARIANCE,
                  data: DD963 | None = None, spectrum: str = "report", forces: str = "report",
                  spreading_s: float | None = None, force_filters: FittedForces | None = None) -> StateSpace:
    """The 16-state sway-roll-yaw model (eqs 61–72); same parameters as :func:`heave_pitch`.

    Raises ModelParameterError when |sin heading| < sin 1° (lateral group not excited).
    """
    U, phi, H, w, d = _common(speed, heading, hs, wm, data)
    check_lateral_heading(phi)
    filt, ff, extra = _sea_and_forces("sway-roll-yaw", spectrum=spectrum, forces=forces, noise_scaling=noise_scaling,
                                      sea_variant=sea_variant, spreading_s=spreading_s, nmp_zeros=True,
                                      force_filters=force_filters, U=U, phi=phi, H=H, w=w, d=d)
    meta = _meta(U, phi, H, w, filt, **extra)
    return _assemble(("sway-roll-yaw",), [_Sea("sea", filt)], speed=U, heading=phi, wm=w, nmp_zeros=True, data=d,
                     group_name="sway-roll-yaw", meta=meta, ff=ff)


def five_dof(*, speed: float, heading: float, hs: float, wm: float,
             sea_variant: SeaVariant | str = SeaVariant.PEAK_MATCH,
             noise_scaling: NoiseScaling | str = NoiseScaling.VARIANCE,
             nmp_zeros: bool = True, data: DD963 | None = None, spectrum: str = "report",
             forces: str = "report", spreading_s: float | None = None,
             force_filters: FittedForces | None = None) -> StateSpace:
    """Heave, pitch, sway, roll and yaw on one shared sea (26 states; see module docstring)."""
    U, phi, H, w, d = _common(speed, heading, hs, wm, data)
    check_lateral_heading(phi)
    filt, ff, extra = _sea_and_forces("five-dof", spectrum=spectrum, forces=forces, noise_scaling=noise_scaling,
                                      sea_variant=sea_variant, spreading_s=spreading_s, nmp_zeros=nmp_zeros,
                                      force_filters=force_filters, U=U, phi=phi, H=H, w=w, d=d)
    return _assemble(("heave-pitch", "sway-roll-yaw"), [_Sea("sea", filt)], speed=U, heading=phi, wm=w,
                     nmp_zeros=nmp_zeros, data=d, group_name="five-dof", ff=ff,
                     meta=_meta(U, phi, H, w, filt, nmp_zeros=nmp_zeros, **extra))


def two_peak(group: str = "five-dof", *, speed: float, heading: float, hs: float, wm: float,
             hs_swell: float, wm_swell: float, sea_variant: SeaVariant | str | None = None,
             noise_scaling: NoiseScaling | str = NoiseScaling.VARIANCE, nmp_zeros: bool = True,
             data: DD963 | None = None) -> StateSpace:
    """A wind sea (``hs``, ``wm``) plus swell (``hs_swell``, ``wm_swell``), each its own 6-state filter.

    η = η_wind + η_swell drives the force filters; the all-pass frequency ωo follows the wind
    sea's modal frequency.  States: "wind.*" and "swell.*" replace "sea.*".
    """
    group = check_group(group)
    U, phi, H, w, d = _common(speed, heading, hs, wm, data)
    Hs_, ws_ = check_sea(hs=hs_swell, wm=wm_swell)
    if group != "heave-pitch":
        check_lateral_heading(phi)
    variant = sea_variant or (SeaVariant.LISTING if group == "sway-roll-yaw" else SeaVariant.PEAK_MATCH)
    wind = shaping_filter(hs=H, wm=w, speed=U, heading=phi, g=d.g, variant=variant, scaling=noise_scaling)
    swell = shaping_filter(hs=Hs_, wm=ws_, speed=U, heading=phi, g=d.g, variant=variant, scaling=noise_scaling)
    groups = ("heave-pitch", "sway-roll-yaw") if group == "five-dof" else (group,)
    meta = _meta(U, phi, H, w, wind, hs_swell=Hs_, wm_swell=ws_, omega0_swell=swell.omega0, nmp_zeros=nmp_zeros)
    return _assemble(groups, [_Sea("wind", wind), _Sea("swell", swell)], speed=U, heading=phi, wm=w,
                     nmp_zeros=nmp_zeros, data=d, group_name=f"two-peak {group}", meta=meta)


def build_model(group: str, **kwargs) -> StateSpace:
    """Dispatch on ``group`` ("heave-pitch", "sway-roll-yaw", "five-dof")."""
    group = check_group(group)
    return {"heave-pitch": heave_pitch, "sway-roll-yaw": sway_roll_yaw, "five-dof": five_dof}[group](**kwargs)


def excitation_model(group: str, *, speed: float, heading: float, hs: float, wm: float,
                     sea_variant: SeaVariant | str | None = None,
                     noise_scaling: NoiseScaling | str = NoiseScaling.VARIANCE, nmp_zeros: bool = True,
                     data: DD963 | None = None) -> StateSpace:
    """Sea and force filters only (no ship): outputs "F.<dof>" (N or N·m) and "eta" (m).

    Exactly the exciting forces the full model feeds its ship block, for truth simulators
    that integrate (M + A) ẍ + B ẋ + C x = F themselves.
    """
    group = check_group(group)
    U, phi, H, w, d = _common(speed, heading, hs, wm, data)
    if group != "heave-pitch":
        check_lateral_heading(phi)
    variant = sea_variant or (SeaVariant.LISTING if group == "sway-roll-yaw" else SeaVariant.PEAK_MATCH)
    filt = shaping_filter(hs=H, wm=w, speed=U, heading=phi, g=d.g, variant=variant, scaling=noise_scaling)
    groups = ("heave-pitch", "sway-roll-yaw") if group == "five-dof" else (group,)
    return _assemble(groups, [_Sea("sea", filt)], speed=U, heading=phi, wm=w, nmp_zeros=nmp_zeros, data=d,
                     group_name=group, meta=_meta(U, phi, H, w, filt), with_ship=False)


def deck_point_outputs(model: StateSpace, *, x: float, y: float, z: float, prefix: str = "deck") -> StateSpace:
    """Append the motion of a deck point (x, y, z) m (origin: waterplane amidships; x fwd, y port, z up).

    Small-angle kinematics δ = ξ + θ × r give
    vertical = heave + y·roll − x·pitch and lateral = sway − z·roll + x·yaw,
    each with ".vel" and ".acc".  The vertical output needs heave and pitch (and roll if
    y ≠ 0); the lateral output needs sway, roll and yaw.  Whatever the model can give is added.
    """
    for nm, v in (("x", x), ("y", y), ("z", z)):
        if not math.isfinite(float(v)):
            raise ValueError(f"deck point {nm} must be finite (m), got {v!r}")
    have = set(model.output_names)
    rows, names, units = [], [], []

    def comb(terms):
        r = np.zeros(model.n_states)
        for coef, out in terms:
            if coef != 0.0:
                r += coef * model.C[model.output_index(out)]
        return r

    if {"heave", "pitch"} <= have:
        if y != 0.0 and "roll" not in have:
            raise ValueError(f"deck point y = {y} m needs roll for the vertical motion; use group 'five-dof'")
        rows.append(comb([(1.0, "heave"), (-x, "pitch")] + ([(y, "roll")] if "roll" in have else [])))
        names.append(f"{prefix}.vertical"); units.append("m")
    if {"sway", "roll", "yaw"} <= have:
        rows.append(comb([(1.0, "sway"), (-z, "roll"), (x, "yaw")]))
        names.append(f"{prefix}.lateral"); units.append("m")
    if not rows:
        raise ValueError(f"model {model.group!r} has no motions from which to build deck-point outputs")
    base = list(zip(rows, names))
    for r, nm in base:
        rows.append(r @ model.A); names.append(f"{nm}.vel"); units.append("m/s")
    for r, nm in base:
        rows.append(r @ model.A @ model.A); names.append(f"{nm}.acc"); units.append("m/s^2")
    return model.with_outputs(np.array(rows), names, units)
