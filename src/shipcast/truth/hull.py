"""The hull as a MuJoCo body, built with ``mujoco.MjSpec`` from the vessel data (SI).

Frame (Fossen & Smogeli's steadily translating hydrodynamic frame)
------------------------------------------------------------------
The MuJoCo world *is* the frame that moves with the ship's steady speed U; the hull
oscillates about its origin.  Speed enters only through the speed-dependent coefficients
and the encounter frequencies.  World axes: x forward, y to port, z up, origin on the
undisturbed waterplane amidships (the report's Figure 1.1).  The hull body's frame origin
is that reference point, so the free joint's translation is the motion of the report's
origin and the COM sits at ``body_ipos`` = (XCG, 0, VCG).

Mass and inertia
----------------
Taken from a 6×6 rigid-body mass matrix about the origin (``shipcast.models.hydro.
rigid_body_mass_matrix``, order surge, sway, heave, roll, pitch, yaw = MuJoCo's free-joint
DOF order): mass m, COM c from the coupling block −m S(c), inertia about the COM by the
parallel-axis theorem.  At zero attitude ``mj_fullM`` then returns exactly that matrix
(``tests/test_truth_dynamics.py::test_hull_body_has_the_rigid_body_mass_matrix``).

Gravity and contacts
--------------------
Gravity is off (``opt.gravity = 0``): the hull's weight and buoyancy cancel at rest and the
hydrostatic restoring comes only from the report's C matrix, applied with the other
hydrodynamic forces through ``xfrc_applied``.  Contacts are disabled (no contype/
conaffinity, contact flag off); the sea surface is a visual plane.

Visual hull form (documented, not hydrodynamic)
-----------------------------------------------
Half-breadth y(x, z) = (B/2)·(1 − |2x/L|^px)·(1 − |z/T|^pz) below the waterplane, with
vertical topsides up to a freeboard.  Its underwater volume is L·B·T·Cp·Cm with
Cm = pz/(pz+1) and Cp = px/(px+1); we take a destroyer-like midship coefficient
Cm = 0.83 (assumed; the report gives only Cb) and px from Cb = Cp·Cm = 0.461.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np

from ..units import check_number

__all__ = ["HullError", "hull_mesh", "rigid_body_parameters", "build_hull_spec", "build_hull_model",
           "HULL_BODY", "MIDSHIP_COEFFICIENT"]

LOG = logging.getLogger(__name__)

HULL_BODY = "hull"
MIDSHIP_COEFFICIENT = 0.83  #: assumed midship-section coefficient of the visual form (not in the report)


class HullError(ValueError):
    """Vessel data that cannot make a valid MuJoCo hull."""


def hull_mesh(*, length: float, beam: float, draft: float, block_coefficient: float, freeboard: float | None = None,
              n_stations: int = 41, n_waterlines: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Closed triangle mesh of the visual hull form (module doc).

    Parameters: ``length``, ``beam``, ``draft``, ``freeboard`` in m (freeboard default 1.3·draft);
    ``block_coefficient`` in (0, MIDSHIP_COEFFICIENT).
    Returns ``(vertices (nv, 3) m, faces (nf, 3) int)``, outward-facing, in the hull frame.
    """
    for name, v in (("length", length), ("beam", beam), ("draft", draft)):
        check_number(v, name=name, kind="positive", unit="m", error=HullError)
    cm = MIDSHIP_COEFFICIENT
    if not 0 < block_coefficient < cm:
        raise HullError(f"block_coefficient must be in (0, {cm}) for this form, got {block_coefficient!r}")
    fb = 1.3 * draft if freeboard is None else float(freeboard)
    pz = cm / (1.0 - cm)
    cp = block_coefficient / cm
    px = cp / (1.0 - cp)
    xs = np.linspace(-length / 2, length / 2, n_stations)
    fx = np.maximum(1.0 - np.abs(2.0 * xs / length) ** px, 0.02)
    zs = -draft * (1.0 - np.linspace(0.0, 1.0, n_waterlines + 1))  # keel (-T) .. waterline (0)
    gz = np.maximum(1.0 - np.abs(zs / draft) ** pz, 0.02)
    zsec = np.concatenate([zs, [fb]])
    gsec = np.concatenate([gz, [gz[-1]]])
    nsec = zsec.size
    verts = []
    for x, f in zip(xs, fx):
        yb = 0.5 * beam * f * gsec
        side = [(x, -y, z) for y, z in zip(yb, zsec)]  # starboard, keel -> deck
        port = [(x, y, z) for y, z in zip(yb[::-1], zsec[::-1])]  # port, deck -> keel
        verts.extend(side + port)
    ring = 2 * nsec
    faces = []
    for i in range(n_stations - 1):
        a0, b0 = i * ring, (i + 1) * ring
        for j in range(ring):
            j1 = (j + 1) % ring
            faces.append((a0 + j, b0 + j, b0 + j1))
            faces.append((a0 + j, b0 + j1, a0 + j1))
    verts = np.array(verts, dtype=float)
    # end caps: a fan around each end section's centroid
    for i, sign in ((0, -1), (n_stations - 1, 1)):
        c = len(verts)
        verts = np.vstack([verts, verts[i * ring:(i + 1) * ring].mean(axis=0)])
        for j in range(ring):
            j1 = (j + 1) % ring
            a, b = i * ring + j, i * ring + j1
            faces.append((c, b, a) if sign < 0 else (c, a, b))
    faces = np.array(faces, dtype=int)
    if _signed_volume(verts, faces) < 0:
        faces = faces[:, ::-1].copy()
    return verts, faces


def _signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def rigid_body_parameters(M6) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass kg, COM c (3,) m, inertia about the COM (3, 3) kg·m²) of a 6×6 rigid-body mass matrix.

    ``M6`` is about the body origin in order (x, y, z, rx, ry, rz):
    [[m I, −m S(c)], [m S(c), I_o]], S(c) the cross-product matrix.  HullError if it is not one.
    """
    M6 = np.asarray(M6, dtype=float)
    if M6.shape != (6, 6) or not np.all(np.isfinite(M6)):
        raise HullError(f"rigid-body mass matrix must be finite (6, 6), got shape {M6.shape}")
    m = M6[0, 0]
    if not (m > 0 and np.allclose(np.diag(M6[:3, :3]), m, rtol=1e-12) and np.allclose(M6[:3, :3], m * np.eye(3))):
        raise HullError("rigid-body mass matrix must have m·I in its translational block")
    S = M6[3:, :3] / m
    c = np.array([S[2, 1], S[0, 2], S[1, 0]])
    Sc = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    if not np.allclose(S, Sc, atol=1e-12 * max(1.0, np.abs(c).max())) or not np.allclose(M6[:3, 3:], -m * Sc):
        raise HullError("rigid-body mass matrix coupling blocks are not −m S(c) / m S(c)")
    Io = 0.5 * (M6[3:, 3:] + M6[3:, 3:].T)
    Ig = Io - m * (float(c @ c) * np.eye(3) - np.outer(c, c))  # parallel-axis theorem
    lam, V = np.linalg.eigh(Ig)
    if lam.min() <= 0:
        raise HullError(f"inertia about the COM is not positive definite: {lam}")
    if lam[2] > lam[0] + lam[1]:
        # no body has a principal moment above the sum of the other two (a flat plate is the limit), and MuJoCo
        # refuses one (MSS's tanker.frc: I_zz 1.0 % above I_xx + I_yy): the hull gets the nearest body's, the
        # largest moment lowered to just below the sum (1 ppm inside: MuJoCo's check sees its own round-off),
        # axes and the other two kept; the frequency-domain solve and the filter model keep the data's
        new = (lam[0] + lam[1]) * (1.0 - 1e-6)
        LOG.warning("hull: the largest principal moment of inertia about the CG, %.6g kg m^2, exceeds the sum of the "
                    "other two (%.6g) by %.2g %%, which no body has: the MuJoCo hull's is lowered to the sum",
                    lam[2], lam[0] + lam[1], 100 * (lam[2] / (lam[0] + lam[1]) - 1))
        Ig = (V * np.array([lam[0], lam[1], new])) @ V.T
    return float(m), c, Ig


def build_hull_spec(*, M6, length: float, beam: float, draft: float, block_coefficient: float,
                    dt: float = 0.01) -> mujoco.MjSpec:
    """An ``MjSpec`` with the hull body (free joint, mass/inertia from ``M6``), hull mesh and sea plane.

    ``M6`` (6, 6) rigid-body mass matrix about the origin (SI); lengths in m; ``dt`` physics step, s.
    """
    m, c, Ig = rigid_body_parameters(M6)
    spec = mujoco.MjSpec()
    spec.modelname = "shipcast_hull"
    spec.option.timestep = float(dt)
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.stat.extent = float(length)
    spec.stat.center = [0.0, 0.0, 0.0]
    verts, faces = hull_mesh(length=length, beam=beam, draft=draft, block_coefficient=block_coefficient)
    mesh = spec.add_mesh()
    mesh.name = "hull_form"
    mesh.uservert = verts.ravel().tolist()
    mesh.userface = faces.ravel().tolist()
    sea = spec.worldbody.add_geom()
    sea.name = "sea_surface"
    sea.type = mujoco.mjtGeom.mjGEOM_PLANE
    sea.size = [3.0 * length, 3.0 * length, 0.1 * length]
    sea.rgba = [0.10, 0.30, 0.55, 0.55]
    sea.contype = 0
    sea.conaffinity = 0
    light = spec.worldbody.add_light()
    light.pos = [0.0, 0.0, 2.0 * length]
    light.dir = [0.0, 0.0, -1.0]
    body = spec.worldbody.add_body()
    body.name = HULL_BODY
    body.pos = [0.0, 0.0, 0.0]
    body.explicitinertial = True
    body.mass = m
    body.ipos = c.tolist()
    body.fullinertia = [Ig[0, 0], Ig[1, 1], Ig[2, 2], Ig[0, 1], Ig[0, 2], Ig[1, 2]]
    body.add_freejoint().name = "hull_free"
    g = body.add_geom()
    g.name = "hull_geom"
    g.type = mujoco.mjtGeom.mjGEOM_MESH
    g.meshname = "hull_form"
    g.rgba = [0.55, 0.57, 0.60, 1.0]
    g.contype = 0
    g.conaffinity = 0
    g.mass = 0.0
    site = body.add_site()
    site.name = "origin"
    cam = spec.worldbody.add_camera()
    cam.name = "quarter"
    cam.pos = [-0.9 * length, -0.9 * length, 0.45 * length]
    cam.mode = mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODY
    cam.targetbody = HULL_BODY
    return spec


def build_hull_model(*, dt: float = 0.01, data=None) -> mujoco.MjModel:
    """The DD-963 hull as a compiled ``MjModel`` (for stepping and for EGL rendering).

    Mass properties from ``shipcast.models.hydro.rigid_body_mass_matrix`` and main particulars
    from the vessel data file; ``dt`` is the physics step in s.  Replay a run by writing
    ``TruthRecord.qpos[k]`` into ``MjData.qpos`` and calling ``mujoco.mj_forward``.
    """
    from ..models.dd963.hydro import rigid_body_mass_matrix
    from ..hydro.dd963 import load_dd963

    d = load_dd963() if data is None else data
    p = d.particulars
    spec = build_hull_spec(M6=rigid_body_mass_matrix(d), length=p["length"], beam=p["beam"], draft=p["draft"],
                           block_coefficient=p["block_coefficient"], dt=dt)
    return spec.compile()
