"""Configuration of a truth run: frozen, validated dataclasses (SI and radians inside).

* :class:`TruthConfig` — what to simulate: motion group, fidelity level, speed, heading,
  the sea (:class:`SeaConfig`), duration, physics step, the report-physics switches
  (:class:`Physics`) and the sensors (:class:`SensorConfig`).
* Every field is checked in ``__post_init__``; a bad value raises :class:`TruthConfigError`
  (a ``ValueError``) that names the field and the value.

Fidelity levels (:class:`Fidelity`):

``model-consistent``
    The sea is the report's shaping filter and the exciting forces are the report's force
    filters (``shipcast.models.excitation_model``), driven by seeded white noise and
    discretised exactly (Van Loan); hydrodynamics are the model's small-angle linear
    coefficients with linear rigid-body kinematics, so the truth's linearisation *is* the
    filter model.
``report-physics``
    The report's physics without its approximations: ≥ 200 random-phase components of the
    exact spectrum, each with its own encounter frequency (following-sea folding included),
    forces from the report's transfer functions at each component's *wave* frequency with
    time dependence at its encounter frequency (eqs 13, 18, 19), quadratic roll damping
    equivalent to FBV = 3 in the nominal sea, MuJoCo's nonlinear rigid-body dynamics.
    Each approximation is a :class:`Physics` switch.
``realistic-sea``
    Report physics plus a short-crested sea (cos-2s spreading, each component its own
    heading) and a sea state that changes during the run (:class:`SeaChange`).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, fields, replace
from typing import Literal, Mapping

from ..hydro.external.station_keeping import StationKeeping
from ..units import check_number

__all__ = [
    "TruthConfigError", "Fidelity", "Physics", "SeaChange", "SeaConfig", "SensorConfig", "TruthConfig",
    "GROUP_DOFS", "SPECTRA", "CHANNEL_BASES",
]

#: the DOFs each motion group moves (the others, and surge, are held; see :mod:`shipcast.truth.simulator`)
GROUP_DOFS: Mapping[str, tuple[str, ...]] = {
    "heave-pitch": ("heave", "pitch"),
    "sway-roll-yaw": ("sway", "roll", "yaw"),
    "five-dof": ("sway", "heave", "roll", "pitch", "yaw"),
}
SPECTRA = ("bretschneider", "jonswap", "two-peak", "regular")
#: channel names a sensor may read: a DOF, "<dof>.vel", "<dof>.acc", "eta", "deck.vertical[.vel|.acc]", "deck.lateral…"
CHANNEL_BASES = ("sway", "heave", "roll", "pitch", "yaw")
_MAX_DT = 0.1  # s; the explicit coupling is stable far beyond, but 0.1 s already under-resolves 1.5 rad/s


class TruthConfigError(ValueError):
    """A truth or sensor configuration that cannot be run."""


class Fidelity(str, enum.Enum):
    MODEL_CONSISTENT = "model-consistent"
    REPORT_PHYSICS = "report-physics"
    REALISTIC_SEA = "realistic-sea"


def _finite(name: str, value, unit: str) -> float:
    return check_number(value, name=name, unit=unit, error=TruthConfigError)


def _positive(name: str, value, unit: str) -> float:
    return check_number(value, name=name, kind="positive", unit=unit, error=TruthConfigError)


def _set(obj, name: str, value) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class Physics:
    """Report-physics switches: True = the approximation is *removed* (the better physics is used).

    exact_spectrum
        components of the exact wave spectrum (True) or of the model's rational encounter
        spectrum, eq (43) (False).
    force_at_wave_frequency
        force transfer functions evaluated at each component's wave frequency ω (True, eq 13)
        or at its encounter frequency ωe, which is what the model's filters do (False).
    quadratic_roll_damping
        roll damping B44⁰ p + Bq |p| p with Bq set so that its equivalent linearisation in the
        nominal sea gives FBV = 3 (True), or the linear B44⁰·FBV (False).
    nonlinear_rigid_body
        MuJoCo's rigid-body dynamics (orientation-dependent mass matrix, gyroscopic and Coriolis
        bias, restoring on Euler angles) (True) or the linearised rigid body (False).
    """

    exact_spectrum: bool = True
    force_at_wave_frequency: bool = True
    quadratic_roll_damping: bool = True
    nonlinear_rigid_body: bool = True

    def __post_init__(self):
        for f in fields(self):
            if not isinstance(getattr(self, f.name), bool):
                raise TruthConfigError(f"physics.{f.name} must be true or false, got {getattr(self, f.name)!r}")

    @classmethod
    def linear(cls) -> "Physics":
        """Every approximation of the report kept (what model-consistent runs use)."""
        return cls(False, False, False, False)

    def names_removed(self) -> tuple[str, ...]:
        return tuple(f.name for f in fields(self) if getattr(self, f.name))


@dataclass(frozen=True)
class SeaChange:
    """A change of sea state during a run, the one definition the scenarios and the truth share: from
    ``t_start`` to ``t_end`` (s) Hs and ωm ramp linearly to ``hs`` (m), ``wm`` (rad/s), and the relative wave
    heading to ``heading`` (rad, report φ); None keeps the previous value (a :class:`SeaConfig` fills Hs and
    ωm in from the sea before the change, so the truth's own code always sees numbers).

    ``t_end == t_start`` is a step.  Hs and ωm apply to the wind sea of a component sea.  A heading
    change is a ship turn: every part of the sea (the swell too) turns by the same angle relative to the
    ship.
    """

    t_start: float
    t_end: float
    hs: float | None = None
    wm: float | None = None
    heading: float | None = None

    def __post_init__(self):
        t0 = _finite("sea.changes.t_start", self.t_start, "s")
        t1 = _finite("sea.changes.t_end", self.t_end, "s")
        if t0 < 0 or t1 < t0:
            raise TruthConfigError(f"sea.changes needs 0 <= t_start <= t_end, got t_start={t0!r} s, t_end={t1!r} s")
        if self.hs is None and self.wm is None and self.heading is None:
            raise TruthConfigError("sea.changes: give hs, wm and/or heading")
        _set(self, "t_start", t0)
        _set(self, "t_end", t1)
        if self.hs is not None:
            _set(self, "hs", _positive("sea.changes.hs", self.hs, "m"))
        if self.wm is not None:
            _set(self, "wm", _positive("sea.changes.wm", self.wm, "rad/s"))
        if self.heading is not None:
            h = _finite("sea.changes.heading", self.heading, "rad")
            if abs(h) > 2 * math.pi + 1e-9:
                raise TruthConfigError(f"sea.changes.heading must be in radians (|heading| <= 2π), got {h!r}; "
                                       "did you pass degrees?")
            _set(self, "heading", h)


@dataclass(frozen=True)
class SeaConfig:
    """The sea.  SI: heights m, frequencies rad/s, headings rad.

    spectrum
        "bretschneider" (eq 40), "jonswap" (``gamma``), "two-peak" (Bretschneider wind sea +
        swell ``swell_hs``, ``swell_wm``, ``swell_gamma``) or "regular" (one wave of amplitude
        ``amplitude`` m and wave frequency ``omega`` rad/s).
    hs, wm
        Significant wave height (m) and modal frequency (rad/s) of the wind sea.
    spreading_s
        cos-2s spreading exponent for short-crested seas (realistic-sea only); None = long-crested.
    swell_heading
        Heading of the swell relative to the ship (rad, report's φ); None = the wind-sea heading.
    n_components
        Number of random-phase components (≥ 200) for the component fidelities.
    omega_min, omega_max
        Frequency band of the components, rad/s; None = 0.4·ωm_min … 6·ωm_max.
    sea_variant
        Shaping-filter recipe for model-consistent runs (None = the model builder's default).
    changes
        Hs/ωm ramps or steps during the run (component fidelities only).
    """

    spectrum: Literal["bretschneider", "jonswap", "two-peak", "regular"] = "bretschneider"
    hs: float = 10.0 * 0.3048
    wm: float = 0.72
    gamma: float = 3.3
    swell_hs: float | None = None
    swell_wm: float | None = None
    swell_gamma: float = 1.0
    swell_heading: float | None = None
    spreading_s: float | None = None
    n_components: int = 256
    omega_min: float | None = None
    omega_max: float | None = None
    amplitude: float | None = None
    omega: float | None = None
    sea_variant: str | None = None
    changes: tuple[SeaChange, ...] = ()

    def __post_init__(self):
        if self.spectrum not in SPECTRA:
            raise TruthConfigError(f"sea.spectrum must be one of {', '.join(SPECTRA)}; got {self.spectrum!r}")
        _set(self, "hs", _positive("sea.hs", self.hs, "m"))
        _set(self, "wm", _positive("sea.wm", self.wm, "rad/s"))
        if self.wm > 10.0:
            raise TruthConfigError(f"sea.wm must be <= 10 rad/s, got {self.wm!r} (did you pass a period?)")
        g = _finite("sea.gamma", self.gamma, "")
        if not 1.0 <= g <= 20.0:
            raise TruthConfigError(f"sea.gamma must be in [1, 20], got {g!r}")
        _set(self, "gamma", g)
        _set(self, "swell_gamma", _finite("sea.swell_gamma", self.swell_gamma, ""))
        if self.spectrum == "two-peak":
            if self.swell_hs is None or self.swell_wm is None:
                raise TruthConfigError("sea.spectrum 'two-peak' needs sea.swell_hs (m) and sea.swell_wm (rad/s)")
            _set(self, "swell_hs", _positive("sea.swell_hs", self.swell_hs, "m"))
            _set(self, "swell_wm", _positive("sea.swell_wm", self.swell_wm, "rad/s"))
        if self.swell_heading is not None:
            _set(self, "swell_heading", _finite("sea.swell_heading", self.swell_heading, "rad"))
        if self.spreading_s is not None:
            s = _positive("sea.spreading_s", self.spreading_s, "")
            if s > 100:
                raise TruthConfigError(f"sea.spreading_s must be <= 100 (100 is nearly long-crested), got {s!r}")
            _set(self, "spreading_s", s)
        _set(self, "n_components", check_number(self.n_components, name="sea.n_components", kind="int",
                                                lo=None if self.spectrum == "regular" else 200,
                                                error=TruthConfigError))
        for name in ("omega_min", "omega_max"):
            if getattr(self, name) is not None:
                _set(self, name, _positive(f"sea.{name}", getattr(self, name), "rad/s"))
        if self.omega_min is not None and self.omega_max is not None and self.omega_max <= self.omega_min:
            raise TruthConfigError(f"sea.omega_max ({self.omega_max!r}) must exceed sea.omega_min ({self.omega_min!r})")
        if self.spectrum == "regular":
            if self.amplitude is None or self.omega is None:
                raise TruthConfigError("sea.spectrum 'regular' needs sea.amplitude (m) and sea.omega (wave frequency, rad/s)")
            _set(self, "amplitude", _positive("sea.amplitude", self.amplitude, "m"))
            _set(self, "omega", _positive("sea.omega", self.omega, "rad/s"))
        ch = tuple(self.changes)
        for c in ch:
            if not isinstance(c, SeaChange):
                raise TruthConfigError(f"sea.changes must hold SeaChange entries, got {c!r}")
        for a, b in zip(ch[:-1], ch[1:]):
            if b.t_start < a.t_end:
                raise TruthConfigError(f"sea.changes overlap: one ends at {a.t_end} s, the next starts at {b.t_start} s")
        hs, wm, resolved = self.hs, self.wm, []
        for c in ch:  # an omitted Hs or ωm keeps the one before the change
            hs = hs if c.hs is None else c.hs
            wm = wm if c.wm is None else c.wm
            resolved.append(c if (c.hs is not None and c.wm is not None) else replace(c, hs=hs, wm=wm))
        _set(self, "changes", tuple(resolved))

    @property
    def turns(self) -> bool:
        """True when a change moves the relative wave heading (a ship turn)."""
        return any(c.heading is not None for c in self.changes)

    def heading_at(self, t, heading0: float):
        """Relative heading φ(t) (rad) of the wind sea, shaped like ``t`` (s): ``heading0`` (the run's
        heading) ramped or stepped by the changes that carry a heading, piecewise linear."""
        import numpy as np

        t = np.asarray(t, dtype=float)
        ph = np.full(t.shape, float(heading0))
        p0 = float(heading0)
        for c in self.changes:
            if c.heading is None:
                continue
            if c.t_end > c.t_start:
                f = np.clip((t - c.t_start) / (c.t_end - c.t_start), 0.0, 1.0)
            else:
                f = (t >= c.t_start).astype(float)
            ph = np.where(t >= c.t_start, p0 + f * (c.heading - p0), ph)
            p0 = c.heading
        return ph

    def state_at(self, t) -> tuple:
        """(hs(t), wm(t)) of the wind sea, arrays shaped like ``t`` (s): piecewise-linear ramps/steps."""
        import numpy as np

        t = np.asarray(t, dtype=float)
        hs = np.full(t.shape, self.hs)
        wm = np.full(t.shape, self.wm)
        h0, w0 = self.hs, self.wm
        for c in self.changes:
            if c.t_end > c.t_start:
                f = np.clip((t - c.t_start) / (c.t_end - c.t_start), 0.0, 1.0)
            else:
                f = (t >= c.t_start).astype(float)
            after = t >= c.t_start
            hs = np.where(after, h0 + f * (c.hs - h0), hs)
            wm = np.where(after, w0 + f * (c.wm - w0), wm)
            h0, w0 = c.hs, c.wm
        return hs, wm


@dataclass(frozen=True)
class SensorConfig:
    """The motion sensors.

    channels
        Names to measure: DOFs ("heave" m, "pitch" rad …), "<dof>.vel", "<dof>.acc", "eta", and
        for a ``deck_point`` "deck.vertical" / "deck.lateral" (m) with ".vel", ".acc".  None = the group's DOFs.
    dt
        Sample interval, s; must be a whole multiple of the physics step.
    noise_intensity
        Continuous measurement-noise intensity V per channel (unit²·s, e.g. m²·s); the discrete
        noise variance is Rd = V / dt.  Channels not named are noise-free.
    calibration
        Scale factor per channel (measured = factor · truth + noise); default 1.
    dropout_probability
        Probability that a sample is lost (NaN), independently per sample and channel.
    disconnected
        Channels that return NaN throughout.
    deck_point
        (x, y, z) of a deck point in the hull frame, m (x forward, y port, z up from the waterplane).
    """

    channels: tuple[str, ...] | None = None
    dt: float = 0.1
    noise_intensity: Mapping[str, float] = field(default_factory=dict)
    calibration: Mapping[str, float] = field(default_factory=dict)
    dropout_probability: float = 0.0
    disconnected: tuple[str, ...] = ()
    deck_point: tuple[float, float, float] | None = None

    def __post_init__(self):
        _set(self, "dt", _positive("sensors.dt", self.dt, "s"))
        if self.channels is not None:
            ch = tuple(self.channels)
            if not ch:
                raise TruthConfigError("sensors.channels is empty; give at least one channel or None for the group's DOFs")
            if len(set(ch)) != len(ch):
                raise TruthConfigError(f"sensors.channels has duplicates: {ch}")
            for c in ch:
                _check_channel(c, self.deck_point)
            _set(self, "channels", ch)
        noise = {}
        for k, v in dict(self.noise_intensity).items():
            v = _finite(f"sensors.noise_intensity[{k!r}]", v, "unit^2*s")
            if v < 0:
                raise TruthConfigError(f"sensors.noise_intensity[{k!r}] must be >= 0, got {v!r}")
            noise[k] = v
        cal = {k: _finite(f"sensors.calibration[{k!r}]", v, "") for k, v in dict(self.calibration).items()}
        _set(self, "noise_intensity", noise)
        _set(self, "calibration", cal)
        p = _finite("sensors.dropout_probability", self.dropout_probability, "")
        if not 0.0 <= p < 1.0:
            raise TruthConfigError(f"sensors.dropout_probability must be in [0, 1), got {p!r}")
        _set(self, "dropout_probability", p)
        _set(self, "disconnected", tuple(self.disconnected))
        if self.deck_point is not None:
            dp = tuple(_finite(f"sensors.deck_point[{i}]", v, "m") for i, v in enumerate(self.deck_point))
            if len(dp) != 3:
                raise TruthConfigError(f"sensors.deck_point must be (x, y, z) in m, got {self.deck_point!r}")
            _set(self, "deck_point", dp)
        for name in (*noise, *cal, *self.disconnected):
            _check_channel(name, self.deck_point)
            if self.channels is not None and name not in self.channels:
                raise TruthConfigError(f"sensors: {name!r} is configured but not in sensors.channels {self.channels}")

    def resolved_channels(self, group: str) -> tuple[str, ...]:
        return self.channels if self.channels is not None else GROUP_DOFS[group]


def _check_channel(name: str, deck_point) -> None:
    if name == "eta":
        return
    parts = name.split(".")
    if parts[0] == "deck":
        if len(parts) not in (2, 3) or parts[1] not in ("vertical", "lateral") or parts[2:] not in ([], ["vel"], ["acc"]):
            raise TruthConfigError(f"sensor channel {name!r}: deck channels are 'deck.vertical' and 'deck.lateral', "
                                   "optionally with '.vel' or '.acc'")
        if deck_point is None:
            raise TruthConfigError(f"sensor channel {name!r} needs sensors.deck_point (x, y, z) in m")
        return
    if parts[0] not in CHANNEL_BASES or len(parts) > 2 or parts[1:] not in ([], ["vel"], ["acc"]):
        raise TruthConfigError(
            f"unknown sensor channel {name!r}; use a DOF ({', '.join(CHANNEL_BASES)}), '<dof>.vel', '<dof>.acc', "
            "'eta' or 'deck.vertical' / 'deck.lateral' (with optional .vel/.acc)")


@dataclass(frozen=True)
class TruthConfig:
    """One truth run.

    group
        "heave-pitch", "sway-roll-yaw" or "five-dof" (both groups in one body, one sea).
    fidelity
        :class:`Fidelity` or its string value.
    speed
        Ship speed U, m/s (≥ 0).
    heading
        Wave heading φ, rad (0 = head seas, report's convention).
    sea
        :class:`SeaConfig`.
    duration
        Sea time to simulate, s.
    dt
        Physics step, s.
    physics
        :class:`Physics` switches (report-physics and realistic-sea; model-consistent forces
        :meth:`Physics.linear`).  None = every approximation removed.
    sensors
        :class:`SensorConfig`, or None for no measurements.
    station_keeping
        a mooring / DP system on the horizontal DOFs (:class:`shipcast.hydro.external.station_keeping.StationKeeping`:
        natural period s, damping ratio), ``"off"``, or ``"auto"`` (default): the vessel's own default (a
        database vessel at zero speed holds surge, sway and yaw when its filter model has a DOF without
        restoring; the DD-963's forward-speed models have their own hydrodynamics: off).
    """

    group: Literal["heave-pitch", "sway-roll-yaw", "five-dof"] = "heave-pitch"
    fidelity: Fidelity | str = Fidelity.MODEL_CONSISTENT
    speed: float = 21.0 * 0.3048
    heading: float = 0.0
    sea: SeaConfig = field(default_factory=SeaConfig)
    duration: float = 600.0
    dt: float = 0.01
    physics: Physics | None = None
    sensors: SensorConfig | None = field(default_factory=SensorConfig)
    station_keeping: StationKeeping | Literal["auto", "off"] = "auto"

    def __post_init__(self):
        if not (isinstance(self.station_keeping, StationKeeping) or self.station_keeping in ("auto", "off")):
            raise TruthConfigError(f"station_keeping must be a StationKeeping, 'auto' or 'off'; got "
                                   f"{self.station_keeping!r}")
        if self.group not in GROUP_DOFS:
            raise TruthConfigError(f"group must be one of {', '.join(GROUP_DOFS)}; got {self.group!r}")
        try:
            fid = Fidelity(self.fidelity)
        except ValueError:
            raise TruthConfigError(
                f"fidelity must be one of {', '.join(f.value for f in Fidelity)}; got {self.fidelity!r}") from None
        _set(self, "fidelity", fid)
        sp = _finite("speed", self.speed, "m/s")
        if not 0.0 <= sp <= 30.0:
            raise TruthConfigError(f"speed must be in [0, 30] m/s, got {sp!r}")
        _set(self, "speed", sp)
        h = _finite("heading", self.heading, "rad")
        if abs(h) > 2 * math.pi + 1e-9:
            raise TruthConfigError(f"heading must be in radians (|heading| <= 2π), got {h!r}; did you pass degrees?")
        _set(self, "heading", h)
        if not isinstance(self.sea, SeaConfig):
            raise TruthConfigError(f"sea must be a SeaConfig, got {type(self.sea).__name__}")
        dt = _positive("dt", self.dt, "s")
        if dt > _MAX_DT:
            raise TruthConfigError(f"dt must be <= {_MAX_DT} s, got {dt!r}")
        _set(self, "dt", dt)
        dur = _positive("duration", self.duration, "s")
        if dur < 2 * dt:
            raise TruthConfigError(f"duration ({dur!r} s) must cover at least two physics steps of {dt!r} s")
        _set(self, "duration", dur)
        if self.physics is None:
            _set(self, "physics", Physics.linear() if fid is Fidelity.MODEL_CONSISTENT else Physics())
        elif not isinstance(self.physics, Physics):
            raise TruthConfigError(f"physics must be a Physics, got {type(self.physics).__name__}")
        elif fid is Fidelity.MODEL_CONSISTENT and self.physics != Physics.linear():
            raise TruthConfigError(
                f"fidelity model-consistent keeps every approximation; physics switches {self.physics.names_removed()} "
                "need fidelity report-physics")
        if fid is Fidelity.MODEL_CONSISTENT:
            if self.sea.spectrum not in ("bretschneider", "regular"):
                raise TruthConfigError(
                    f"fidelity model-consistent uses the report's shaping filter, a fit of the Bretschneider spectrum; "
                    f"sea.spectrum {self.sea.spectrum!r} needs fidelity report-physics or realistic-sea")
            if self.sea.changes:
                raise TruthConfigError("sea.changes (Hs/ωm ramps) need fidelity report-physics or realistic-sea")
        if self.sea.spreading_s is not None and fid is not Fidelity.REALISTIC_SEA:
            raise TruthConfigError("sea.spreading_s (short-crested sea) needs fidelity realistic-sea")
        if self.sensors is not None:
            if not isinstance(self.sensors, SensorConfig):
                raise TruthConfigError(f"sensors must be a SensorConfig, got {type(self.sensors).__name__}")
            self.sensor_stride()  # raises if not a whole multiple
            for ch in self.sensors.resolved_channels(self.group):
                base = ch.split(".")[0]
                if base in CHANNEL_BASES and base not in GROUP_DOFS[self.group]:
                    raise TruthConfigError(f"sensor channel {ch!r}: group {self.group!r} does not move {base}")
        if self.group != "heave-pitch" and self.sea.spreading_s is None:
            for c in self.sea.changes:
                if c.heading is not None and abs(math.sin(c.heading)) < math.sin(math.radians(1.0)):
                    raise TruthConfigError(
                        f"sea.changes.heading {math.degrees(c.heading):.3g} deg: group {self.group!r} is not excited in "
                        "head or following long-crested seas (lateral forces scale with sin φ)")
        if self.sea.turns and self.sea.spectrum == "regular":
            raise TruthConfigError("sea.changes with a heading need a component sea, not sea.spectrum 'regular'")
        if self.group != "heave-pitch" and abs(math.sin(self.heading)) < math.sin(math.radians(1.0)) \
                and self.sea.spreading_s is None:
            raise TruthConfigError(
                f"heading {math.degrees(h):.3g} deg: group {self.group!r} is not excited in head or following "
                "long-crested seas (lateral forces scale with sin φ); use group 'heave-pitch' or another heading")

    @property
    def n_steps(self) -> int:
        """Number of physics steps, round(duration / dt)."""
        return int(round(self.duration / self.dt))

    @property
    def dofs(self) -> tuple[str, ...]:
        return GROUP_DOFS[self.group]

    def sensor_stride(self) -> int:
        """Physics steps per sensor sample; ValueError unless sensors.dt is a whole multiple of dt."""
        if self.sensors is None:
            raise TruthConfigError("this configuration has no sensors")
        r = self.sensors.dt / self.dt
        n = int(round(r))
        if n < 1 or abs(r - n) > 1e-9 * max(r, 1.0):
            raise TruthConfigError(
                f"sensors.dt ({self.sensors.dt!r} s) must be a whole multiple of the physics step dt ({self.dt!r} s); "
                f"ratio is {r!r}")
        return n

    def with_(self, **changes) -> "TruthConfig":
        """A validated copy with some fields replaced."""
        return replace(self, **changes)
