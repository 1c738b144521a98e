"""Plugin isolation: a user's estimator (``"module:Class"`` or ``"file.py:Class"``) runs behind a guard.

Whatever plugin code does while it is imported, constructed or called becomes one
:class:`~shipcast.estimation.protocol.EstimatorError` line naming the plugin, never a silent exit or a
traceback:

* ``sys.exit()`` / ``SystemExit``, any exception, and a call that runs longer than the timeout (a hang);
* output the protocol does not allow: ``start()`` returning something other than an
  :class:`~shipcast.estimation.protocol.EstimatorInfo`, an ``update`` that returns no ``Estimate``, a
  mean of the wrong shape, a negative or non-finite σ (NaN is allowed: "no σ for this output");
* while plugin code runs, ``sys.stdout`` is the standard error, so what a plugin prints never mixes
  with a command's ``--json`` output.

The timeout (s) of one plugin call (import, construction, ``start``, one ``update``/``predict``/
``update_many``) is :data:`DEFAULT_TIMEOUT_S` unless the environment variable ``SHIPCAST_PLUGIN_TIMEOUT``
gives another (a number of seconds > 0).  It is enforced by ``SIGALRM`` in the main thread of a
process (every sweep worker runs its cases there); elsewhere a call has no time limit.  A
``KeyboardInterrupt`` always passes through.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import threading
import time
from contextlib import contextmanager
from typing import Any, Callable, Iterator

import numpy as np

from .protocol import BatchOutput, Estimate, EstimatorError, EstimatorInfo, Forecast

__all__ = ["DEFAULT_TIMEOUT_S", "TIMEOUT_ENV", "GuardedEstimator", "guarded_call", "plugin_timeout_s",
           "printable"]

#: seconds one plugin call may take before it counts as hung
DEFAULT_TIMEOUT_S = 600.0
#: environment variable that overrides :data:`DEFAULT_TIMEOUT_S` (seconds)
TIMEOUT_ENV = "SHIPCAST_PLUGIN_TIMEOUT"


class _PluginTimeout(BaseException):
    """Raised inside a plugin call by the alarm (a BaseException so a plugin's ``except Exception`` cannot
    swallow it)."""


def printable(text: Any, *, limit: int = 400) -> str:
    """``text`` as one printable line: whitespace runs become one space, other control characters are
    written as ``\\xNN`` escapes, and the result is cut to ``limit`` characters."""
    s = " ".join(str(text).split())
    out = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in s)
    return out if len(out) <= limit else out[: limit - 1] + "…"


def plugin_timeout_s() -> float:
    """The per-call timeout (s): ``SHIPCAST_PLUGIN_TIMEOUT`` when set, else :data:`DEFAULT_TIMEOUT_S`."""
    raw = os.environ.get(TIMEOUT_ENV)
    if raw is None or not raw.strip():
        return DEFAULT_TIMEOUT_S
    try:
        value = float(raw.strip().removesuffix("s"))
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise EstimatorError(f"{TIMEOUT_ENV}={printable(raw)!s}: expected a number of seconds > 0")
    return value


@contextmanager
def _alarm(timeout_s: float) -> Iterator[None]:
    """Raise :class:`_PluginTimeout` in this thread after ``timeout_s`` (main thread only; else no limit)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def on_alarm(signum, frame):
        raise _PluginTimeout()

    previous = signal.signal(signal.SIGALRM, on_alarm)
    t0 = time.monotonic()
    outer, _ = signal.setitimer(signal.ITIMER_REAL, timeout_s)
    if 0.0 < outer < timeout_s:  # inside a guarded call with less time left: keep its deadline
        signal.setitimer(signal.ITIMER_REAL, outer)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
        if outer > 0.0:  # give the enclosing call back what is left of its time
            signal.setitimer(signal.ITIMER_REAL, max(outer - (time.monotonic() - t0), 1e-3))


def guarded_call(name: str, what: str, fn: Callable[..., Any], *args, timeout_s: float | None = None,
                 exceptions: bool = True, **kwargs):
    """``fn(*args, **kwargs)`` as plugin code: stdout sent to stderr, and an exit, an exception or a run
    past ``timeout_s`` (s; None: :func:`plugin_timeout_s`) raised as one :class:`EstimatorError`
    ``"estimator NAME: WHAT ..."``.  An :class:`EstimatorError` and ``KeyboardInterrupt`` pass unchanged, and
    so does an ``Exception`` when ``exceptions`` is False (the caller reports those itself, as the
    testbench's driver does with the sample time)."""
    limit = plugin_timeout_s() if timeout_s is None else timeout_s
    saved = sys.stdout
    sys.stdout = sys.stderr
    try:
        with _alarm(limit):
            return fn(*args, **kwargs)
    except (KeyboardInterrupt, EstimatorError):
        raise
    except Exception:
        if not exceptions:
            raise
        raise_as_error(name, what)
    except _PluginTimeout:
        raise EstimatorError(f"estimator {printable(name)!r}: {what} did not return within {limit:g} s "
                             f"(a hang? {TIMEOUT_ENV} sets the limit)") from None
    except SystemExit as exc:
        raise EstimatorError(f"estimator {printable(name)!r}: {what} called sys.exit({printable(exc.code)})") from None
    except BaseException:  # noqa: BLE001 - whatever a plugin raises is the plugin's error
        raise_as_error(name, what)
    finally:
        sys.stdout = saved


def raise_as_error(name: str, what: str) -> None:
    """Raise the exception being handled as one :class:`EstimatorError` line naming the plugin."""
    exc = sys.exc_info()[1]
    raise EstimatorError(f"estimator {printable(name)!r}: {what} raised {type(exc).__name__}: "
                         f"{printable(exc)}") from None


def _sigma_ok(name: str, what: str, sigma, shape: tuple[int, ...]) -> None:
    if sigma is None:
        return
    s = np.asarray(sigma, float)
    if s.shape != shape:
        raise EstimatorError(f"estimator {printable(name)!r}: {what} sigma of shape {s.shape}, expected {shape}")
    if np.any(s < 0) or np.any(np.isinf(s)):
        bad = s[(s < 0) | np.isinf(s)].flat[0]
        raise EstimatorError(f"estimator {printable(name)!r}: {what} sigma {bad:g}: a σ must be ≥ 0 and finite "
                             "(NaN for none)")


class GuardedEstimator:
    """A plugin estimator behind :func:`guarded_call`, with its outputs checked (module doc).

    ``est``: the plugin's object; ``name``: its spec (``"module:Class"``).  It has ``update_many`` only
    when the plugin has one; any other attribute is the plugin's own."""

    def __init__(self, est: Any, *, name: str):
        self._est = est
        self._name = name
        self._k: int | None = None
        if callable(getattr(est, "update_many", None)):
            self.update_many = self._update_many

    def __getattr__(self, attr: str):
        if attr.startswith("_"):  # never the guard's own state (copy and pickle look these up first)
            raise AttributeError(attr)
        return getattr(self._est, attr)

    def _call(self, what: str, fn, *args):
        # an ordinary exception passes on to the driver, which names the estimator and the sample time
        return guarded_call(self._name, what, fn, *args, exceptions=what == "start()")

    def start(self, ctx, *, rng: np.random.Generator) -> EstimatorInfo:
        info = self._call("start()", lambda: self._est.start(ctx, rng=rng))
        if not isinstance(info, EstimatorInfo):
            raise EstimatorError(f"estimator {printable(self._name)!r}: start() returned {printable(type(info).__name__)}, "
                                 "expected an EstimatorInfo")
        self._k = len(ctx.outputs)
        return info

    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        e = self._call(f"update() at t = {t_s:.6g} s", self._est.update, t_s, z)
        if not isinstance(e, Estimate):
            raise EstimatorError(f"estimator {printable(self._name)!r}: update() at t = {t_s:.6g} s returned "
                                 f"{printable(type(e).__name__)}, expected an Estimate")
        if self._k is not None:
            _sigma_ok(self._name, f"update() at t = {t_s:.6g} s:", e.sigma, (self._k,))
        return e

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        f = self._call("predict()", self._est.predict, horizons_s)
        if not isinstance(f, Forecast):
            raise EstimatorError(f"estimator {printable(self._name)!r}: predict() returned "
                                 f"{printable(type(f).__name__)}, expected a Forecast")
        if self._k is not None:
            _sigma_ok(self._name, "predict():", f.sigma, (len(np.atleast_1d(horizons_s)), self._k))
        return f

    def _update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        out = self._call("update_many()", self._est.update_many, t_s, Z, horizons_s)
        if not isinstance(out, BatchOutput):
            raise EstimatorError(f"estimator {printable(self._name)!r}: update_many() returned "
                                 f"{printable(type(out).__name__)}, expected a BatchOutput")
        if self._k is not None:
            n, H = len(t_s), len(np.atleast_1d(horizons_s))
            _sigma_ok(self._name, "update_many():", out.sigma, (n, self._k))
            _sigma_ok(self._name, "update_many(): forecast", out.pred_sigma, (n, H, self._k))
        return out

    def __repr__(self) -> str:
        return f"<guarded plugin estimator {self._name}: {self._est!r}>"
