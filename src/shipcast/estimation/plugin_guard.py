"""Plugin isolation: a user's estimator (``"module:Class"`` or ``"file.py:Class"``) runs behind a guard.

Whatever plugin code does while it is imported, constructed or called becomes one
:class:`~shipcast.estimation.protocol.EstimatorError` line naming the plugin, never a silent exit or a
traceback:

* ``sys.exit()`` / ``SystemExit``, any exception, and a call that runs longer than the timeout (a hang);
* results of the wrong type: ``start()`` returning something other than an
  :class:`~shipcast.estimation.protocol.EstimatorInfo`, ``update`` no ``Estimate``, ``predict`` no
  ``Forecast``, ``update_many`` no ``BatchOutput`` (the values, shapes and σ of every estimator are
  checked by the testbench's driver, :mod:`shipcast.testbench.run.drive`);
* while plugin code runs, ``sys.stdout`` is the standard error, so what a plugin prints never mixes
  with a command's ``--json`` output.

The timeout (s) of one plugin call (import, construction, ``start``, one ``update``/``predict``/
``update_many``) is :data:`DEFAULT_TIMEOUT_S` unless the environment variable ``SHIPCAST_PLUGIN_TIMEOUT``
gives another (a number of seconds > 0).  It is enforced by a watchdog thread that sends ``SIGALRM`` to
the main thread of the process (every sweep worker runs its cases there) once the deadline has passed;
in another thread a call has no time limit.  A plugin stuck inside C code that does not return to Python
is not stopped by it.  A ``KeyboardInterrupt`` always passes through.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import signal
import sys
import threading
import time
import traceback
from typing import Any, Callable

import numpy as np

from .protocol import BatchOutput, Estimate, EstimatorError, EstimatorInfo, Forecast

__all__ = ["DEFAULT_TIMEOUT_S", "TIMEOUT_ENV", "GuardedEstimator", "guarded_call", "plugin_timeout_s",
           "printable"]

#: seconds one plugin call may take before it counts as hung
DEFAULT_TIMEOUT_S = 600.0
#: environment variable that overrides :data:`DEFAULT_TIMEOUT_S` (seconds)
TIMEOUT_ENV = "SHIPCAST_PLUGIN_TIMEOUT"


class _PluginTimeout(BaseException):
    """Raised inside a plugin call by the watchdog's signal (a BaseException so a plugin's ``except Exception`` cannot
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


class _Watchdog:
    """The timer of guarded calls in the main thread: a call sets a deadline (the earliest of nested calls
    wins); a daemon thread, started at the first guarded call of a process, polls it every :data:`POLL_S`
    and, once it has passed, sends SIGALRM to the main thread, whose handler raises
    :class:`_PluginTimeout` in the plugin's code (a blocking ``time.sleep`` is interrupted too).  The
    handler stays installed (installing it per call would cost more than a small plugin's update); outside
    a passed deadline it hands the signal to the handler that was there before."""

    POLL_S = 0.05

    def __init__(self):
        self.deadline: float | None = None
        self.fired: float | None = None
        self.previous = None
        self.pid: int | None = None

    def _handler(self, signum, frame):
        d = self.deadline
        if d is not None and time.monotonic() >= d:
            raise _PluginTimeout()
        prev = self.previous
        if callable(prev):
            prev(signum, frame)

    def _poll(self, main_ident: int) -> None:
        while True:
            time.sleep(self.POLL_S)
            d = self.deadline
            if d is not None and d != self.fired and time.monotonic() >= d:
                self.fired = d
                signal.pthread_kill(main_ident, signal.SIGALRM)

    def usable(self) -> bool:
        """Whether this thread can be timed (the main thread, with pthread_kill); starts the watchdog."""
        if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_kill"):
            return False
        if self.pid != os.getpid():  # the first call in this process (a forked child has no watchdog thread)
            self.previous = signal.signal(signal.SIGALRM, self._handler)
            threading.Thread(target=self._poll, args=(threading.main_thread().ident,), daemon=True,
                             name="shipcast-plugin-watchdog").start()
            self.pid = os.getpid()
        return True

    def arm(self, timeout_s: float) -> float | None:
        """Set the deadline ``timeout_s`` from now (or keep an enclosing call's earlier one); returns the
        enclosing call's deadline for :meth:`disarm`."""
        outer = self.deadline
        d = time.monotonic() + timeout_s
        self.deadline = d if outer is None else min(outer, d)
        return outer

    def disarm(self, outer: float | None) -> None:
        self.deadline = outer


_WATCHDOG = _Watchdog()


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
    timed = _WATCHDOG.usable()
    try:
        if not timed:
            return fn(*args, **kwargs)
        outer = _WATCHDOG.arm(limit)
        try:
            return fn(*args, **kwargs)
        finally:
            _WATCHDOG.disarm(outer)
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


def where_and_hint(exc: BaseException) -> str:
    """`` (at FILE, line N)`` of the innermost frame of ``exc``, and for an attribute a dataclass (the estimator's
    context) does not have, ``; did you mean ctx.NAME?`` with its closest field: the end of a one-line error."""
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {printable(tb[-1].filename)}, line {tb[-1].lineno})" if tb else ""
    obj = getattr(exc, "obj", None) if isinstance(exc, AttributeError) else None
    if obj is not None and dataclasses.is_dataclass(obj) and isinstance(exc.name, str):
        close = difflib.get_close_matches(exc.name, [f.name for f in dataclasses.fields(obj)], n=1)
        if close:
            return f"{where}; did you mean ctx.{close[0]}?"
    return where


def raise_as_error(name: str, what: str) -> None:
    """Raise the exception being handled as one :class:`EstimatorError` line naming the plugin, where it was
    raised and, for a context field that does not exist, the closest that does."""
    exc = sys.exc_info()[1]
    raise EstimatorError(f"estimator {printable(name)!r}: {what} raised {type(exc).__name__}: "
                         f"{printable(exc)}{where_and_hint(exc)}") from None


class GuardedEstimator:
    """A plugin estimator behind :func:`guarded_call`, with the types of its results checked (module doc).

    ``est``: the plugin's object; ``name``: its spec (``"module:Class"``).  It has ``update_many`` only
    when the plugin has one; any other attribute is the plugin's own."""

    def __init__(self, est: Any, *, name: str):
        self._est = est
        self._name = name
        self._timeout_s = plugin_timeout_s()
        if callable(getattr(est, "update_many", None)):
            self.update_many = self._update_many

    def __getattr__(self, attr: str):
        if attr.startswith("_"):  # never the guard's own state (copy and pickle look these up first)
            raise AttributeError(attr)
        return getattr(self._est, attr)

    def _call(self, what: str, fn, *args):
        # an ordinary exception passes on to the driver, which names the estimator and the sample time
        return guarded_call(self._name, what, fn, *args, timeout_s=self._timeout_s, exceptions=what == "start()")

    def start(self, ctx, *, rng: np.random.Generator) -> EstimatorInfo:
        info = self._call("start()", lambda: self._est.start(ctx, rng=rng))
        if not isinstance(info, EstimatorInfo):
            raise EstimatorError(f"estimator {printable(self._name)!r}: start() returned {printable(type(info).__name__)}, "
                                 "expected an EstimatorInfo")
        return info

    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        e = self._call(f"update() at t = {t_s:.6g} s", self._est.update, t_s, z)
        if not isinstance(e, Estimate):
            raise EstimatorError(f"estimator {printable(self._name)!r}: update() at t = {t_s:.6g} s returned "
                                 f"{printable(type(e).__name__)}, expected an Estimate")
        return e

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        f = self._call("predict()", self._est.predict, horizons_s)
        if not isinstance(f, Forecast):
            raise EstimatorError(f"estimator {printable(self._name)!r}: predict() returned "
                                 f"{printable(type(f).__name__)}, expected a Forecast")
        return f

    def _update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        out = self._call("update_many()", self._est.update_many, t_s, Z, horizons_s)
        if not isinstance(out, BatchOutput):
            raise EstimatorError(f"estimator {printable(self._name)!r}: update_many() returned "
                                 f"{printable(type(out).__name__)}, expected a BatchOutput")
        return out

    def __repr__(self) -> str:
        return f"<guarded plugin estimator {self._name}: {self._est!r}>"
