"""Coordinate frames of hydrodynamic data (Fossen & Smogeli 2004, section 2.1).

shipcast's vessel databases are expressed in the **body frame** b of Fossen (2002):
x forward, y to starboard, z down, generalized coordinates ordered
``(surge, sway, heave, roll, pitch, yaw)``.  Strip-theory and panel programs write
their data in a program-specific *data frame*; this module turns data-frame
quantities into body-frame ones (eqs 28–40) and moves them between reference points
with the screw transformation H(r) (eqs 12–14).

Pure math: no file I/O.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "rot_x", "rot_y", "rot_z", "skew", "screw", "data_to_h_transform",
    "R_VERES", "R_SEAWAY", "T_VERES", "T_SEAWAY",
    "rotate_matrix", "rotate_vector", "veres_cg_in_body", "veres_motion_point",
    "matrix_to_point", "force_to_point", "motion_to_point",
]


def rot_x(phi: float) -> np.ndarray:
    """Principal rotation about x by ``phi`` rad, eq (6)."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(theta: float) -> np.ndarray:
    """Principal rotation about y by ``theta`` rad, eq (6)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(psi: float) -> np.ndarray:
    """Principal rotation about z by ``psi`` rad, eq (6)."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(r) -> np.ndarray:
    """Skew-symmetric S(r) with S(r) a = r × a, eq (12); ``r`` (3,) in m."""
    x, y, z = np.asarray(r, dtype=float).reshape(3)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def screw(r) -> np.ndarray:
    """Screw transformation H(r) = [[I, S(r)ᵀ], [0, I]], eq (13).

    ν_P = H(r) ν_O is the generalized velocity at the point P = O + r (eq 14), r (3,)
    in body axes, m.  Forces move the other way: τ_O = H(r)ᵀ τ_P.
    """
    H = np.eye(6)
    H[:3, 3:] = skew(r).T
    return H


def data_to_h_transform(R: np.ndarray) -> np.ndarray:
    """6×6 T = blockdiag(R, R) of eq (28) for a data-to-h rotation ``R`` (3×3, SO(3))."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"R must be 3x3, got shape {R.shape}")
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-12) or not np.isclose(np.linalg.det(R), 1.0):
        raise ValueError("R must be a rotation matrix in SO(3) (orthogonal, det = +1), eq (4)")
    T = np.zeros((6, 6))
    T[:3, :3] = R
    T[3:, 3:] = R
    return T


#: VERES data frame (x aft, y starboard, z up) to h/b axes: R_{y,π}, eq (36)
R_VERES = np.round(rot_y(np.pi))
#: SEAWAY data frame (x forward, y port, z up) to h/b axes: R_{x,π}, eq (40)
R_SEAWAY = np.round(rot_x(np.pi))
T_VERES = data_to_h_transform(R_VERES)  # = diag(-1, 1, -1, -1, 1, -1)
T_SEAWAY = data_to_h_transform(R_SEAWAY)  # = diag(1, -1, -1, 1, -1, -1)


def rotate_matrix(T: np.ndarray, X: np.ndarray) -> np.ndarray:
    """X* = T X Tᵀ over the last two axes (eqs 29–32); ``X`` (..., 6, 6)."""
    return np.einsum("ik,...kl,jl->...ij", T, np.asarray(X), T)


def rotate_vector(T: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """τ* = T τ over the last axis (eq 33); ``tau`` (..., 6), real or complex."""
    return np.einsum("ij,...j->...i", T, np.asarray(tau))


def veres_cg_in_body(*, lco: float, vco: float, lcg: float, vcg: float) -> np.ndarray:
    """r_g^b of eq (37): CG relative to the body origin O, in b axes (m).

    ``lco``/``lcg`` are measured from Lpp/2, positive aft (VERES output convention);
    ``vco``/``vcg`` from the baseline, positive up.
    """
    return np.array([lco - lcg, 0.0, vco - vcg])


def veres_motion_point(*, lco: float, vco: float, lcg: float, vcg: float, draught: float | None = None) -> np.ndarray:
    """r_w^b: VERES motion point W relative to O; at G (eq 38) or, given ``draught``, at T (eq 39)."""
    if draught is None:
        return veres_cg_in_body(lco=lco, vco=vco, lcg=lcg, vcg=vcg)
    return np.array([lco - lcg, 0.0, vco - draught])


def matrix_to_point(X: np.ndarray, r) -> np.ndarray:
    """A 6×6 hydrodynamic matrix about O moved to P = O + r: X_P = H(r)⁻ᵀ X_O H(r)⁻¹.

    Valid for inertia, added mass, damping and linear restoring (a linear change of
    generalized coordinates, ν_P = H(r) ν_O).  ``X`` (..., 6, 6); H(r)⁻¹ = H(−r).
    """
    Hi = screw(-np.asarray(r, dtype=float))
    return np.einsum("ki,...kl,lj->...ij", Hi, np.asarray(X), Hi)


def force_to_point(tau: np.ndarray, r) -> np.ndarray:
    """A force/moment vector given about O, expressed about P = O + r: τ_P = H(r)⁻ᵀ τ_O."""
    Hi = screw(-np.asarray(r, dtype=float))
    return np.einsum("ji,...j->...i", Hi, np.asarray(tau))


def motion_to_point(eta: np.ndarray, r) -> np.ndarray:
    """Small motions about O seen at P = O + r: η_P = H(r) η_O, eq (14) linearised."""
    return np.einsum("ij,...j->...i", screw(r), np.asarray(eta))
