"""Tables 2.1, 4.1 and 4.4 of the report, recomputed by the builders (registered for ``shipcast tables``)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from ...report_tables import Row, Table, register_table
from ...sea.shaping import table_2_1
from ...units import DEG, FT
from .builders import heave_pitch, sway_roll_yaw

__all__ = ["match_poles", "PRINTED_2_1", "PRINTED_4_1", "PRINTED_4_4"]

#: Table 2.1 as printed: (α, γ(α), β(α))
PRINTED_2_1 = [
    (0.0, 0.9538, 1.8861), (0.1, 1.0982, 1.6110), (0.2, 1.1809, 1.3827), (0.3, 1.2717, 1.2116),
    (0.4, 1.3626, 1.0785), (0.5, 1.4539, 0.9718), (0.6, 1.5448, 0.8845), (0.7, 1.6360, 0.8116),
    (0.8, 1.7272, 0.7498), (0.9, 1.8182, 0.6968), (1.0, 1.9095, 0.6509), (1.1, 2.0008, 0.6106),
    (1.2, 2.0918, 0.5750), (1.3, 2.1833, 0.5434), (1.4, 2.2744, 0.5150), (1.5, 2.3657, 0.4895),
    (1.6, 2.4567, 0.4664), (1.7, 2.5481, 0.4454), (1.8, 2.6395, 0.4262), (1.9, 2.7306, 0.4085),
    (2.0, 2.8218, 0.3923),
]


def _pairs(*vals):
    out = []
    for v in vals:
        out += [v, v.conjugate()] if v.imag else [v]
    return out


#: Table 4.1 (U = 21 ft/s, φ = 0°, H = 10 ft): printed poles at ωm = 0.72 and 0.52 rad/s
PRINTED_4_1 = {
    0.72: _pairs(-0.199 + 1.111j, -0.286 + 1.016j, -1.058 + 0j, -0.576 + 0.576j, -0.576 + 0.576j,
                 -0.863 + 0.863j, -0.863 + 0.863j, -0.863 + 0.863j),
    0.52: _pairs(-0.199 + 1.111j, -0.286 + 1.016j, -0.696 + 0j, -0.576 + 0.576j, -0.576 + 0.576j,
                 -0.571 + 0.571j, -0.571 + 0.571j, -0.571 + 0.571j),
}
#: Table 4.4 (U = 15.5 ft/s, φ = 45°): (H ft, ωm) -> printed poles ("SAME" expanded)
_SHIP_4_4 = (-0.223 + 0.873j, -0.335 + 0.588j, -0.260 + 0.440j, -0.00983 + 0.484j, -0.0204 + 0.0597j)
PRINTED_4_4 = {
    (10.0, 0.72): _pairs(*([-0.754 + 0.754j] * 3), *_SHIP_4_4),
    (12.0, 0.4807): _pairs(*([-0.470 + 0.470j] * 3), *_SHIP_4_4),
}


def match_poles(ours, printed) -> list[tuple[complex, complex]]:
    """Pair each printed pole with a distinct computed pole, minimising the total relative distance."""
    ours = np.asarray(ours)
    printed = np.asarray(printed)
    cost = np.abs(ours[None, :] - printed[:, None]) / np.abs(printed)[:, None]
    r, c = linear_sum_assignment(cost)
    return [(complex(ours[j]), complex(printed[i])) for i, j in zip(r, c)]


def _pole_rows(model, printed) -> list[tuple[complex, complex]]:
    return [(o, p) for o, p in match_poles(model.poles(), printed) if p.imag >= 0]


@register_table("Table 2.1")
def table_2_1_report() -> Table:
    ours = {round(a, 2): (g, b) for a, g, b in table_2_1()}
    rows = []
    for a, g, b in PRINTED_2_1:
        og, ob = ours[round(a, 2)]
        note = ""
        if a == 0.0:
            note = "printing error: at alpha = 0 the construction gives z* = 1 exactly and beta = 6.744 e^-1.25"
        elif a < 0.15:
            note = "printed gamma disagrees with the construction (beta agrees); treated as a printing error"
        rows.append(Row(label=f"{a:.2f}", ours=(og, ob), printed=(g, b), note=note))
    return Table(name="Table 2.1", title="Sea spectrum coefficients", columns=("gamma(alpha)", "beta(alpha)"),
                 rows=tuple(rows), conditions="alpha = U wm cos(phi) / g",
                 notes=("shipcast.sea.shaping.peak_match_coefficients",))


@register_table("Table 4.1")
def table_4_1() -> Table:
    rows = []
    for wm, printed in PRINTED_4_1.items():
        m = heave_pitch(speed=21 * FT, heading=0.0, hs=10 * FT, wm=wm)
        for o, p in _pole_rows(m, printed):
            rows.append(Row(label=f"wm={wm}", ours=(o,), printed=(p,)))
    return Table(name="Table 4.1", title="Poles of the heave, pitch model", columns=("pole (1/s)",),
                 rows=tuple(rows), conditions="U = 21 ft/s, heading 0 deg, H = 10 ft",
                 notes=("shipcast model --group heave-pitch --speed 21ft/s --heading 0 --hs 10ft --wm 0.72",))


@register_table("Table 4.4")
def table_4_4() -> Table:
    rows = []
    for (H, wm), printed in PRINTED_4_4.items():
        m = sway_roll_yaw(speed=15.5 * FT, heading=45 * DEG, hs=H * FT, wm=wm)
        for o, p in _pole_rows(m, printed):
            rows.append(Row(label=f"H={H:g}ft wm={wm}", ours=(o,), printed=(p,)))
    return Table(name="Table 4.4", title="Poles of the sway, roll, yaw model", columns=("pole (1/s)",),
                 rows=tuple(rows), conditions="U = 15.5 ft/s, heading 45 deg",
                 notes=("shipcast model --group sway-roll-yaw --speed 15.5ft/s --heading 45 --hs 10ft --wm 0.72",))
