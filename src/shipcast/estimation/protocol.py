"""The estimator interface: what the testbench, ``replay`` and ``stream`` score or run.

An estimator is any object with three methods, as filterpy's ``KalmanFilter`` has ``predict`` and
``update``:

``start(ctx, *, rng) -> EstimatorInfo``
    Called once before the first sample with what the estimator may know (:class:`EstimatorContext`):
    the channels and their SI units, the sample period, the sensors' noise variances, the ship's speed
    and course (and their per-sample schedule when they change), the vessel's description, the deck
    points, and the sea state **only** where the run grants it (``"sea" in ctx.knows``).  It returns
    an :class:`EstimatorInfo`: its name and version, which outputs it estimates, whether it gives a
    σ, and ``ready_after_s``, the time before which its outputs may be NaN.
``update(t_s, z) -> Estimate``
    One measurement vector ``z`` (p,) in the order of ``ctx.channels``, SI, NaN for a dropout, taken
    at time ``t_s`` (s; samples are in increasing time, not necessarily evenly spaced).  Returns the
    estimate of ``ctx.outputs`` at ``t_s`` after using ``z``: mean (k,), optional σ (k,) or covariance
    (k, k), and optional named scalars (``extras``: ``"nis"``, ``"sea.wm"``, ``"integrity"`` …) that the
    testbench records as time series.
``predict(horizons_s) -> Forecast``
    The forecast, issued now (after the last update), of ``ctx.outputs`` at ``t_s + horizons_s``
    (H,) s: mean (H, k) and optional σ (H, k).  The testbench calls it once per sample with every
    horizon it scores (the scored horizons, the error-curve grid and the landing-window lags).

NaN in an output is allowed before ``ready_after_s`` and for outputs the estimator does not list in
``EstimatorInfo.estimates``; anywhere else it is an error naming the estimator and the sample time.

A batch path over many samples is allowed as an optimisation: ``update_many(t_s, Z, horizons_s) ->
BatchOutput`` continues from the current state exactly as ``len(t_s)`` calls of ``update`` each followed
by ``predict(horizons_s)`` would (tests show the two equal for every built-in that has one).

Outputs are named as the testbench names them: the rigid-body motions ``heave``, ``pitch``, ``sway``,
``roll``, ``yaw`` (m or rad, the report's axes: x forward, y port, z up) and, where the run has a deck
point, ``deck.vertical`` / ``deck.lateral`` (m).  An estimator that estimates only rigid-body motions
may leave the deck outputs NaN: the testbench then derives them from its rigid-body estimates
(:func:`derive_deck`).

Plugins load by import path, ``"package.module:Class"`` (:func:`load_estimator`); a class is
instantiated with the run's ``params`` table as keyword arguments.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol, runtime_checkable

import numpy as np

from ..conventions import SeaState, ShipcastError  # SeaState: defined once, among the foundations
from ..units import check_number

__all__ = [
    "SeaState", "DeckPoint", "Schedule", "EstimatorContext", "EstimatorInfo", "Estimate", "Forecast",
    "BatchOutput", "Estimator", "EstimatorError", "load_estimator", "derive_deck", "KNOWABLE",
    "positive_param",
]

#: what a run may grant an estimator beyond speed, course, channels and vessel (``[estimator] knows``)
KNOWABLE = ("sea",)


class EstimatorError(ShipcastError):
    """An estimator that cannot be loaded, started or run: the message names the estimator (and the
    sample time for a failure during a run)."""


@dataclass(frozen=True)
class DeckPoint:
    """A point on deck at body coordinates ``x_m, y_m, z_m`` (m; origin waterplane amidships, x forward,
    y port, z up)."""

    x_m: float
    y_m: float
    z_m: float
    name: str = "deck"


@dataclass(frozen=True)
class Schedule:
    """Speed and course when they change during a record: ``t_s`` (M,) s, ``speed_m_s`` (M,) m/s,
    ``course_rad`` (M,) rad, piecewise linear between the knots (held outside)."""

    t_s: np.ndarray
    speed_m_s: np.ndarray
    course_rad: np.ndarray

    def at(self, t_s: float) -> tuple[float, float]:
        """(speed m/s, course rad) at ``t_s`` s."""
        return (float(np.interp(t_s, self.t_s, self.speed_m_s)), float(np.interp(t_s, self.t_s, self.course_rad)))


@dataclass(frozen=True)
class EstimatorContext:
    """What an estimator is started with.

    ``channels`` (p,) measured channel names, in the order of ``z``; ``channel_units`` their SI units
    (``"m"``, ``"rad"``, ``"m/s"``, ``"rad/s"``, ``"m/s^2"``, ``"rad/s^2"``); ``noise_variance`` the variance
    of one sample's measurement noise per channel (SI², the sensors' datasheet figure; Rd = V/Δt for the
    report's intensities); ``dt_s`` the nominal sample period (s); ``outputs`` (k,) the names the
    estimator returns, in order (the scored motions, then any deck outputs); ``group`` the motion group;
    ``speed_m_s`` the ship's speed (m/s); ``course_rad`` its course at t = 0 (rad; the sea's relative
    heading is the run's secret unless ``"sea" in knows``); ``schedule`` the per-sample speed and course
    when they change (else None); ``vessel`` the vessel's description (a JSON-able dict, see
    ``shipcast.vessel``); ``sea`` the sea state, only where granted (else None); ``deck_points``;
    ``knows`` what was granted; ``params`` the run's ``[estimator] params`` table; ``vessel_object``
    the :class:`shipcast.vessel.Vessel` itself for estimators that build models from it (the report
    filter does); ``design`` the report filter's design point where the run gives one.
    """

    channels: tuple[str, ...]
    channel_units: Mapping[str, str]
    noise_variance: Mapping[str, float]
    dt_s: float
    outputs: tuple[str, ...]
    group: str
    speed_m_s: float
    course_rad: float = 0.0
    schedule: Schedule | None = None
    vessel: Mapping[str, Any] = field(default_factory=dict)
    sea: SeaState | None = None
    deck_points: tuple[DeckPoint, ...] = ()
    knows: tuple[str, ...] = ()
    params: Mapping[str, Any] = field(default_factory=dict)
    vessel_object: Any = None
    design: Any = None

    @property
    def dofs(self) -> tuple[str, ...]:
        """The rigid-body motions among ``outputs``."""
        return tuple(o for o in self.outputs if not o.startswith("deck."))


@dataclass(frozen=True)
class EstimatorInfo:
    """What an estimator says of itself once started: ``name``, ``version``, the ``estimates`` among
    ``ctx.outputs`` (the others are NaN), ``has_sigma`` (σ of estimates and forecasts), and
    ``ready_after_s`` (s) before which outputs may be NaN."""

    name: str
    version: str = "0"
    estimates: tuple[str, ...] = ()
    has_sigma: bool = False
    ready_after_s: float = 0.0
    notes: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Estimate:
    """One update's result: ``mean`` (k,), optional ``sigma`` (k,) or ``cov`` (k, k), ``extras``."""

    mean: np.ndarray
    sigma: np.ndarray | None = None
    cov: np.ndarray | None = None
    extras: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Forecast:
    """A forecast issued now: ``mean`` (H, k) and optional ``sigma`` (H, k), at the horizons asked."""

    mean: np.ndarray
    sigma: np.ndarray | None = None


@dataclass(frozen=True)
class BatchOutput:
    """``update_many``'s result for N samples, H horizons and k outputs: ``mean`` (N, k), ``sigma``
    (N, k) or None, ``pred_mean`` (N, H, k), ``pred_sigma`` (N, H, k) or None, ``extras`` {name: (N,)},
    ``cov`` (N, k, k) or None (what ``Estimate.cov`` would have been per sample)."""

    mean: np.ndarray
    sigma: np.ndarray | None
    pred_mean: np.ndarray
    pred_sigma: np.ndarray | None
    extras: Mapping[str, np.ndarray] = field(default_factory=dict)
    cov: np.ndarray | None = None


@runtime_checkable
class Estimator(Protocol):
    """The estimator protocol (see the module docstring)."""

    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo: ...

    def update(self, t_s: float, z: np.ndarray) -> Estimate: ...

    def predict(self, horizons_s: np.ndarray) -> Forecast: ...


REQUIRED_METHODS = ("start", "update", "predict")


def load_estimator(spec: str, params: Mapping[str, Any] | None = None, *, builtins: Mapping[str, Any] | None = None):
    """An estimator instance from a built-in name or ``"module:Class"``, constructed with ``params``.

    Raises :class:`EstimatorError` naming the estimator: a module that does not import, a missing
    class, a constructor that rejects the parameters, or an object lacking ``start``/``update``/``predict``.
    """
    params = dict(params or {})
    builtins = builtins or {}
    if spec in builtins:
        factory = builtins[spec]
    elif ":" in spec:
        mod_name, _, attr = spec.partition(":")
        try:
            mod = importlib.import_module(mod_name)
        except Exception as exc:  # noqa: BLE001 - any import failure of a plugin is the plugin's
            raise EstimatorError(f"estimator {spec!r}: module {mod_name!r} cannot be imported: "
                                 f"{type(exc).__name__}: {exc}") from None
        try:
            factory = getattr(mod, attr)
        except AttributeError:
            raise EstimatorError(f"estimator {spec!r}: module {mod_name!r} has no attribute {attr!r}") from None
    else:
        known = ", ".join(sorted(builtins))
        raise EstimatorError(f"estimator {spec!r}: not a built-in ({known}) and not a 'module:Class' import path")
    try:
        est = factory(**params)
    except Exception as exc:  # noqa: BLE001 - the plugin's constructor is the plugin's
        raise EstimatorError(f"estimator {spec!r}: cannot be constructed with params {params!r}: "
                             f"{type(exc).__name__}: {exc}") from None
    missing = [m for m in REQUIRED_METHODS if not callable(getattr(est, m, None))]
    if missing:
        raise EstimatorError(f"estimator {spec!r}: missing method{'s' if len(missing) > 1 else ''} "
                             f"{', '.join(missing)} (an estimator has start, update and predict)")
    return est


def derive_deck(outputs: tuple[str, ...], deck: DeckPoint) -> dict[str, np.ndarray]:
    """{deck output: coefficient row (k,)} over ``outputs`` by the small-angle kinematics δ = ξ + θ × r:
    vertical = heave + y·roll − x·pitch, lateral = sway − z·roll + x·yaw (the same as
    ``shipcast.models.deck_point_outputs``); only the rows whose motions are all in ``outputs``."""
    idx = {o: i for i, o in enumerate(outputs)}
    rows = {}
    terms = {"deck.vertical": [("heave", 1.0), ("pitch", -deck.x_m), ("roll", deck.y_m)],
             "deck.lateral": [("sway", 1.0), ("roll", -deck.z_m), ("yaw", deck.x_m)]}
    for name, tt in terms.items():
        need = [d for d, c in tt if c != 0.0 or d in ("heave", "sway")]
        if all(d in idx for d in need):
            r = np.zeros(len(outputs))
            for d, c in tt:
                if d in idx:
                    r[idx[d]] += c
            rows[name] = r
    return rows


def check_finite_after(name: str, t_s: float, ready_after_s: float, values: np.ndarray, allowed_nan: np.ndarray,
                       what: str) -> None:
    """Raise :class:`EstimatorError` when ``values`` holds NaN outside ``allowed_nan`` after ``ready_after_s``."""
    if t_s < ready_after_s:
        return
    bad = ~np.isfinite(values) & ~allowed_nan
    if bad.any():
        raise EstimatorError(f"estimator {name!r}: non-finite {what} at t = {t_s:.6g} s after it declared itself "
                             f"ready (ready_after_s = {ready_after_s:g} s)")


def positive_param(estimator: str, key: str, value, unit: str = "") -> float:
    """``value`` of an estimator's param ``key`` (in ``unit``) as a positive finite float, or an
    :class:`EstimatorError` naming the estimator, the param, its unit and the value (a bool is not a number)."""
    return check_number(value, name=f"estimator {estimator!r}: params.{key}", kind="positive", unit=unit,
                        error=EstimatorError)
