"""Read raw ShipX/VERES transfer-function files (.re1 motions, .re8 wave-excitation forces).

File layout (VERES 4.02, as in ``models/s175/``), whitespace separated after 6 title lines::

    rho g
    Lpp B T
    LCG VCG                       (LCG from Lpp/2 positive aft, VCG above baseline, m)
    NVEL NHEAD NFREQ NDOF
    for each velocity:   U sinkage trim x_mot z_mot   (m/s, m, deg, m, m: the motion point)
      for each heading:  beta_VERES                    (deg)
        for each freq:   omega                         (rad/s)
          NDOF lines:    idof Re Im                    (per unit wave amplitude)

Units: .re1 translations m/m, rotations rad/m; .re8 forces N/m, moments N·m/m.
Axes: VERES x aft, y starboard, z up (eq 36), converted here with T_VERES.
Heading: VERES's angle β_V is π − β of shipcast/MSS (established in
tests/test_vessel_veres.py: the MSS .mat built from these files is exactly β = π − β_V,
and the long-wave limit surge → −i cos β, sway → −i sin β holds only with that reading).
Time convention: e^{+iωt} (the equation of motion with +iωB reproduces .re1 from .re8).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..database import VesselDatabase, VesselDataError
from .. import frames

LOG = logging.getLogger(__name__)

__all__ = ["VeresTransferFunctions", "read_veres_tf", "read_veres_hyd", "load_veres"]


@dataclass(frozen=True)
class VeresTransferFunctions:
    """One .re1/.re8 file as read, still in VERES axes and headings.

    ``values`` complex (nu, nh, nw, 6); ``headings_deg`` VERES β_V; ``motion_point`` (nu, 2)
    the (x from Lpp/2 aft, z above BL) of each speed's reference point, m.
    """

    title: str
    rho: float
    g: float
    lpp: float
    beam: float
    draught: float
    lcg: float
    vcg: float
    velocities: np.ndarray
    headings_deg: np.ndarray
    freqs: np.ndarray
    values: np.ndarray
    motion_point: np.ndarray


def _tokens(path: Path) -> tuple[str, list[str]]:
    lines = path.read_text(errors="replace").splitlines()
    if len(lines) < 11:
        raise VesselDataError(f"{path.name}: too short for a VERES transfer-function file ({len(lines)} lines)")
    return lines[0].strip(), " ".join(lines[6:]).split()


def read_veres_tf(path: str | Path) -> VeresTransferFunctions:
    """Parse a VERES .re1 or .re8 file (see the module docstring for the layout)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"VERES file not found: {path}")
    title, tok = _tokens(path)
    pos = 0

    def take(n: int, what: str) -> list[float]:
        nonlocal pos
        if pos + n > len(tok):
            raise VesselDataError(f"{path.name}: file ended early while reading {what}")
        try:
            vals = [float(t) for t in tok[pos:pos + n]]
        except ValueError as exc:
            raise VesselDataError(f"{path.name}: non-numeric entry while reading {what}: {exc}") from None
        pos += n
        if not np.all(np.isfinite(vals)):
            raise VesselDataError(f"{path.name}: NaN/inf while reading {what}")
        return vals

    rho, g = take(2, "rho, g")
    lpp, beam, draught = take(3, "Lpp, B, T")
    lcg, vcg = take(2, "LCG, VCG")
    nv, nh, nf, nd = (int(x) for x in take(4, "NVEL NHEAD NFREQ NDOF"))
    if min(nv, nh, nf) < 1 or nd != 6:
        raise VesselDataError(f"{path.name}: bad sizes NVEL={nv} NHEAD={nh} NFREQ={nf} NDOF={nd} (NDOF must be 6)")
    vel = np.zeros(nv)
    mp = np.zeros((nv, 2))
    hd = np.zeros((nv, nh))
    fr = np.zeros((nv, nh, nf))
    X = np.zeros((nv, nh, nf, nd), dtype=complex)
    for iv in range(nv):
        u, _sink, _trim, xm, zm = take(5, f"velocity line {iv + 1}")
        vel[iv], mp[iv] = u, (xm, zm)
        for ih in range(nh):
            hd[iv, ih] = take(1, f"heading {ih + 1} of velocity {iv + 1}")[0]
            for jf in range(nf):
                fr[iv, ih, jf] = take(1, f"frequency {jf + 1}")[0]
                block = np.array(take(3 * nd, f"DOF lines at velocity {iv + 1}, heading {ih + 1}, frequency {jf + 1}"))
                block = block.reshape(nd, 3)
                if not np.array_equal(block[:, 0], np.arange(1, nd + 1)):
                    raise VesselDataError(
                        f"{path.name}: DOF indices {block[:, 0].astype(int).tolist()} at velocity {iv + 1}, heading "
                        f"{ih + 1}, frequency {jf + 1}; expected 1..{nd} (file misaligned?)")
                X[iv, ih, jf] = block[:, 1] + 1j * block[:, 2]
    if pos != len(tok):
        raise VesselDataError(f"{path.name}: {len(tok) - pos} unread values after the last block (sizes in header wrong?)")
    if not (np.allclose(hd, hd[:1]) and np.allclose(fr, fr[:1, :1])):
        raise VesselDataError(f"{path.name}: headings or frequencies differ between blocks")
    freqs, heads = fr[0, 0], hd[0]
    for nm, arr, unit in (("frequencies", freqs, "rad/s"), ("headings", heads, "deg"), ("velocities", vel, "m/s")):
        if arr.size > 1 and not np.all(np.diff(arr) > 0):
            raise VesselDataError(f"{path.name}: {nm} ({unit}) are not strictly increasing: {arr.tolist()}")
    return VeresTransferFunctions(title=title, rho=rho, g=g, lpp=lpp, beam=beam, draught=draught, lcg=lcg, vcg=vcg,
                                  velocities=vel, headings_deg=heads, freqs=freqs, values=X, motion_point=mp)


def read_veres_hyd(path: str | Path) -> dict[str, float]:
    """Values marked '*' (applied in the calculation) from a VERES .hyd data-check file, SI.

    Returns keys ``displacement_kg``, ``r44``, ``r55``, ``r66``, ``r46`` (m) and ``vcg``,
    ``lcg_from_ap``, ``gm_t``, ``gm_l`` (m) when present.
    """
    path = Path(path)
    keys = {"Displacement": "displacement_kg", "Roll radius": "r44", "Pitch radius": "r55", "Yaw radius": "r66",
            "Roll-yaw radius": "r46", "Vertical center of gravity": "vcg", "Longitudinal center of gravity": "lcg_from_ap",
            "Transverse metacentric": "gm_t", "Longitudinal metacentric": "gm_l"}
    out: dict[str, float] = {}
    for line in path.read_text(errors="replace").splitlines():
        for label, key in keys.items():
            if line.strip().startswith(label):
                nums = [t.rstrip("*") for t in line.split() if t.rstrip("*").replace(".", "", 1).replace("-", "", 1).isdigit()]
                if nums:
                    val = float(nums[-1])
                    out[key] = val * 1000.0 if key == "displacement_kg" else val  # tonnes -> kg
    for need in ("displacement_kg", "r44", "r55", "r66"):
        if need not in out:
            raise VesselDataError(f"{path.name}: no {need} found in the .hyd file")
    return out


def load_veres(*, re1: str | Path | None = None, re8: str | Path | None = None, hyd: str | Path | None = None,
               mass_kg: float | None = None, radii_m: tuple[float, float, float] | None = None,
               name: str | None = None) -> VesselDatabase:
    """A ``VesselDatabase`` from raw VERES files: RAOs only (A, B need the .re7 file).

    Quantities are converted to b axes (T_VERES, eq 36), headings to β = π − β_VERES, and
    the reference point is VERES's motion point.  MRB is built about that point from the
    .hyd file (or ``mass_kg`` and ``radii_m`` = (r44, r55, r66) in m) with eqs (42)–(44).
    """
    if re1 is None and re8 is None:
        raise ValueError("load_veres needs re1= (motions) and/or re8= (forces)")
    paths = {k: Path(p) for k, p in (("motion_rao", re1), ("force_rao", re8)) if p is not None}
    tfs = {k: read_veres_tf(p) for k, p in paths.items()}
    ref = next(iter(tfs.values()))
    for k, tf in tfs.items():
        for attr in ("velocities", "headings_deg", "freqs", "motion_point"):
            a, b = np.asarray(getattr(tf, attr)), np.asarray(getattr(ref, attr))
            if a.shape != b.shape or not np.allclose(a, b):
                raise VesselDataError(f"{paths[k].name}: {attr} differ from those of {next(iter(paths.values())).name} "
                                      "(inconsistent grids)")
    if hyd is not None:
        h = read_veres_hyd(hyd)
        mass_kg, radii_m = h["displacement_kg"], (h["r44"], h["r55"], h["r66"])
    if mass_kg is None or radii_m is None:
        raise ValueError("load_veres needs hyd= or both mass_kg= (kg) and radii_m= (r44, r55, r66 in m) for MRB")
    if not np.allclose(ref.motion_point, ref.motion_point[:1]):
        raise VesselDataError("the VERES motion point changes with speed; shipcast needs one reference point")
    xm, zm = ref.motion_point[0]
    r_cg = np.array([xm - ref.lcg, 0.0, zm - ref.vcg])  # CG relative to the motion point, b axes (eq 37)
    Ic = np.diag([mass_kg * r ** 2 for r in radii_m])
    mrb = np.zeros((6, 6))
    mrb[:3, :3] = mass_kg * np.eye(3)
    S = frames.skew(r_cg)
    mrb[:3, 3:] = -mass_kg * S
    mrb[3:, :3] = mass_kg * S
    mrb[3:, 3:] = Ic - mass_kg * S @ S  # eq (44)
    beta = np.pi - np.radians(ref.headings_deg)
    order = np.argsort(beta)
    raos = {k: frames.rotate_vector(frames.T_VERES, tf.values)[:, order] for k, tf in tfs.items()}
    main = {"Lpp": ref.lpp, "B": ref.beam, "T": ref.draught, "lcg_aft_of_midship": ref.lcg, "vcg_above_bl": ref.vcg}
    return VesselDatabase(
        name=name or Path(re1 or re8).stem, freqs=ref.freqs, headings=beta[order], velocities=ref.velocities,
        mrb=mrb, r_cg=r_cg, rho=ref.rho, g=ref.g,
        reference=f"VERES motion point ({xm:g} m aft of Lpp/2, {zm:g} m above BL); b axes x fwd, y stbd, z down",
        main=main, source=", ".join(str(p) for p in (re1, re8, hyd) if p is not None),
        notes=("VERES axes -> b axes with T = diag(-1, 1, -1, -1, 1, -1) (eq 36)",
               "VERES heading beta_V -> beta = pi - beta_V (0 following, pi head seas)"),
        **raos)
