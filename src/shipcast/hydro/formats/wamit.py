"""Read WAMIT's own output files into a ``VesselDatabase``; write the ``.frc``/``.gdf`` inputs a set needs.

A WAMIT set shares one stem (``ship.1``, ``ship.3``, ``ship.hst``); the geometry ``.gdf`` and the
force-control ``.frc`` are named in WAMIT's ``.pot``/``.cfg`` and may have other stems: the
loader takes them as arguments, else the file of the same stem, else the only one in the folder.

Files (WAMIT User Manual, ch. 4; the default output with periods in the first column):

* ``.1``  ``PER I J Ā_ij B̄_ij``: added mass and damping, I the force mode and J the motion mode
  (A_ij − iB_ij/ω = ρ∬ n_i φ_j dS).  PER = −1 is ω = 0 and PER = 0 is ω = ∞ (Ā only);
  A_ij = Ā ρ L^k and B_ij = B̄ ρ ω L^k, k = 3 + (number of rotational indices among i, j).
* ``.3`` (or ``.2``, Haskind; either may be gzipped, ``ship.3.gz``) ``PER β I |X̄| arg X̄ Re X̄ Im X̄``:
  exciting force per unit wave amplitude; X_i = X̄ ρ g L^m, m = 2 for forces and 3 for moments.  Re/Im are read (the phase
  column has 3 decimals of a degree only).
* ``.hst``  ``I J C̄_ij``: hydrostatic restoring, C_ij = C̄ ρ g L^k, k = 2 + (rotational indices).
* ``.gdf``: line 2 ``ULEN GRAV`` (the length scale L, m, and g, m/s²), line 3 ``ISX ISY``
  (planes of symmetry), line 4 ``NPAN``, then 4 vertices (m) per panel.  The panels give
  ``main``'s Lpp (x extent), B (y extent) and T (depth below z = 0) unless passed.
* ``.frc``, alternative 1 (``VCG``; radii of gyration ``XPRDCT`` (m) about the body axes; mass
  ρ∇, ∇ from ``mass_kg=`` or the ``.out`` file's volumes) or alternative 2 (``RHO``;
  ``XCG YCG ZCG``; ``IMASS`` and the 6×6 mass matrix about the origin; ``IDAMP`` and external
  damping, kept as ``viscous_damping``; ``ISTIF`` and external stiffness, kept in ``extras``).
  Off-diagonal radii give I_ij = m r_ij |r_ij|.

Conversions to shipcast (``database.py``): WAMIT's body axes (x forward, y port, z up) → b axes
with T = diag(1, −1, −1, 1, −1, −1) (R_x(π)); WAMIT's wave heading β_W (propagation angle from
x toward +y, port) → β = −β_W (mod 2π); time e^{+iωt} as shipcast (no conjugate).  The
reference point stays the WAMIT origin; ``r_cg`` is the CG from the ``.frc``.

* ``.out`` (the run's printed output): read for ULEN, GRAV and the volumes; and where the set has no ``.1`` (MSS's
  tanker: the run wrote none), for the added mass and damping of its "ADDED-MASS [AND DAMPING] COEFFICIENTS"
  tables, the exciting forces of its DIFFRACTION (else HASKIND) tables where there is no ``.3``/``.2`` (phases in
  the whole degrees it prints: ±0.87 % of each force), and the restoring of its header where there is no
  ``.hst`` (5 digits).

Frequencies of the ``.1`` file that the ``.3`` file lacks are dropped, with a note; a ``.3``
frequency that the ``.1`` file lacks is an inconsistent-grid error.
"""

from __future__ import annotations

import gzip
import logging
import re
import tomllib
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ...units import UnitError, parse_quantity
from .. import frames
from ..database import VesselDatabase, VesselDataError, _axis, _grid_index
from ..external.roll_damping import check_roll_damping_ratio

LOG = logging.getLogger(__name__)

__all__ = ["load_wamit", "read_wamit_gdf_header", "write_wamit_frc", "write_wamit_gdf", "WAMIT_SUFFIXES",
           "WAMIT_OPTION_KEYS", "wamit_options", "load_vessel_file",
           "vessel_file_max_fit_error", "check_max_fit_error", "MAX_FIT_ERROR_LIMIT"]

#: suffixes of a WAMIT set that ``load_database`` routes here
WAMIT_SUFFIXES = (".1", ".2", ".3", ".hst", ".frc", ".gdf", ".out")
_ROT = np.array([0, 0, 0, 1, 1, 1])


def _text(path: Path) -> str:
    """The text of ``path``; a ``.gz`` file is decompressed (a large ``.3`` may be stored gzipped)."""
    if path.suffix.lower() == ".gz":
        try:
            with gzip.open(path, "rb") as f:
                return f.read().decode(errors="replace")
        except (OSError, EOFError) as exc:
            raise VesselDataError(f"{path.name}: not a readable gzip file ({exc})") from None
    return path.read_text(errors="replace")


def _rows(path: Path, *, ncols: tuple[int, ...], what: str) -> list[list[float]]:
    """Numeric rows of a WAMIT numeric output file; each must have one of ``ncols`` columns."""
    if not path.is_file():
        raise FileNotFoundError(f"WAMIT {what} file not found: {path}")
    rows = []
    for n, line in enumerate(_text(path).splitlines(), start=1):
        tok = line.split()
        if not tok:
            continue
        if len(tok) not in ncols:
            raise VesselDataError(f"{path.name}: line {n} has {len(tok)} columns, expected {' or '.join(map(str, ncols))} "
                                  f"({what})")
        try:
            vals = [float(t) for t in tok]
        except ValueError:
            raise VesselDataError(f"{path.name}: line {n} is not numeric ({what}): {line.strip()[:60]!r}") from None
        if not all(np.isfinite(vals)):
            raise VesselDataError(f"{path.name}: line {n} has NaN/inf ({what})")
        rows.append(vals)
    if not rows:
        raise VesselDataError(f"{path.name}: no data ({what})")
    return rows


def _mode(x: float, path: Path, line_what: str) -> int:
    i = int(x)
    if i != x or not 1 <= i <= 6:
        raise VesselDataError(f"{path.name}: mode index {x:g} in {line_what}; shipcast reads rigid-body modes 1..6")
    return i - 1


def _read_1(path: Path) -> tuple[dict[float, np.ndarray], dict[float, np.ndarray]]:
    """{PER: Ā (6, 6)} and {PER: B̄ (6, 6)} (nondimensional, I row = force mode) of a ``.1`` file."""
    A: dict[float, np.ndarray] = {}
    B: dict[float, np.ndarray] = {}
    seen: set = set()
    for row in _rows(path, ncols=(4, 5), what="added mass and damping PER I J A [B]"):
        per = row[0]
        i, j = _mode(row[1], path, f"PER {per:g}"), _mode(row[2], path, f"PER {per:g}")
        if (per, i, j) in seen:
            raise VesselDataError(f"{path.name}: PER {per:g} I {i + 1} J {j + 1} appears twice")
        seen.add((per, i, j))
        if per < 0 and per != -1.0:
            raise VesselDataError(f"{path.name}: period {per:g} s: only -1 (ω = 0) may be negative")
        A.setdefault(per, np.zeros((6, 6)))[i, j] = row[3]
        if per > 0:
            if len(row) != 5:
                raise VesselDataError(f"{path.name}: PER {per:g} I {i + 1} J {j + 1} has no damping column")
            B.setdefault(per, np.zeros((6, 6)))[i, j] = row[4]
    return A, B


_OUT_BLOCK = re.compile(r"^\s*Wave period (?:\(sec\)\s*=\s*([-+0-9.eE]+)|=\s*(infinite|zero))", re.M)
_OUT_HEADING = re.compile(r"^\s*Wave Heading \(deg\)\s*:\s*([-+0-9.eE]+)\s*$")


def _read_out(path: Path) -> tuple[dict[float, np.ndarray], dict[float, np.ndarray],
                                   tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
    """What a WAMIT ``.out`` prints per period (a run that left no ``.1``, as MSS's tanker): {PER: Ā}, {PER: B̄}
    (PER −1 for "Wave period = infinite", 0 for "zero") and the exciting forces (periods, β_W, X̄) as
    :func:`_read_3` returns them, from the DIFFRACTION table (else HASKIND), X̄ from |X̄| and the phase in the
    whole degrees the ``.out`` prints; None without force tables.  Nondimensional, as the ``.1`` and ``.3``."""
    text = _text(path)
    marks = list(_OUT_BLOCK.finditer(text))
    A: dict[float, np.ndarray] = {}
    B: dict[float, np.ndarray] = {}
    forces: dict[str, dict[tuple[float, float, int], complex]] = {"DIFFRACTION": {}, "HASKIND": {}}
    for k, m in enumerate(marks):
        per = float(m.group(1)) if m.group(1) else (-1.0 if m.group(2) == "infinite" else 0.0)
        body = text[m.end():marks[k + 1].start() if k + 1 < len(marks) else len(text)]
        table, beta = None, None
        for line in body.splitlines():
            up = line.strip().upper()
            if up.startswith("ADDED-MASS"):
                table, beta = "AB", None
                A.setdefault(per, np.zeros((6, 6)))
                if per > 0:
                    B.setdefault(per, np.zeros((6, 6)))
                continue
            if "EXCITING FORCES AND MOMENTS" in up:
                table = "DIFFRACTION" if up.startswith("DIFFRACTION") else "HASKIND" if up.startswith("HASKIND") else None
                beta = None
                continue
            h = _OUT_HEADING.match(line)
            if h:
                beta = float(h.group(1))
                continue
            if up[:1].isalpha() and not up.startswith("I "):  # another section (RAOs, drift forces): not read
                table = None
                continue
            tok = line.split()
            try:
                vals = [float(t) for t in tok]
            except ValueError:
                continue
            if table == "AB" and len(tok) in (3, 4) and vals[0].is_integer() and vals[1].is_integer():
                i, j = _mode(vals[0], path, f"period {per:g}"), _mode(vals[1], path, f"period {per:g}")
                A[per][i, j] = vals[2]
                if per > 0:
                    if len(tok) != 4:
                        raise VesselDataError(f"{path.name}: period {per:g} s, I {i + 1} J {j + 1}: no damping column")
                    B[per][i, j] = vals[3]
            elif table in forces and beta is not None and len(tok) == 3 and vals[0].is_integer():
                forces[table][(per, beta, _mode(vals[0], path, f"period {per:g} heading {beta:g}"))] = (
                    vals[1] * np.exp(1j * np.radians(vals[2])))
    if not any(p > 0 for p in B):
        raise VesselDataError(f"{path.name}: no 'ADDED-MASS AND DAMPING COEFFICIENTS' table under a 'Wave period (sec)' "
                              "header: not a WAMIT .out of a radiation run")
    table = forces["DIFFRACTION"] or forces["HASKIND"]
    if not table:
        return A, B, None
    return A, B, _force_grid([(per, beta, i, x) for (per, beta, i), x in table.items()], path)


def _restoring_from_out(path: Path) -> np.ndarray | None:
    """C̄ (6, 6) from the ``.out`` header's "C(3,3),C(3,4),C(3,5):" lines (5 digits; the ``.hst`` has 7), or None:
    the upper triangle as printed, (3,4), (3,5), (4,5) mirrored (hydrostatic, symmetric) and C(6,4), C(6,5) left 0
    as the ``.hst`` of the same run has them (the yaw terms of the CG's and CB's offsets)."""
    text = _text(path)
    C = np.zeros((6, 6))
    found = False
    for cols, m in ((((2, 2), (2, 3), (2, 4)), re.search(r"C\(3,3\),C\(3,4\),C\(3,5\):(.*)", text)),
                    (((3, 3), (3, 4), (3, 5)), re.search(r"C\(4,4\),C\(4,5\),C\(4,6\):(.*)", text)),
                    (((4, 4), (4, 5)), re.search(r"C\(5,5\),C\(5,6\):(.*)", text))):
        if m is None:
            continue
        try:
            vals = [float(t) for t in m.group(1).split()[:len(cols)]]
        except ValueError:
            raise VesselDataError(f"{path.name}: hydrostatic line not numeric: {m.group(0).strip()[:60]!r}") from None
        for (i, j), v in zip(cols, vals):
            C[i, j] = v
        found = True
    if not found:
        return None
    for i, j in ((2, 3), (2, 4), (3, 4)):
        C[j, i] = C[i, j]
    return C


def _read_3(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Periods (s, increasing), β_W (deg, as in the file order) and X̄ complex (nper, nbeta, 6)."""
    rows = _rows(path, ncols=(7,), what="exciting force PER BETA I MOD PHA RE IM")
    return _force_grid([(r[0], r[1], _mode(r[2], path, f"PER {r[0]:g} BETA {r[1]:g}"), r[5] + 1j * r[6]) for r in rows],
                       path)


def _force_grid(entries, path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(periods increasing, β_W deg, X̄ (nper, nbeta, 6)) from ``entries`` (PER, β_W, mode 0..5, X̄) of ``path``
    (a ``.3``/``.2``, or an ``.out``'s force tables): each (PER, β_W, mode) once, and every period with every
    heading of every mode the file gives."""
    pers = np.unique([e[0] for e in entries])
    betas = np.unique([e[1] for e in entries])
    if np.any(pers <= 0):
        raise VesselDataError(f"{path.name}: exciting-force periods must be > 0 s, got {pers[pers <= 0][0]:g}")
    X = np.zeros((pers.size, betas.size, 6), dtype=complex)
    filled = np.zeros(X.shape, dtype=bool)
    for per, beta, k, x in entries:
        p_, b_ = np.searchsorted(pers, per), np.searchsorted(betas, beta)
        if filled[p_, b_, k]:
            raise VesselDataError(f"{path.name}: PER {per:g} BETA {beta:g} I {k + 1} appears twice")
        X[p_, b_, k], filled[p_, b_, k] = x, True
    holes = filled.any(axis=(0, 1))[None, None, :] & ~filled
    if holes.any():
        p_, b_, k = (int(x) for x in np.argwhere(holes)[0])
        raise VesselDataError(f"{path.name}: no line for PER {pers[p_]:g} BETA {betas[b_]:g} I {k + 1} "
                              "(every period needs every heading and mode)")
    return pers, betas, X


def _read_hst(path: Path) -> np.ndarray:
    C = np.zeros((6, 6))
    for row in _rows(path, ncols=(3,), what="hydrostatics I J C"):
        C[_mode(row[0], path, "I"), _mode(row[1], path, "J")] = row[2]
    return C


def read_wamit_gdf_header(path: str | Path) -> dict:
    """ULEN (m), GRAV (m/s²), ISX, ISY and the panel vertices (npan, 4, 3) m of a low-order ``.gdf``."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"WAMIT geometry file not found: {path}")
    lines = path.read_text(errors="replace").splitlines()
    try:
        ulen, grav = (float(t) for t in lines[1].split()[:2])
        isx, isy = (int(float(t)) for t in lines[2].split()[:2])
        npan = int(float(lines[3].split()[0]))
    except (IndexError, ValueError):
        raise VesselDataError(f"{path.name}: not a low-order WAMIT .gdf (lines 2-4 must be 'ULEN GRAV', 'ISX ISY', "
                              "'NPAN')") from None
    if not (np.isfinite(ulen) and ulen > 0):
        raise VesselDataError(f"{path.name}: ULEN must be a length > 0 m, got {ulen!r}")
    if not (np.isfinite(grav) and 9.0 < grav < 10.5):
        raise VesselDataError(f"{path.name}: GRAV must be gravity in m/s^2, got {grav!r}")
    try:
        v = np.array(" ".join(lines[4:]).split(), dtype=float)
    except ValueError:
        raise VesselDataError(f"{path.name}: non-numeric panel vertices") from None
    if v.size != npan * 12 or not np.all(np.isfinite(v)):
        raise VesselDataError(f"{path.name}: NPAN = {npan} needs {npan * 12} finite vertex coordinates, got {v.size}")
    return {"ulen": ulen, "g": grav, "isx": isx, "isy": isy, "panels": v.reshape(npan, 4, 3)}


def _read_frc(path: Path) -> dict:
    """The mass properties of a ``.frc`` file (either alternative), dimensional, WAMIT axes."""
    if not path.is_file():
        raise FileNotFoundError(f"WAMIT force-control file not found: {path}")
    lines = [ln.split() for ln in path.read_text(errors="replace").splitlines()[1:] if ln.strip()]

    def nums(k: int, n: int, what: str) -> list[float]:
        if k >= len(lines) or len(lines[k]) < n:
            raise VesselDataError(f"{path.name}: line {k + 2} should hold {what} ({n} numbers)")
        try:
            vals = [float(t) for t in lines[k][:n]]
        except ValueError:
            raise VesselDataError(f"{path.name}: line {k + 2} ({what}) is not numeric") from None
        if not all(np.isfinite(vals)):
            raise VesselDataError(f"{path.name}: line {k + 2} ({what}) has NaN/inf")
        return vals

    nums(0, 1, "IOPTN")
    if len(lines) > 3 and len(lines[3]) >= 3:  # alternative 1: VCG, then XPRDCT's three rows
        vcg = nums(1, 1, "VCG")[0]
        xprdct = np.array([nums(2 + r, 3, f"XPRDCT row {r + 1}") for r in range(3)])
        return {"alt": 1, "r_cg": np.array([0.0, 0.0, vcg]), "radii": xprdct}
    rho = nums(1, 1, "RHO")[0]
    r_cg = np.array(nums(2, 3, "XCG YCG ZCG"))
    out = {"alt": 2, "rho": rho, "r_cg": r_cg}
    k = 3
    for flag, key in (("IMASS", "mass"), ("IDAMP", "damping"), ("ISTIF", "stiffness")):
        f = int(nums(k, 1, flag)[0])
        k += 1
        if f == 1:
            out[key] = np.array([nums(k + r, 6, f"{key} matrix row {r + 1}") for r in range(6)])
            k += 6
    if "mass" not in out:
        raise VesselDataError(f"{path.name}: IMASS = 0: no mass matrix (shipcast needs the body's 6x6 mass matrix)")
    return out


def _complete_couplings(M: np.ndarray, r_cg: np.ndarray, name: str) -> tuple[np.ndarray, str | None]:
    """The 6×6 mass matrix of an alternative-2 ``.frc`` (about the origin, WAMIT axes) with its translation-rotation
    blocks checked against the file's own CG: they must be −m S(r_cg) and m S(r_cg) (a rigid body).  An entry the
    file leaves 0 where the CG gives m·x (MSS's tanker.frc omits M_26 = M_62 = m x_g) is completed from the CG, and
    the returned note says which; an entry that disagrees otherwise is a VesselDataError naming it."""
    M = np.array(M, dtype=float)
    m = M[0, 0]
    if not (m > 0 and np.allclose(M[:3, :3], m * np.eye(3), rtol=1e-9, atol=1e-9 * m)):
        raise VesselDataError(f"{name}: the mass matrix's translational block must be m I (m > 0), got "
                              f"{np.round(M[:3, :3], 6).tolist()} kg")
    want = np.zeros((6, 6))
    want[:3, 3:], want[3:, :3] = -m * frames.skew(r_cg), m * frames.skew(r_cg)
    tol = 1e-6 * m * max(1.0, float(np.abs(r_cg).max()))
    bad = np.argwhere(np.abs(M - want) > tol)
    bad = bad[(bad[:, 0] < 3) != (bad[:, 1] < 3)]  # the coupling blocks only
    if not bad.size:
        return M, None
    wrong = [(i, j) for i, j in bad if M[i, j] != 0.0]
    if wrong:
        i, j = wrong[0]
        raise VesselDataError(f"{name}: mass matrix entry M_{i + 1}{j + 1} = {M[i, j]:.6g} disagrees with the rigid body "
                              f"its mass {m:.6g} kg and CG {np.round(r_cg, 6).tolist()} m give ({want[i, j]:.6g})")
    for i, j in bad:
        M[i, j] = want[i, j]
    which = ", ".join(f"M_{i + 1}{j + 1}" for i, j in bad)
    return M, (f"{name}: the mass matrix leaves {which} at 0 where its CG {np.round(r_cg, 6).tolist()} m gives "
               f"{', '.join(f'{want[i, j]:.6g}' for i, j in bad)} kg m: completed from the CG")


def _find(stem: Path, suffix: str, given: str | Path | None, *, required: bool, what: str) -> Path | None:
    if given is not None:
        return Path(given)
    p = stem.with_name(stem.name + suffix)
    if p.is_file():
        return p
    others = sorted(stem.parent.glob(f"*{suffix}"))
    if len(others) == 1:
        return others[0]
    if required:
        raise VesselDataError(f"{stem.name}: WAMIT set needs the {what} file {stem.name}{suffix} (or pass it)"
                              + (f"; found {len(others)} {suffix} files in the folder" if others else ""))
    return None


def _volume_from_out(stem: Path) -> float | None:
    out = stem.with_name(stem.name + ".out")
    if not out.is_file():
        return None
    m = re.search(r"Volumes \(VOLX,VOLY,VOLZ\):\s*([-+0-9.eE]+)\s+([-+0-9.eE]+)\s+([-+0-9.eE]+)", out.read_text(errors="replace"))
    return None if m is None else float(np.mean([float(x) for x in m.groups()]))


def _scales_from_out(stem: Path) -> tuple[float, float] | None:
    """(ULEN m, GRAV m/s²) of the ``.out`` file's header, or None."""
    out = stem.with_name(stem.name + ".out")
    if not out.is_file():
        return None
    m = re.search(r"Gravity:\s*([-+0-9.eE]+)\s+Length scale:\s*([-+0-9.eE]+)", out.read_text(errors="replace"))
    return None if m is None else (float(m.group(2)), float(m.group(1)))


def _stem(path: Path) -> Path:
    if path.suffix.lower() == ".gz":
        path = path.with_suffix("")
    return path.with_suffix("") if path.suffix.lower() in WAMIT_SUFFIXES + (".4",) else path


def load_wamit(path: str | Path, *, gdf: str | Path | None = None, frc: str | Path | None = None,
               rho: float | None = None, mass_kg: float | None = None, lpp: float | None = None,
               beam: float | None = None, draught: float | None = None, ulen: float | None = None,
               g: float | None = None, name: str | None = None) -> VesselDatabase:
    """A ``VesselDatabase`` from a WAMIT output set (module doc): ``path`` is the stem or any file of it.

    ``gdf``/``frc``: the geometry and force-control files when their stems differ.  ``rho``
    (kg/m³): for an alternative-1 ``.frc`` (default 1025, noted).  ``mass_kg``: ρ∇ for an
    alternative-1 ``.frc`` without ``.out``.  ``lpp``/``beam``/``draught`` (m): the particulars,
    else the ``.gdf`` panels' extents.  A set without a low-order ``.gdf`` (a geometry given by a
    subroutine, IGDEF < 0, or a high-order spline file): ULEN (m) and GRAV (m/s²) from ``ulen``/``g``,
    else the ``.out`` header, and the particulars must be passed.  Units: SI; the reference point is
    the WAMIT origin.
    """
    stem = _stem(Path(path))
    p1 = stem.with_name(stem.name + ".1")
    pout = stem.with_name(stem.name + ".out")
    from_out = not p1.is_file() and pout.is_file()
    if not p1.is_file() and not from_out:
        raise FileNotFoundError(f"WAMIT added-mass file not found: {p1} (a WAMIT set needs its .1 file, or the "
                                f"{pout.name} of its run)")
    p3 = next((q for q in (stem.with_name(stem.name + s) for s in (".3", ".3.gz", ".2", ".2.gz")) if q.is_file()), None)
    phst = stem.with_name(stem.name + ".hst")
    pfrc = _find(stem, ".frc", frc, required=True, what="force-control (mass properties)")
    out_scales = _scales_from_out(stem)
    pgdf = _find(stem, ".gdf", gdf, required=False, what="geometry (ULEN, GRAV)")
    if pgdf is not None and ulen is None and g is None:
        geo = read_wamit_gdf_header(pgdf)
        L, g_, scale_src = geo["ulen"], geo["g"], pgdf.name
    else:
        geo = None
        L0, g0 = out_scales if out_scales is not None else (None, None)
        L, g_ = (ulen if ulen is not None else L0), (g if g is not None else g0)
        scale_src = "the arguments" if out_scales is None else f"{stem.name}.out"
        if L is None or g_ is None:
            raise VesselDataError(f"{stem.name}: WAMIT set needs the geometry (ULEN, GRAV) file {stem.name}.gdf, or "
                                  f"its {stem.name}.out, or ulen= (m) and g= (m/s^2) (a set whose geometry is a "
                                  f"subroutine has no .gdf); got ulen={ulen!r}, g={g!r}")
        if not (np.isfinite(L) and L > 0):
            raise VesselDataError(f"{stem.name}: ULEN must be a length > 0 m, got {L!r}")
        if not (np.isfinite(g_) and 9.0 < g_ < 10.5):
            raise VesselDataError(f"{stem.name}: g must be gravity in m/s^2, got {g_!r}")
        missing = [k for k, v in (("lpp", lpp), ("beam", beam), ("draught", draught)) if v is None]
        if missing:
            raise VesselDataError(f"{stem.name}: no low-order .gdf to take the particulars from; pass "
                                  f"{', '.join(m_ + '= (m)' for m_ in missing)}")
    g = float(g_)
    fr = _read_frc(pfrc)
    notes = [f"WAMIT set {stem.name}: nondimensional values scaled with rho, g = {g:g} m/s^2 and ULEN = {L:g} m "
             f"(from {scale_src})", f"mass properties from {pfrc.name} (alternative {fr['alt']})"]
    if fr["alt"] == 2:
        rho_ = fr["rho"]
        if rho is not None and not np.isclose(rho, rho_):
            raise ValueError(f"rho = {rho!r} kg/m^3 disagrees with {pfrc.name}'s RHO = {rho_:g}")
        M, fixed = _complete_couplings(fr["mass"], fr["r_cg"], pfrc.name)
        if fixed:
            LOG.warning("%s", fixed)
            notes.append(fixed)
    else:
        rho_ = 1025.0 if rho is None else float(rho)
        if rho is None:
            notes.append("alternative-1 .frc carries no RHO: 1025 kg/m^3 assumed")
        vol = _volume_from_out(stem)
        m = mass_kg if mass_kg is not None else (None if vol is None else rho_ * vol)
        if m is None:
            raise VesselDataError(f"{pfrc.name}: an alternative-1 .frc gives no mass; pass mass_kg= (kg) or keep the "
                                  f"WAMIT .out file beside {p1.name}")
        R = fr["radii"]
        S = frames.skew(fr["r_cg"])
        M = np.zeros((6, 6))
        M[:3, :3] = m * np.eye(3)
        M[:3, 3:], M[3:, :3] = -m * S, m * S
        M[3:, 3:] = m * R * np.abs(R)
        notes.append("alternative-1 .frc: XCG = YCG = 0, inertia m r_ij |r_ij| about the body axes")
    if not (np.isfinite(rho_) and 500 < rho_ < 2000):
        raise VesselDataError(f"{pfrc.name}: RHO must be a water density in kg/m^3, got {rho_!r}")
    r_cg_w = fr["r_cg"]

    # .1: limits and the finite periods
    out_forces = None
    if from_out:  # a run that left no .1: its .out's tables (and its forces where there is no .3/.2)
        A1, B1, out_forces = _read_out(pout)
        p1 = pout
        notes.append(f"no {stem.name}.1: added mass and damping from {pout.name}"
                     + ("" if p3 is not None or out_forces is None
                        else "; exciting forces from its tables (phases in whole degrees, as it prints them)"))
    else:
        A1, B1 = _read_1(p1)
    k_ab = 3 + _ROT[:, None] + _ROT[None, :]
    per1 = np.array(sorted(p for p in A1 if p > 0))
    if per1.size < 2:
        raise VesselDataError(f"{p1.name}: {per1.size} positive periods; need >= 2")
    missing_b = [p for p in per1 if p not in B1]
    if missing_b:
        raise VesselDataError(f"{p1.name}: period {missing_b[0]:g} s has no damping")
    w1 = 2 * np.pi / per1[::-1]  # increasing ω
    try:
        _axis("frequencies", w1, unit="rad/s")
    except VesselDataError as exc:
        raise VesselDataError(f"{p1.name}: {exc}") from None
    A = np.array([A1[p] for p in per1[::-1]]) * rho_ * L ** k_ab
    B = np.array([B1[p] for p in per1[::-1]]) * rho_ * w1[:, None, None] * L ** k_ab
    lim = {}
    if -1.0 in A1:
        lim["added_mass_zero"] = A1[-1.0] * rho_ * L ** k_ab
    if 0.0 in A1:
        lim["added_mass_inf"] = A1[0.0] * rho_ * L ** k_ab
    for key, what in (("added_mass_zero", "PER -1 (ω = 0)"), ("added_mass_inf", "PER 0 (ω = ∞)")):
        if key not in lim:
            notes.append(f"{p1.name} has no {what}")
    T = frames.T_SEAWAY  # WAMIT x fwd, y port, z up -> b axes
    keep = np.ones(w1.size, dtype=bool)
    force = headings = None
    if p3 is not None or out_forces is not None:
        per3, beta_w, X = _read_3(p3) if p3 is not None else out_forces
        p3 = p3 if p3 is not None else pout
        w3 = 2 * np.pi / per3[::-1]
        idx = _grid_index(w3, w1, name="frequencies", where=p3.name, grid_name=f"the {p1.name} frequencies")
        keep[:] = False
        keep[idx] = True
        if not keep.all():
            notes.append(f"{p3.name} lacks {np.round(w1[~keep], 4).tolist()} rad/s of {p1.name}: dropped")
        beta = np.mod(-np.radians(beta_w), 2 * np.pi)
        order = np.argsort(beta)
        if np.any(np.diff(beta[order]) <= 0):
            raise VesselDataError(f"{p3.name}: headings coincide modulo 360 deg: {beta_w.tolist()}")
        m_f = 2 + _ROT
        Xd = X[::-1][:, order] * rho_ * g * L ** m_f  # (nw, nh, 6), increasing ω
        force = frames.rotate_vector(T, Xd).transpose(1, 0, 2)[None]
        headings = beta[order]
        notes.append(f"exciting forces from {p3.name}; WAMIT heading β_W -> β = -β_W (mod 360°)")
    else:
        headings = np.array([0.0])
        notes.append("no .3/.2 file: no force RAOs")
    C = None
    Cbar = _read_hst(phst) if phst.is_file() else (_restoring_from_out(pout) if pout.is_file() else None)
    if Cbar is not None:
        C = Cbar * rho_ * g * L ** (2 + _ROT[:, None] + _ROT[None, :])
        if not phst.is_file():
            notes.append(f"no {phst.name}: hydrostatic restoring from the {pout.name} header (5 digits)")
            phst = pout
    extras = {}
    Bv = None
    if "damping" in fr:
        Bv = np.broadcast_to(frames.rotate_matrix(T, fr["damping"]), (1, int(keep.sum()), 6, 6))
        notes.append(f"{pfrc.name} external damping kept as viscous_damping (constant)")
    if "stiffness" in fr:
        extras["frc.external_stiffness"] = frames.rotate_matrix(T, fr["stiffness"])
        notes.append(f"{pfrc.name} external stiffness kept in extras, not added to C")
    # particulars from the panels (symmetry planes double the half given)
    ext = {}
    if geo is not None:
        P = geo["panels"].reshape(-1, 3)
        ext = {"Lpp": (2 * np.abs(P[:, 0]).max() if geo["isx"] == 1 else np.ptp(P[:, 0])),
               "B": (2 * np.abs(P[:, 1]).max() if geo["isy"] == 1 else np.ptp(P[:, 1])),
               "T": float(-P[:, 2].min())}
    main = {}
    for key, given in (("Lpp", lpp), ("B", beam), ("T", draught)):
        val = float(given) if given is not None else float(ext[key])
        if not (np.isfinite(val) and val > 0):
            where = pgdf.name if given is None else stem.name
            raise VesselDataError(f"{where}: particular {key} = {val!r} m is not > 0; pass it")
        main[key] = val
    if geo is not None and (lpp is None or beam is None or draught is None):
        notes.append(f"particulars from the {pgdf.name} panels (x, y extents; depth below z = 0): "
                     f"Lpp {main['Lpp']:g} m, B {main['B']:g} m, T {main['T']:g} m")
    mv = lambda X: frames.rotate_matrix(T, X)[None]  # noqa: E731
    try:
        db = VesselDatabase(
            name=name or stem.name, freqs=w1[keep], headings=headings, velocities=[0.0],
            mrb=frames.rotate_matrix(T, M), r_cg=frames.R_SEAWAY @ r_cg_w, rho=rho_, g=g,
            reference="WAMIT origin (x fwd, y port, z up); b axes x fwd, y stbd, z down",
            added_mass=mv(A[keep]), damping=mv(B[keep]), restoring=None if C is None else mv(C),
            viscous_damping=Bv, force_rao=force, main=main, extras=extras,
            source=", ".join(dict.fromkeys(str(q) for q in (p1, p3, phst if C is not None else None,
                                                            pgdf if geo is not None else None, pfrc) if q is not None)),
            notes=tuple(notes + ["WAMIT axes (x fwd, y port, z up) -> b axes with T = diag(1,-1,-1,1,-1,-1)"]),
            **{k: mv(X) for k, X in lim.items()})
    except VesselDataError as exc:
        raise VesselDataError(f"{stem.name} (WAMIT): {exc}") from None
    LOG.info("loaded WAMIT set %s: %d freqs, %d headings", stem.name, db.freqs.size, db.headings.size)
    return db


# ----------------------------------------------------------------------------- what a set lacks, from a table
#: the ``[vessel.wamit]`` keys (a scenario's or a vessel file's): key -> (load_wamit argument, quantity kind)
WAMIT_OPTION_KEYS = {"ulen": ("ulen", "length"), "g": ("g", "acceleration"), "rho": ("rho", "density"),
                     "mass": ("mass_kg", "mass"), "lpp": ("lpp", "length"), "beam": ("beam", "length"),
                     "draught": ("draught", "length")}


def wamit_options(table: Mapping[str, Any], *, where: str = "vessel.wamit") -> dict[str, float]:
    """``load_wamit``'s keyword arguments (SI) from a ``[vessel.wamit]`` table of quantities with units
    (``ulen = "1m"``, ``g = "9.81m/s^2"``, ``rho = "1025kg/m^3"``, ``mass = "1.0e8kg"``, ``lpp``, ``beam``,
    ``draught`` in m; a bare number is SI).  VesselDataError naming ``where.key`` and the value otherwise."""
    if not isinstance(table, Mapping):
        raise VesselDataError(f"{where}: expected a table of {', '.join(WAMIT_OPTION_KEYS)}, got {table!r}")
    out = {}
    for key, raw in table.items():
        if key not in WAMIT_OPTION_KEYS:
            raise VesselDataError(f"{where}.{key}: unknown key; allowed keys here: {', '.join(WAMIT_OPTION_KEYS)}")
        arg, kind = WAMIT_OPTION_KEYS[key]
        try:
            v = parse_quantity(raw, kind, name=f"{where}.{key}")
        except UnitError as exc:
            raise VesselDataError(str(exc)) from None
        if not v > 0:
            raise VesselDataError(f"{where}.{key}: must be > 0, got {raw!r}")
        out[arg] = v
    return out


#: the largest ``[vessel] max_fit_error`` a vessel file may give: a force fit that misses its database by half its
#: spectrum-weighted force is no model of it
MAX_FIT_ERROR_LIMIT = 0.5


def check_max_fit_error(value, *, where: str = "vessel.max_fit_error") -> float:
    """``value`` as a float in (0, ``MAX_FIT_ERROR_LIMIT``] (a fraction of the force, -): the largest spectrum-weighted
    force-fit error the vessel's filter models accept (``build_database_model``'s ``max_fit_error``, default 0.3);
    VesselDataError naming ``where`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise VesselDataError(f"{where}: expected a number (a fraction of the force, e.g. 0.25), got {value!r}")
    if not 0.0 < value <= MAX_FIT_ERROR_LIMIT:
        raise VesselDataError(f"{where}: must be > 0 and <= {MAX_FIT_ERROR_LIMIT:g} (a fraction, not %), got "
                              f"{value!r}; the default is 0.3")
    return float(value)


def vessel_file_max_fit_error(path: str | Path) -> float | None:
    """The ``[vessel] max_fit_error`` of the vessel file ``path`` (checked by :func:`load_vessel_file`), or None."""
    path = Path(path)
    load_vessel_file(path)
    value = tomllib.loads(path.read_text())["vessel"].get("max_fit_error")
    return None if value is None else check_max_fit_error(value, where=f"{path.name}: vessel.max_fit_error")


def load_vessel_file(path: str | Path):
    """The database a vessel file names: a TOML file whose ``[vessel]`` table has ``file`` (a database file,
    relative to the vessel file) and, for a WAMIT set, a ``[vessel.wamit]`` table (:func:`wamit_options`)
    with what the set lacks, and optionally ``roll_damping_ratio`` (external roll damping, a fraction of critical:
    :mod:`shipcast.hydro.external.roll_damping`) and ``max_fit_error`` (a filter-model option, not the database's:
    :func:`vessel_file_max_fit_error`); a scenario file's ``[vessel]`` (``group`` besides) serves as one too.
    Returns ``(database path, load_wamit options, roll damping ratio or None)``; VesselDataError naming the
    file and key when the file is not such a table."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise VesselDataError(f"{path.name}: cannot read the vessel file ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise VesselDataError(f"{path.name}: not valid TOML ({exc})") from None
    vt = data.get("vessel")
    if not isinstance(vt, Mapping) or not isinstance(vt.get("file"), str) or not vt["file"].strip():
        raise VesselDataError(f"{path.name}: a vessel file needs a [vessel] table with file = \"PATH\" (a database "
                              "file, relative to it); the DD-963 of the report is chosen by [vessel] name = \"dd963\" "
                              "in a scenario")
    extra = sorted(set(vt) - {"file", "wamit", "group", "roll_damping_ratio", "max_fit_error"})  # group: a scenario's
    if extra:
        raise VesselDataError(f"{path.name}: vessel.{extra[0]}: unknown key; allowed keys here: file, wamit, "
                              "roll_damping_ratio, max_fit_error, group")
    ratio = vt.get("roll_damping_ratio")
    if ratio is not None:
        ratio = check_roll_damping_ratio(ratio, where=f"{path.name}: vessel.roll_damping_ratio")
    if vt.get("max_fit_error") is not None:
        check_max_fit_error(vt["max_fit_error"], where=f"{path.name}: vessel.max_fit_error")
    target = Path(vt["file"])
    target = target if target.is_absolute() else path.parent / target
    opts = wamit_options(vt["wamit"], where=f"{path.name}: vessel.wamit") if "wamit" in vt else {}
    if opts and _stem(target) == target:
        raise VesselDataError(f"{path.name}: vessel.wamit: only for a WAMIT set (.1, .3, .hst …), not {target.name}")
    return target, opts, ratio


# ----------------------------------------------------------------------------- writers (inputs of a set)
def write_wamit_frc(path: str | Path, *, rho: float, r_cg, mass_matrix, title: str = "shipcast") -> Path:
    """A ``.frc`` in alternative 2: ``rho`` kg/m³, ``r_cg`` (3,) m and ``mass_matrix`` (6, 6) about the
    WAMIT origin, WAMIT axes (x fwd, y port, z up); no external damping or stiffness."""
    M = np.asarray(mass_matrix, dtype=float).reshape(6, 6)
    r = np.asarray(r_cg, dtype=float).reshape(3)
    lines = [title, "1 0 1 0 0 0 0 0 0", f"{rho:.10e}", " ".join(f"{x:.10e}" for x in r), "1"]
    lines += [" ".join(f"{x:.10e}" for x in row) for row in M]
    lines += ["0", "0", "0", "0"]  # IDAMP, ISTIF, NBETAH, NFIELD
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


def write_wamit_gdf(path: str | Path, panels, *, ulen: float = 1.0, g: float = 9.81, isx: int = 0, isy: int = 0,
                    title: str = "shipcast") -> Path:
    """A low-order ``.gdf``: ``panels`` (npan, 4, 3) vertices in m, WAMIT axes; ``ulen`` m, ``g`` m/s²."""
    V = np.asarray(panels, dtype=float)
    if V.ndim != 3 or V.shape[1:] != (4, 3):
        raise ValueError(f"panels must have shape (npan, 4, 3), got {V.shape}")
    lines = [title, f"{ulen:.10g} {g:.10g}", f"{int(isx)} {int(isy)}", f"{V.shape[0]}"]
    lines += [" ".join(f"{x:.10e}" for x in vtx) for vtx in V.reshape(-1, 3)]
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path
