"""Tables 4.2, 4.3 and 4.5 of the report, recomputed by the filter (registered for ``shipcast tables``).

Printed values are from the report's chapter 4 (seed ``000_2a9634f77c4ae099.txt``, Tables 4.2, 4.3, 4.5).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import brentq

from ...hydro.dd963 import load_dd963
from ...models import heave_pitch, sway_roll_yaw
from ...models.dd963.tables import PRINTED_4_1, PRINTED_4_4, match_poles
from ...report_tables import Row, Table, register_table
from ...units import DEG, FT
from ..kalman import design_continuous
from ..kalman.noise import report_noise
from .analyses import PredictionCurve, filter_sensitivity, mismatch_prediction_curve, prediction_error_curve

__all__ = ["SRY_NOMINAL", "HP_NOMINAL", "PRINTED_4_2", "PRINTED_4_5", "TABLE_4_3_CASES", "sry_filter", "hp_filter",
           "table_4_3_values", "table_4_2_investigation", "a01el_vp3_model",
           "a01el_vp3_intensity_ratio", "wm052_roll_alternatives", "pole_match_error", "chapter5_curves", "pole_map_data"]

#: the report's design points (chapter 4), SI
SRY_NOMINAL = dict(speed=15.5 * FT, heading=45 * DEG, hs=10 * FT, wm=0.72)
HP_NOMINAL = dict(speed=21 * FT, heading=0.0, hs=10 * FT, wm=0.72)
SRY_MEASURED = ("sway", "roll", "yaw")
HP_MEASURED = ("heave", "pitch")


def _pairs(*vals):
    out = []
    for v in vals:
        out += [v, v.conjugate()] if v.imag else [v]
    return out


#: Table 4.5: poles of the sway-roll-yaw Kalman filter (H = 10 ft, ωm = 0.72 rad/s)
PRINTED_4_5 = _pairs(-1.067 + 1.086j, -0.457 + 1.312j, -1.279 + 0.477j, -0.210 + 0.934j, -0.365 + 0.523j,
                     -0.087 + 0.446j, -0.159 + 0.165j, -0.0203 + 0.0595j)
#: Table 4.2: poles of the heave-pitch Kalman filter (U = 21 ft/s, 0°, H = 10 ft, ωm = 0.72 rad/s)
PRINTED_4_2 = _pairs(-1.289 + 0.540j, -1.134 + 1.033j, -1.340 + 0j, -0.903 + 0.728j, -0.777 + 1.376j,
                     -0.273 + 1.572j, -0.248 + 0.918j, -0.0936 + 0.0940j)

#: Table 4.3: (label, truth changes (SI), actual calibration, printed (sway ft, roll deg, yaw deg))
TABLE_4_3_CASES = (
    ("Basic case", {}, None, (0.241, 0.56, 0.0776)),
    ("U=20 ft/sec", {"speed": 20 * FT}, None, (0.245, 0.568, 0.0963)),
    ("wm=0.52 rad/sec", {"wm": 0.52}, None, (0.314, 0.91, 0.0858)),
    ("phi=60 deg", {"heading": 60 * DEG}, None, (0.296, 0.624, 0.112)),
    ("C(sway)=0.9", {}, {"sway": 0.9}, (0.255, 0.586, 0.081)),
    ("C(roll)=0.9", {}, {"roll": 0.9}, (0.247, 0.708, 0.0808)),
    ("C(yaw)=0.9", {}, {"yaw": 0.9}, (0.242, 0.56, 0.0777)),
    ("C(sway)=0.0", {}, {"sway": 0.0}, (0.518, 1.21, 0.1408)),
    ("C(roll)=0.0", {}, {"roll": 0.0}, (0.376, 4.08, 0.158)),
    ("C(yaw)=0.0", {}, {"yaw": 0.0}, (0.242, 0.563, 0.0785)),
)
PRINTED_4_3_RMS = (0.60, 4.56, 0.227)

#: why a row misses (established by :func:`wm052_roll_alternatives`; see notes/validation_estimation.md)
_MISS_REASON = {
    ("wm=0.52 rad/sec", "roll"): (
        "not reproduced: we believe the printed 0.91 is a misprint (or OCR misread) of 0.61: the same row's "
        "sway and yaw match to ~1 %, and no single change of the truth model (roll damping FBV, H, sea variant, "
        "noise scaling, speed-term frequency) reaches 0.91 deg without moving sway or yaw by > 5 % "
        "(see the alternatives in the notes)"),
}
PRINTED_WM052 = (0.314, 0.91, 0.0858)


def wm052_roll_alternatives() -> list[tuple[str, tuple[float, float, float]]]:
    """Candidate explanations of Table 4.3's ωm = 0.52 roll entry: [(label, (sway ft, roll deg, yaw deg))].

    Each changes one thing in the truth model (or the filter) and keeps the rest as in our row.
    The FBV entry solves for the truth roll-damping factor that gives the printed 0.91 deg.
    """
    filt = sry_filter()
    d0 = load_dd963()
    truth_pt = {**SRY_NOMINAL, "wm": 0.52}

    def row(truth, f=filt):
        s = filter_sensitivity(f, truth=truth, outputs=SRY_MEASURED, calibration_scales_noise=False)
        return _display(s.error_rms)

    def data(**kw):
        return dataclasses.replace(d0, sway_roll_yaw={**d0.sway_roll_yaw, **kw})

    fbv0 = float(d0.sway_roll_yaw["roll_damping_factor"])
    fbv = brentq(lambda x: row(sway_roll_yaw(**truth_pt, data=data(roll_damping_factor=x)))[1] - PRINTED_WM052[1],
                 0.5, fbv0, xtol=1e-4)
    w_st = float(d0.sway_roll_yaw["speed_term_wave_frequency"])
    f52 = sry_filter(wm=0.52)
    return [
        ("ours (truth wm = 0.52, all else nominal)", row(sway_roll_yaw(**truth_pt))),
        (f"truth roll damping FBV = {fbv:.2f} (solved for roll 0.91; nominal {fbv0:g})",
         row(sway_roll_yaw(**truth_pt, data=data(roll_damping_factor=fbv)))),
        ("truth roll damping FBV = 2", row(sway_roll_yaw(**truth_pt, data=data(roll_damping_factor=2.0)))),
        ("truth H = 12 ft", row(sway_roll_yaw(**{**truth_pt, "hs": 12 * FT}))),
        ("truth sea 'peak-match' variant", row(sway_roll_yaw(**truth_pt, sea_variant="peak-match"))),
        ("truth sea intensity pi*S0 (listing SRY, S0 ~ H^2/wm)", row(sway_roll_yaw(**truth_pt, noise_scaling="peak-S0"))),
        (f"truth speed terms at {w_st * 0.52 / 0.72:.3f} rad/s (0.425 x 0.52/0.72)",
         row(sway_roll_yaw(**truth_pt, data=data(speed_term_wave_frequency=w_st * 0.52 / 0.72)))),
        ("filter designed at 0.52 (no mismatch)", _display(f52.error_rms(SRY_MEASURED))),
        ("filter at 0.52 in the 0.72 sea (roles swapped)", row(filt.model, f52)),
    ]


def sry_filter(**changes):
    """The report's sway-roll-yaw continuous filter (V of chapter 4) at the nominal point (+ changes)."""
    m = sway_roll_yaw(**{**SRY_NOMINAL, **changes})
    return design_continuous(m, measured=SRY_MEASURED, V=report_noise("sway-roll-yaw"))


def hp_filter(*, model=None, V=None, **changes):
    """The report's heave-pitch continuous filter (V of chapter 4)."""
    m = heave_pitch(**{**HP_NOMINAL, **changes}) if model is None else model
    return design_continuous(m, measured=HP_MEASURED, V=report_noise("heave-pitch") if V is None else V)


def _display(err: dict) -> tuple[float, float, float]:
    return err["sway"] / FT, err["roll"] / DEG, err["yaw"] / DEG


def table_4_3_values() -> list[tuple[str, tuple[float, float, float], tuple[float, float, float]]]:
    """[(label, ours (ft, deg, deg), printed)] for the ten rows, plus the RMS row."""
    filt = sry_filter()
    out = []
    for label, changes, cal, printed in TABLE_4_3_CASES:
        truth = sway_roll_yaw(**{**SRY_NOMINAL, **changes}) if changes else filt.model
        # calibration scales the signal only: the report's c multiplies the motion, not the vibration noise
        s = filter_sensitivity(filt, truth=truth, outputs=SRY_MEASURED, calibration=cal,
                               calibration_scales_noise=False)
        out.append((label, _display(s.error_rms), printed))
    out.append(("RMS values of the motions (nominal case)", _display(filt.model.rms()), PRINTED_4_3_RMS))
    return out


def pole_match_error(ours, printed) -> np.ndarray:
    """|p_ours − p_printed| / |p_printed| for each printed pole, optimally paired (upper half plane)."""
    pairs = [(o, p) for o, p in match_poles(ours, printed) if p.imag >= 0]
    return np.array([abs(o - p) / abs(p) for o, p in pairs])


@register_table("Table 4.5")
def table_4_5() -> Table:
    filt = sry_filter()
    rows = tuple(Row(label=f"p{i + 1}", ours=(o,), printed=(p,))
                 for i, (o, p) in enumerate([(o, p) for o, p in match_poles(filt.poles(), PRINTED_4_5) if p.imag >= 0]))
    worst = float(pole_match_error(filt.poles(), PRINTED_4_5).max())
    return Table(name="Table 4.5", title="Poles of the sway, roll, yaw Kalman filter", columns=("pole (1/s)",),
                 rows=rows, conditions="U = 15.5 ft/s, heading 45 deg, H = 10 ft, wm = 0.72 rad/s; "
                                       "V = diag(0.1 ft^2, 2e-4 rad^2, 2e-4 rad^2); continuous CARE filter",
                 notes=(f"largest |ours - printed| / |printed| = {100 * worst:.2f} %",
                        "shipcast filter --group sway-roll-yaw --speed 15.5ft/s --heading 45 --hs 10ft --wm 0.72"))


def _wm052_notes() -> list[str]:
    out = [f"wm = 0.52 row, alternatives tried (sway ft, roll deg, yaw deg; printed {PRINTED_WM052}):"]
    for label, v in wm052_roll_alternatives():
        dev = ", ".join(f"{100 * (o / p - 1):+.0f} %" for o, p in zip(v, PRINTED_WM052))
        out.append(f"  {label}: {v[0]:.3f}, {v[1]:.3f}, {v[2]:.4f} ({dev})")
    return out


@register_table("Table 4.3")
def table_4_3() -> Table:
    rows = []
    for label, ours, printed in table_4_3_values():
        notes = [f"{dof}: {_MISS_REASON[(label, dof)]}" for dof in SRY_MEASURED if (label, dof) in _MISS_REASON]
        worst = max(abs(o / p - 1) for o, p in zip(ours, printed))
        note = "; ".join(notes) if notes else f"max deviation {100 * worst:.1f} %"
        rows.append(Row(label=label, ours=ours, printed=printed, note=note))
    rows.append(Row(label="Measurement noise intensity", ours=tuple(
        math.sqrt(v) / f for v, f in zip(report_noise("sway-roll-yaw").values(), (FT, DEG, DEG))),
        printed=(0.316, 0.81, 0.81), note="as RMS per unit bandwidth: (ft, deg, deg)"))
    return Table(name="Table 4.3", title="Sensitivity of the RMS error of sway, roll, yaw",
                 columns=("error sway (ft)", "error roll (deg)", "error yaw (deg)"), rows=tuple(rows),
                 conditions="filter designed at U = 15.5 ft/s, heading 45 deg, H = 10 ft, wm = 0.72 rad/s; "
                            "each row changes the truth model or the sensor calibration",
                 notes=(*_wm052_notes(), "stationary covariance of the augmented (truth, filter) system: one Lyapunov equation "
                        "(shipcast.estimation.filter_sensitivity)",
                        "calibration c multiplies the measured motion, not the noise (z = c y + v): with the "
                        "noise scaled too, the C=0.9 / C=0 rows are 3-6 % low; as printed, they match to 0.3 %",
                        "shipcast filter --group sway-roll-yaw --calibration roll=0.9; "
                        "shipcast filter --group sway-roll-yaw --truth-wm 0.52"))


def a01el_vp3_model(**changes):
    """The heave-pitch model driven as listing A01EL drives it (the Table 4.2 hypothesis).

    A01EL normalises the sea (eq 52: η = √S0·x1, x1 driven by white noise of intensity π, eq 50)
    and feeds the force filter with A(14,1) = VP3 = VP1·√S0, VP1 = OMN² = ω0² (the sea filter's
    frequency squared, the same VP1 that builds the sea block), where the listing computes
    ``SO = 1.25/4.*ZZ**2/OMM**5*BET``: eq 43's 1/ωm⁵, not eq 46's 1/ωm.  Our force filter takes
    x1 with unit gain (A(14,1) = 1), so the listing is our model with the sea-noise intensity

        W = π · ω0⁴ · S0_listing = (π S0_eq46) · (ω0/ωm)⁴,

    i.e. the ``peak-S0`` scaling of :mod:`shipcast.sea.shaping` times (ω0/ωm)⁴ = 2γ(α)⁴.
    The unmeasured output "eta" of the returned model is VP3·x1, not the wave height;
    heave and pitch (and so the filter) are those of the listing.  Nothing here is fitted.
    """
    pk = heave_pitch(**{**HP_NOMINAL, **changes, "noise_scaling": "peak-S0"})
    w0, wm = float(pk.meta["omega0"]), float(pk.meta["wm"])
    return dataclasses.replace(pk, W=pk.W * (w0 / wm) ** 4)


def a01el_vp3_intensity_ratio() -> float:
    """W of :func:`a01el_vp3_model` over our nominal (Var η = H²/16) W at the Table 4.2 point."""
    return float(a01el_vp3_model().W[0, 0] / heave_pitch(**HP_NOMINAL).W[0, 0])


def table_4_2_investigation() -> list[tuple[str, float, float, complex, float, float]]:
    """What was tried for Table 4.2: [(variant, worst and median relative pole distance,
    our slowest pole, heave error ft, pitch error deg)]. No variant is adopted."""
    base = heave_pitch(**HP_NOMINAL)
    Vr = report_noise("heave-pitch")
    pk = heave_pitch(**HP_NOMINAL, noise_scaling="peak-S0")
    w0, wm = float(pk.meta["omega0"]), float(pk.meta["wm"])
    variants = [
        ("nominal (V of ch. 4, sea Var = H^2/16)", dict(model=base)),
        ("wm = 0.73 (the text's value)", dict(wm=0.73)),
        ("sea filter 'listing' variant", dict(sea_variant="listing")),
        ("sea intensity from eq 46 peak S0", dict(noise_scaling="peak-S0")),
        ("A01EL: VP3 = w0^2 sqrt(S0), S0 with OMM**5, noise intensity pi (hypothesis)",
         dict(model=a01el_vp3_model())),
        ("A01EL: VP3 with S0 with OMM**5, unit noise intensity", dict(model=dataclasses.replace(
            pk, W=pk.W * (w0 / wm) ** 4 / math.pi))),
        ("A01EL: VP3 with eq 46's S0 (1/wm), intensity pi", dict(model=dataclasses.replace(pk, W=pk.W * w0 ** 4))),
        ("listing S0 (OMM**5) alone, no VP1 factor", dict(model=dataclasses.replace(pk, W=pk.W / wm ** 4))),
        ("non-minimum-phase zero omitted", dict(nmp_zeros=False)),
        ("V read as m^2 (0.75 m^2)", dict(model=base, V={"heave": 0.75, "pitch": Vr["pitch"]})),
        ("V heave x 0.1", dict(model=base, V={"heave": 0.1 * Vr["heave"], "pitch": Vr["pitch"]})),
        ("sea intensity W x 10", dict(model=dataclasses.replace(base, W=10 * base.W))),
        ("sea intensity W x 100", dict(model=dataclasses.replace(base, W=100 * base.W))),
    ]
    out = []
    for label, kw in variants:
        f = hp_filter(**kw)
        err = pole_match_error(f.poles(), PRINTED_4_2)
        p = f.poles()
        slow = complex(p[np.argmin(np.abs(p))])
        e = f.error_rms(HP_MEASURED)
        out.append((label, float(err.max()), float(np.median(err)), slow, e["heave"] / FT, e["pitch"] / DEG))
    return out


def slow_pair_intensity_factor() -> float:
    """Factor k on the sea-noise intensity W at which our slowest filter pole reaches |−0.0936+0.094i|."""
    base = heave_pitch(**HP_NOMINAL)
    target = abs(-0.0936 + 0.0940j)

    def gap(logk):
        f = hp_filter(model=dataclasses.replace(base, W=math.exp(logk) * base.W))
        return float(np.abs(f.poles()).min()) - target

    return math.exp(brentq(gap, 0.0, math.log(1000.0), xtol=1e-3))


def _upper_pairs(poles, printed=PRINTED_4_2):
    return {p: o for o, p in match_poles(poles, printed) if p.imag >= 0}


@register_table("Table 4.2")
def table_4_2() -> Table:
    nominal = _upper_pairs(hp_filter().poles())
    a01el = _upper_pairs(hp_filter(model=a01el_vp3_model()).poles())
    printed = [p for p in PRINTED_4_2 if p.imag >= 0]
    rows = []
    for i, p in enumerate(printed):
        d_a = abs(a01el[p] - p) / abs(p)
        rows.append(Row(label=f"p{i + 1}", ours=(nominal[p], a01el[p]), printed=(p, p),
                        note="not reproduced" + (f" (A01EL variant within {100 * d_a:.1f} %)" if d_a < 0.01 else "")))
    inv = table_4_2_investigation()
    ratio = a01el_vp3_intensity_ratio()
    k = slow_pair_intensity_factor()
    notes = ["NOT REPRODUCED. Continuous CARE filter with V = diag(0.75 ft^2, 3e-4 rad^2) on the 15-state model "
             "whose poles match Table 4.1. Column 1: our nominal sea intensity (Var eta = H^2/16). Column 2: the "
             "listing A01EL hypothesis: force filter fed by A(14,1) = VP3 = w0^2 sqrt(S0) with S0 = "
             f"1.25/4 H^2 beta / wm^5 (OMM**5) and the eq-50 noise intensity pi: {ratio:.2f}x our sea intensity.",
             "Variants tried (worst / median relative pole distance, slowest pole, RMS errors):"]
    for label, worst, med, slow, eh, ep in inv:
        notes.append(f"  {label}: {100 * worst:.0f} % / {100 * med:.1f} %, slowest {slow.real:.3f}{slow.imag:+.3f}i, "
                     f"errors {eh:.3f} ft {ep:.3f} deg")
    notes.append("The printed -0.0936+-0.094i pair sits where the filter mirrors the sea filter's double zero at s = 0; "
                 f"it moves towards 0 as the signal-to-noise ratio rises: {k:.1f}x our sea intensity puts it at that "
                 f"radius, {k / ratio:.1f}x more than the A01EL hypothesis gives.")
    dev = {p: abs(a01el[p] - p) / abs(p) for p in printed}
    notes.append("A01EL hypothesis, per printed pole: " + ", ".join(
        f"p{i + 1} {100 * dev[p]:.1f} %" for i, p in enumerate(printed)))
    fixed = printed[3]  # -0.903+0.728i: our pair near it does not move with the sea intensity
    base = heave_pitch(**HP_NOMINAL)
    track = {f: _upper_pairs(hp_filter(model=dataclasses.replace(base, W=f * base.W)).poles())[fixed]
             for f in (0.1, 1000.0)}
    dev_nom = {p: abs(nominal[p] - p) / abs(p) for p in printed}
    better = [f"p{i + 1}" for i, p in enumerate(printed) if dev[p] < dev_nom[p] - 0.005]
    worse = [f"p{i + 1}" for i, p in enumerate(printed) if dev[p] > dev_nom[p] + 0.005]
    Vr = report_noise("heave-pitch")
    vh = _upper_pairs(hp_filter(V={"heave": 0.1 * Vr["heave"], "pitch": Vr["pitch"]}).poles())[fixed]
    notes.append("Finding: the A01EL hypothesis (higher signal-to-noise than our variance scaling) brings "
                 f"{', '.join(better)} closer to the print and moves {', '.join(worse) or 'none'} away "
                 f"(median {100 * np.median(list(dev_nom.values())):.1f} % -> {100 * np.median(list(dev.values())):.1f} %), "
                 "but does not reproduce the table. "
                 f"The printed {fixed.real:.3f}+-{fixed.imag:.3f}i pair is out of reach of any sea intensity: ours "
                 f"is {track[0.1].real:.3f}+-{track[0.1].imag:.3f}i at 0.1x and {track[1000.0].real:.3f}"
                 f"+-{track[1000.0].imag:.3f}i at 1000x (set by the zeros of the heave/pitch channels and V's "
                 f"ratio, not by the sea's level: the 'V heave x 0.1' row moves it to {vh.real:.3f}+-{vh.imag:.3f}i). "
                 "No single sea intensity matches all poles; nothing is tuned or adopted.")
    rel = {}
    for lab, m in (("ours", heave_pitch(**HP_NOMINAL)), ("A01EL", a01el_vp3_model())):
        r, e = m.rms(), hp_filter(model=m).error_rms(HP_MEASURED)
        rel[lab] = (r["eta"], r["heave"], r["pitch"], e["heave"] / r["heave"], e["pitch"] / r["pitch"])
    a, o = rel["A01EL"], rel["ours"]
    notes.append(f"Physical reading: the A01EL scaling is our model driven by a sea of RMS elevation {a[0] / FT:.2f} ft "
                 f"(H = 4 rms = {4 * a[0] / FT:.1f} ft) instead of {o[0] / FT:.2f} ft for H = 10 ft: heave RMS "
                 f"{a[1] / FT:.2f} ft (ours {o[1] / FT:.2f} ft), pitch {a[2] / DEG:.2f} deg (ours {o[2] / DEG:.2f} deg). "
                 f"Its filter errors are {100 * a[3]:.0f} % / {100 * a[4]:.0f} % of the heave / pitch motion "
                 f"(ours {100 * o[3]:.0f} % / {100 * o[4]:.0f} %); the text calls the accuracy 'very good', which "
                 f"fits the higher signal-to-noise ratio better, but a heave RMS of {a[1] / FT:.2f} ft in a sea "
                 f"whose elevation RMS is {o[0] / FT:.2f} ft is not physical (heave follows long waves at most), "
                 "so the variance scaling stays the default.")
    notes.append("shipcast filter --group heave-pitch --speed 21ft/s --heading 0 --hs 10ft --wm 0.72")
    return Table(name="Table 4.2", title="Poles of the heave, pitch Kalman filter",
                 columns=("pole nominal (1/s)", "pole A01EL VP3 (1/s)"),
                 rows=tuple(rows), conditions="U = 21 ft/s, heading 0 deg, H = 10 ft, wm = 0.72 rad/s",
                 notes=tuple(notes))


def chapter5_curves(*, tmax: float = 30.0, dtau: float = 0.05) -> dict[str, list]:
    """The prediction-error curves of chapter 5, as {figure: [PredictionCurve, ...]}.

    * "5.6": heave, pitch (U = 21 ft/s, 0°), perfect state (eq 80a) and Kalman estimate (eq 80b);
    * "5.7": sway, roll, yaw (U = 15.5 ft/s, 45°), the same two;
    * "5.12"–"5.14": sway / roll / yaw, predictor at ωm = 0.72 in a 0.52 sea (perfect state), beside exact;
    * "5.15": heave, pitch, predictor without the non-minimum-phase zero, beside exact.
    """
    tau = np.linspace(0.0, tmax, int(round(tmax / dtau)) + 1)
    hp, sry = hp_filter(), sry_filter()
    out = {
        "5.6": [prediction_error_curve(hp.model, tau=tau, outputs=HP_MEASURED, label="perfect state (eq 80a)"),
                prediction_error_curve(hp.model, tau=tau, outputs=HP_MEASURED, P0=hp.P, label="Kalman estimate (eq 80b)")],
        "5.7": [prediction_error_curve(sry.model, tau=tau, outputs=SRY_MEASURED, label="perfect state (eq 80a)"),
                prediction_error_curve(sry.model, tau=tau, outputs=SRY_MEASURED, P0=sry.P,
                                       label="Kalman estimate (eq 80b)")],
    }
    truth = sway_roll_yaw(**{**SRY_NOMINAL, "wm": 0.52})
    exact = prediction_error_curve(truth, tau=tau, outputs=SRY_MEASURED, label="exact model (wm = 0.52)")
    mism = mismatch_prediction_curve(truth=truth, predictor=sry.model, tau=tau, outputs=SRY_MEASURED,
                                     label="predictor wm = 0.72 in a 0.52 sea")
    for fig, j in (("5.12", 0), ("5.13", 1), ("5.14", 2)):
        out[fig] = [_pick(exact, j), _pick(mism, j)]
    no_zero = heave_pitch(**HP_NOMINAL, nmp_zeros=False)
    out["5.15"] = [prediction_error_curve(hp.model, tau=tau, outputs=HP_MEASURED, label="exact model"),
                   mismatch_prediction_curve(truth=hp.model, predictor=no_zero, tau=tau, outputs=HP_MEASURED,
                                             label="non-minimum-phase zero omitted")]
    return out


def _pick(curve, j):
    return PredictionCurve(tau=curve.tau, outputs=(curve.outputs[j],), sigma=curve.sigma[:, [j]],
                           rms=curve.rms[[j]], label=curve.label)


def pole_map_data() -> dict[str, dict[str, np.ndarray]]:
    """{table: {"ours": poles, "printed": poles}} for the pole maps of Tables 4.1, 4.2, 4.4, 4.5."""
    out = {}
    for wm, printed in PRINTED_4_1.items():
        out[f"Table 4.1 (wm = {wm})"] = {"ours": heave_pitch(**{**HP_NOMINAL, "wm": wm}).poles(),
                                        "printed": np.array(printed)}
    for (H, wm), printed in PRINTED_4_4.items():
        out[f"Table 4.4 (H = {H:g} ft, wm = {wm})"] = {
            "ours": sway_roll_yaw(**{**SRY_NOMINAL, "hs": H * FT, "wm": wm}).poles(), "printed": np.array(printed)}
    out["Table 4.2 (heave-pitch filter)"] = {"ours": hp_filter().poles(), "printed": np.array(PRINTED_4_2)}
    out["Table 4.5 (sway-roll-yaw filter)"] = {"ours": sry_filter().poles(), "printed": np.array(PRINTED_4_5)}
    return out
