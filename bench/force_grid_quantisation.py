"""What the (heading, ωm) grid of adaptive-kf's fitted force filters costs: the force filters fitted at the
nearest grid node against those fitted at the exact design point, over the exact filters' own band, weighted
by the exact encounter spectrum (as fitted_forces weights its fit), at the worst offsets (half a step in φ
and half a ratio in ωm).

    PYTHONPATH=src python bench/force_grid_quantisation.py

Prints, per group and DOF, √(Σ S|H_node − H_exact|² / Σ S|H_exact|²) on the exact point's fit band
(H_exact: the truth's exact transfer function, fitted_forces.exact_force_transfer), for the fit at the point
itself and at the node.
"""

from __future__ import annotations

import math

import numpy as np

from shipcast.models.fit.fitted_forces import exact_force_transfer, fitted_forces
from shipcast.models.cache.force_filter_cache import ForceGrid
from shipcast.sea.rational_spectrum import exact_encounter_density

U = {"sway-roll-yaw": 15.5 * 0.3048, "heave-pitch": 21 * 0.3048}


def weighted_error(ff, group, *, speed, heading, wm, band):
    we = np.linspace(band[0], band[1], 400)
    alpha = speed * math.cos(heading) * wm / 9.80665
    S = exact_encounter_density(we / wm, alpha)
    H = exact_force_transfer(group, we, speed=speed, heading=heading, wm=wm)
    Hf = ff.transfer(we)
    return np.sqrt((S[:, None] * np.abs(Hf - H) ** 2).sum(0) / (S[:, None] * np.abs(H) ** 2).sum(0))


def main():
    g = ForceGrid()
    print("| group | design point (φ°, ωm) | node (φ°, ωm) | weighted error, fit at the point | at the node |")
    print("|---|---|---|---|---|")
    for group, phis in (("sway-roll-yaw", (45.0, 60.0, 80.0)), ("heave-pitch", (0.0, 30.0))):
        for phi_d in phis:
            for wm0 in (0.5, 0.72, 1.0):
                # the worst offset: half a step in φ (towards beam) and half a ratio in ωm
                phi = math.radians(phi_d) + 0.5 * g.phi_step_rad * 0.999
                i_phi, i_wm = g.node(math.radians(phi_d), wm0)
                wm = g.point(i_phi, i_wm)[1] * g.wm_ratio ** 0.4995
                pn, wn = g.quantise(phi, wm)
                exact = fitted_forces(group, speed=U[group], heading=phi, wm=wm)
                node = fitted_forces(group, speed=U[group], heading=pn, wm=wn)
                e0 = weighted_error(exact, group, speed=U[group], heading=phi, wm=wm, band=exact.band)
                e1 = weighted_error(node, group, speed=U[group], heading=phi, wm=wm, band=exact.band)
                print(f"| {group} | {math.degrees(phi):.2f}, {wm:.4f} | {math.degrees(pn):.1f}, {wn:.4f} | "
                      f"{', '.join(f'{v:.4f}' for v in e0)} | {', '.join(f'{v:.4f}' for v in e1)} |", flush=True)


if __name__ == "__main__":
    main()
