"""Accuracy gates: a scenario's ``[gates]`` table of bounds, checked against a run's scores.

A user's CI runs ``shipcast gate SCENARIO`` and fails when an estimator stops meeting its bounds; the
project's own model-consistent gates are the same mechanism.  The table::

    [gates]
    k = 4                                   # "auto" = k sampling standard errors (default 4)

    [gates.estimation]                      # RMS estimation error / the estimator's σ, per output
    "*" = { target = 1.0, tol = "auto" }    # every scored output: |ratio − 1| ≤ k SE
    heave = { lo = 0.92, hi = 1.08 }        # or a range (an explicit output overrides "*")

    [gates.nees]
    band = "auto"                           # the time-averaged NEES inside its 95 % χ² band, or [lo, hi]

    [gates.prediction."5s"]                 # normalised prediction error at 5 s below a ceiling
    roll = { max = 0.5 }
    "*" = { max = 0.9, tol = "auto" }       # ≤ 0.9 + k SE ("not significantly worse than 0.9")

    [gates.prediction_ratio."5s"]           # RMS prediction error / the estimator's σ at 5 s (1 = honest)
    "*" = { target = 1.0, tol = "auto" }    # the same forms as [gates.estimation]

    [gates.horizon]                         # empirical horizon at the scenario's threshold (25 %) above a floor
    roll = { min = "3s" }                   # s; tol in s (a number; no "auto")

    [gates.landing]
    false_safe = { max = 0.02 }             # landing-window false-"safe" rate below a ceiling

A tolerance ``tol`` is a number (the score's own units) or ``"auto"``: k standard errors of the measured
score from the autocovariance of the measured error series (:mod:`.statistics`), which holds for any
estimator.  ``"*"`` stands for every output the run scores in that section.

:func:`parse_gates` turns the table into a :class:`GateSpec` (one-line :class:`GateError` naming the key
and the value); :func:`evaluate_gates` checks a scores mapping of the runner's shape (``result.scores``:
``estimation.<dof>.ratio``, ``prediction.<h>s.<dof>.{normalised_error,ratio}``, ``horizon_s.<dof>.empirical``,
``consistency.nees.{mean,band,in_band}``, ``deck.false_safe``) and, for ``"auto"``, the error series
(:data:`SERIES_KEYS`), returning a :class:`GateReport` of frozen :class:`GateResult`.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from ...conventions import ShipcastError, horizon_label
from ...units import UnitError, number_problem, parse_duration
from .statistics import StatisticsError, mean_standard_error, rms_error

__all__ = ["GateError", "Gate", "GateSpec", "GateResult", "GateReport", "parse_gates", "evaluate_gates",
           "series_from_result", "gate_result", "SERIES_KEYS", "DEFAULT_K", "scored_outputs", "check_gate_outputs"]

#: "auto" tolerances are this many sampling standard errors unless ``[gates] k`` says otherwise; 4 SE
#: leave a false alarm probability of 6e-5 per gate for a Gaussian score (the project's own gates use 4)
DEFAULT_K = 4.0

#: the series :func:`evaluate_gates` reads for an "auto" tolerance (``{dof}``, ``{h}`` filled in);
#: errors are estimate − truth over the scoring window (SI), aligned sample by sample with their companions
SERIES_KEYS = {
    "estimation": ("estimation.{dof}.error", "estimation.{dof}.sigma"),  # errors (N,); σ (N,) optional
    "prediction": ("prediction.{h}.{dof}.error", "prediction.{h}.{dof}.truth"),  # errors; truth at the
    # predicted times (optional: without it the normaliser's own sampling error is left out)
    "prediction_ratio": ("prediction.{h}.{dof}.error", "prediction.{h}.{dof}.sigma"),  # errors; σ (optional)
    "landing": ("deck.false_safe",),  # (N,) 1 where the flag said "safe" and the deck was not, else 0
}

Kind = Literal["range", "ceiling", "floor", "band"]
_SECTIONS = ("k", "estimation", "nees", "prediction", "prediction_ratio", "horizon", "landing")


class GateError(ShipcastError):
    """A ``[gates]`` table that cannot be parsed, or gates that do not fit the run's scores."""


@dataclass(frozen=True)
class Gate:
    """One bound.  ``section`` (estimation, nees, prediction, prediction_ratio, horizon, landing), ``output`` (a DOF, a
    deck output, ``"*"`` or None), ``horizon`` (the label ``"5s"``, prediction sections only), ``kind``:
    ``range`` (lo ≤ m ≤ hi, or |m − target| ≤ tol), ``ceiling`` (m ≤ hi + tol), ``floor`` (m ≥ lo − tol),
    ``band`` (the NEES inside ``lo``/``hi``, or inside its own χ² band when ``auto_band``)."""

    section: str
    kind: Kind
    output: str | None = None
    horizon: str | None = None
    lo: float = -math.inf
    hi: float = math.inf
    target: float | None = None
    tol: float | Literal["auto"] = 0.0
    auto_band: bool = False

    def name_for(self, output: str | None) -> str:
        """The gate's name for one output: ``estimation.heave.ratio``, ``prediction.5s.roll.normalised_error``,
        ``horizon_s.roll.empirical``, ``consistency.nees.mean``, ``deck.false_safe`` (the scores' keys)."""
        return {"estimation": f"estimation.{output}.ratio",
                "prediction": f"prediction.{self.horizon}.{output}.normalised_error",
                "prediction_ratio": f"prediction.{self.horizon}.{output}.ratio",
                "horizon": f"horizon_s.{output}.empirical", "nees": "consistency.nees.mean",
                "landing": "deck.false_safe"}[self.section]


@dataclass(frozen=True)
class GateSpec:
    """A parsed ``[gates]`` table: the gates in file order and ``k`` for "auto" tolerances."""

    gates: tuple[Gate, ...]
    k: float = DEFAULT_K
    source: str = "[gates]"


@dataclass(frozen=True)
class GateResult:
    """One gate's outcome: ``name`` (the score's key), ``measured``, ``bound`` (lo, hi) after the
    tolerance (±inf for one side), ``passed``, ``detail`` (one line: the rule, the tolerance, the SE),
    ``se`` the measured score's sampling SE where one was computed (else None)."""

    name: str
    measured: float
    bound: tuple[float, float]
    passed: bool
    detail: str
    se: float | None = None

    def line(self) -> str:
        """``PASS estimation.heave.ratio = 1.013; bound [0.92, 1.08]; target 1 ± 0.08``."""
        lo, hi = self.bound
        where = (f"[{lo:.4g}, {hi:.4g}]" if math.isfinite(lo) and math.isfinite(hi) else
                 f"<= {hi:.4g}" if math.isfinite(hi) else f">= {lo:.4g}")
        return f"{'PASS' if self.passed else 'FAIL'} {self.name} = {self.measured:.4g}; bound {where}; {self.detail}"


@dataclass(frozen=True)
class GateReport:
    """All gates of one run: ``results`` in order, ``suite`` (scenario / estimator)."""

    results: tuple[GateResult, ...]
    suite: str = "shipcast"
    meta: Mapping[str, Any] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)

    @property
    def failed(self) -> tuple[GateResult, ...]:
        return tuple(r for r in self.results if not r.passed)

    def lines(self) -> list[str]:
        return [r.line() for r in self.results]

    @property
    def exit_code(self) -> int:
        """0 when every gate passed, 1 otherwise (the CLI's 2 is for bad input: a raised GateError)."""
        return 0 if self.passed else 1


# ---------------------------------------------------------------------------------------------- parsing
def _err(source: str, where: str, problem: str) -> GateError:
    return GateError(f"{source}: [{where}] {problem}")


def _number(source, where, key, value, *, positive=False) -> float:
    problem = number_problem(value, lo=0.0 if positive else None)
    if problem:
        raise _err(source, where, f"{key}: {problem}")
    return float(value)


def _tol(source, where, value, *, auto_ok=True):
    if value == "auto":
        if not auto_ok:
            raise _err(source, where, "tol: 'auto' is not available here (no sampling SE of this score); "
                                      "give a number")
        return "auto"
    if isinstance(value, str):
        raise _err(source, where, f"tol: expected a number >= 0 or \"auto\", got {value!r}")
    return _number(source, where, "tol", value, positive=True)


def _table(source, where, value) -> Mapping:
    if not isinstance(value, Mapping):
        raise _err(source, where, f"expected a table, got {type(value).__name__} {value!r}")
    return value


def _keys(source, where, t: Mapping, allowed: Sequence[str]) -> None:
    for key in t:
        if key not in allowed:
            raise _err(source, where, f"{key}: unknown key (allowed: {', '.join(allowed)})")


def _range_gate(source, where, section, output, t, horizon=None) -> Gate:
    """estimation: {target, tol} or {lo, hi}."""
    t = _table(source, where, t)
    _keys(source, where, t, ("target", "tol", "lo", "hi"))
    if "lo" in t or "hi" in t:
        if "target" in t or "tol" in t:
            raise _err(source, where, "give either lo and hi, or target and tol, not both")
        if "lo" not in t or "hi" not in t:
            raise _err(source, where, f"{'hi' if 'lo' in t else 'lo'}: missing (a range needs lo and hi)")
        lo, hi = _number(source, where, "lo", t["lo"]), _number(source, where, "hi", t["hi"])
        if not lo <= hi:
            raise _err(source, where, f"lo = {lo:g} is above hi = {hi:g}")
        return Gate(section=section, kind="range", output=output, horizon=horizon, lo=lo, hi=hi)
    if "target" not in t:
        raise _err(source, where, "target: missing (give target and tol, or lo and hi)")
    target = _number(source, where, "target", t["target"])
    if "tol" not in t:
        raise _err(source, where, "tol: missing (a number >= 0 or \"auto\")")
    return Gate(section=section, kind="range", output=output, horizon=horizon, target=target,
                tol=_tol(source, where, t["tol"]))


def _one_sided(source, where, section, output, t, bound_key, *, horizon=None, auto_ok=True, duration=False) -> Gate:
    t = _table(source, where, t)
    _keys(source, where, t, (bound_key, "tol"))
    if bound_key not in t:
        raise _err(source, where, f"{bound_key}: missing")
    v = t[bound_key]
    if duration:
        try:
            b = parse_duration(v, name=bound_key)
        except UnitError as exc:
            raise _err(source, where, str(exc)) from None
    else:
        b = _number(source, where, bound_key, v)
    tol = _tol(source, where, t.get("tol", 0.0), auto_ok=auto_ok)
    if bound_key == "max":
        return Gate(section=section, kind="ceiling", output=output, horizon=horizon, hi=b, tol=tol)
    return Gate(section=section, kind="floor", output=output, horizon=horizon, lo=b, tol=tol)


def _horizon_label(source, where, key) -> str:
    try:
        h = parse_duration(key, name="horizon")
    except UnitError as exc:
        raise _err(source, where, f"{key!r}: not a horizon ({exc})") from None
    if h <= 0:
        raise _err(source, where, f"{key!r}: a prediction horizon must be > 0 s")
    return horizon_label(h)


def parse_gates(table: Mapping[str, Any], *, source: str = "scenario") -> GateSpec:
    """Parse a ``[gates]`` table (the module docstring shows every form).

    Raises :class:`GateError`: ``"<source>: [gates.estimation.heave] tol: expected a number >= 0 or
    "auto", got 'x'"`` — the file, the table, the key, the value and the problem.
    """
    t = _table(source, "gates", table)
    _keys(source, "gates", t, _SECTIONS)
    k = DEFAULT_K
    if "k" in t:
        k = _number(source, "gates", "k", t["k"])
        if not k > 0:
            raise _err(source, "gates", f"k: must be > 0 standard errors, got {t['k']!r}")
    gates: list[Gate] = []
    for section in _SECTIONS[1:]:
        if section not in t:
            continue
        where = f"gates.{section}"
        sec = _table(source, where, t[section])
        if section == "estimation":
            for out, spec in sec.items():
                gates.append(_range_gate(source, f"{where}.{out}", "estimation", out, spec))
        elif section == "nees":
            _keys(source, where, sec, ("band",))
            band = sec.get("band", "auto")
            if band == "auto":
                gates.append(Gate(section="nees", kind="band", auto_band=True))
            else:
                if not (isinstance(band, (list, tuple)) and len(band) == 2):
                    raise _err(source, where, f"band: expected \"auto\" or [lo, hi], got {band!r}")
                lo, hi = (_number(source, where, "band", b) for b in band)
                if not 0 <= lo <= hi:
                    raise _err(source, where, f"band: need 0 <= lo <= hi, got {list(band)!r}")
                gates.append(Gate(section="nees", kind="band", lo=lo, hi=hi))
        elif section == "prediction":
            for hkey, outs in sec.items():
                lab = _horizon_label(source, where, hkey)
                for out, spec in _table(source, f"{where}.{hkey}", outs).items():
                    gates.append(_one_sided(source, f"{where}.{hkey}.{out}", "prediction", out, spec, "max",
                                            horizon=lab))
        elif section == "prediction_ratio":
            for hkey, outs in sec.items():
                lab = _horizon_label(source, where, hkey)
                for out, spec in _table(source, f"{where}.{hkey}", outs).items():
                    gates.append(_range_gate(source, f"{where}.{hkey}.{out}", "prediction_ratio", out, spec,
                                             horizon=lab))
        elif section == "horizon":
            for out, spec in sec.items():
                gates.append(_one_sided(source, f"{where}.{out}", "horizon", out, spec, "min", auto_ok=False,
                                        duration=True))
        elif section == "landing":
            _keys(source, where, sec, ("false_safe",))
            if "false_safe" not in sec:
                raise _err(source, where, "false_safe: missing (false_safe = { max = ... })")
            g = _one_sided(source, f"{where}.false_safe", "landing", None, sec["false_safe"], "max")
            if not 0.0 <= g.hi <= 1.0:
                raise _err(source, f"{where}.false_safe", f"max: a rate must lie in [0, 1], got {g.hi!r}")
            gates.append(g)
    if not gates:
        raise _err(source, "gates", "no gates: give at least one of " + ", ".join(_SECTIONS[1:]))
    return GateSpec(gates=tuple(gates), k=k, source=source)


def scored_outputs(dofs: Sequence[str], *, deck_dofs: Sequence[str] | None = None) -> tuple[str, ...]:
    """The outputs a run scores: the group's ``dofs``, and with a deck point (``deck_dofs``: the DOFs the
    truth moves) ``deck.vertical`` where heave and pitch are among them, ``deck.lateral`` where sway, roll, yaw are."""
    outs = list(dofs)
    if deck_dofs is not None:
        have = set(deck_dofs)
        if {"heave", "pitch"} <= have:
            outs.append("deck.vertical")
        if {"sway", "roll", "yaw"} <= have:
            outs.append("deck.lateral")
    return tuple(outs)


def check_gate_outputs(spec: GateSpec, outputs: Sequence[str]) -> None:
    """Refuse, before anything runs, a gate on an output the run does not score (a misspelt ``rol``): one
    :class:`GateError` naming the table, the output, what is scored and the closest name."""
    for g in spec.gates:
        if g.output in (None, "*") or g.output in outputs:
            continue
        where = f"gates.{g.section}" + (f".{g.horizon}" if g.horizon else "") + f".{g.output}"
        close = difflib.get_close_matches(g.output, outputs, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise _err(spec.source, where, f"{g.output!r} is not an output this scenario scores (it scores: "
                   f"{', '.join(outputs)}){hint}")


# ---------------------------------------------------------------------------------------------- evaluation
def _get(scores: Mapping, path: Sequence[str], source: str, gate_name: str):
    node: Any = scores
    for i, key in enumerate(path):
        if not isinstance(node, Mapping) or key not in node:
            have = sorted(node) if isinstance(node, Mapping) else []
            at = ".".join(path[:i]) or "scores"
            raise GateError(f"{source}: gate {gate_name}: the run has no {'.'.join(path[: i + 1])!r} "
                            f"({at} holds: {', '.join(map(str, have)) or 'nothing'})")
        node = node[key]
    return node


def _outputs(gates: Sequence[Gate], available: Sequence[str]):
    """[(gate, output)] with "*" expanded over ``available`` and explicit outputs overriding it."""
    explicit = {g.output for g in gates if g.output != "*"}
    out = []
    for g in gates:
        if g.output == "*":
            out += [(g, o) for o in available if o not in explicit]
        else:
            out.append((g, g.output))
    return out


def _auto_se(g: Gate, output: str | None, measured: float, series: Mapping[str, np.ndarray] | None,
             source: str, name: str) -> float:
    """k-free SE of the measured score from the error series (see SERIES_KEYS)."""
    keys = SERIES_KEYS[g.section]
    fill = {"dof": output, "h": g.horizon}
    need, *opt = (k.format(**fill) for k in keys)
    if series is None or need not in series:
        raise GateError(f"{source}: gate {name}: tol = \"auto\" needs the error series {need!r}, "
                        "which the run did not provide")
    try:
        if g.section == "landing":
            se, _ = mean_standard_error(np.asarray(series[need], float)[np.isfinite(series[need])])
            return se
        companion = series.get(opt[0]) if opt else None
        if g.section in ("estimation", "prediction_ratio"):
            r = rms_error(series[need], sigma=companion) if companion is not None else rms_error(series[need])
        else:
            r = rms_error(series[need], truth=companion) if companion is not None else rms_error(series[need])
    except StatisticsError as exc:
        raise GateError(f"{source}: gate {name}: {exc}") from None
    if companion is None:  # the score is the RMS over a fixed normaliser: same relative SE
        return abs(measured) * r.relative_se if r.value else 0.0
    return r.se


def _judge(g: Gate, name: str, measured: float, k: float, se: float | None) -> GateResult:
    auto = g.tol == "auto"
    tol = k * se if auto else float(g.tol)
    tol_txt = f"{k:g} SE (SE {se:.3g})" if auto else f"{tol:g}"
    if g.kind == "range" and g.target is not None:
        lo, hi = g.target - tol, g.target + tol
        rule = f"target {g.target:g} ± {tol_txt}"
    elif g.kind == "range":
        lo, hi, rule = g.lo, g.hi, "fixed range"
    elif g.kind == "ceiling":
        lo, hi = -math.inf, g.hi + tol
        rule = f"ceiling {g.hi:g}" + (f" + {tol_txt}" if auto or tol else "")
    else:
        lo, hi = g.lo - tol, math.inf
        rule = f"floor {g.lo:g}" + (f" − {tol_txt}" if auto or tol else "")
    if not math.isfinite(measured) and not (math.isinf(measured) and g.kind == "floor" and measured > 0):
        return GateResult(name=name, measured=measured, bound=(lo, hi), passed=False,
                          detail=f"{rule}; not measured ({measured})", se=se)
    passed = lo <= measured <= hi
    return GateResult(name=name, measured=measured, bound=(lo, hi), passed=bool(passed), detail=rule, se=se)


def evaluate_gates(spec: GateSpec, scores: Mapping[str, Any], *, series: Mapping[str, np.ndarray] | None = None,
                   suite: str = "shipcast") -> GateReport:
    """Check every gate of ``spec`` against ``scores`` (the runner's ``result.scores`` shape).

    ``series``: the error series for "auto" tolerances, keyed as :data:`SERIES_KEYS` (over the scoring
    window; NaN samples are left out).  Raises :class:`GateError` for a gate the run cannot answer (an
    output, horizon or deck point the scenario does not score, or a missing series for "auto"); a
    score that is NaN (an estimator that does not estimate that output) is a failed gate.  Results come
    section by section (estimation, nees, prediction, horizon, landing), in file order within each.
    """
    src = spec.source
    if hasattr(scores, "to_dict") and not isinstance(scores, Mapping):  # the runner's typed Scores
        scores = scores.to_dict()
    results: list[GateResult] = []

    def check(g: Gate, out: str | None, path: tuple[str, ...]) -> None:
        name = g.name_for(out)
        measured = float(_get(scores, path, src, name))
        se = _auto_se(g, out, measured, series, src, name) if g.tol == "auto" else None
        results.append(_judge(g, name, measured, spec.k, se))

    for section in _SECTIONS[1:]:
        mine = [g for g in spec.gates if g.section == section]
        if not mine:
            continue
        if section in ("estimation", "horizon"):
            key, leaf = ("estimation", "ratio") if section == "estimation" else ("horizon_s", "empirical")
            available = list(_get(scores, (key,), src, mine[0].name_for(mine[0].output)))
            for g, out in _outputs(mine, available):
                check(g, out, (key, out, leaf))
        elif section in ("prediction", "prediction_ratio"):
            leaf = "normalised_error" if section == "prediction" else "ratio"
            for h in dict.fromkeys(g.horizon for g in mine):
                at_h = [g for g in mine if g.horizon == h]
                available = list(_get(scores, ("prediction", h), src, at_h[0].name_for(at_h[0].output)))
                for g, out in _outputs(at_h, available):
                    check(g, out, ("prediction", h, out, leaf))
        elif section == "nees":
            results += [_nees(g, scores) for g in mine]
        else:
            for g in mine:
                check(g, None, ("deck", "false_safe"))
    return GateReport(results=tuple(results), suite=suite)


def series_from_result(result: Any) -> dict[str, np.ndarray]:
    """The error series of :data:`SERIES_KEYS` from a run's ``Result`` (its typed series and
    ``scores["scoring_window"]["skip_s"]``), over the samples the runner scored:

    * ``estimation.<o>.error`` = ``est.<o>`` − ``truth.<o>`` and ``estimation.<o>.sigma`` = ``sigma.<o>`` at
      t ≥ skip (the σ only where the estimator gave one everywhere there);
    * ``prediction.<h>s.<o>.error`` = ``pred.<o>.<h>s`` − ``truth.<o>``, ``….truth`` = ``truth.<o>`` and
      ``….sigma`` = ``pred_sigma.<o>.<h>s`` (where finite throughout) at the predicted times t whose issue
      time t − h is ≥ skip and where the prediction is finite.

    * ``deck.false_safe``: the runner's per-issue-time indicator (1 where the flag said "safe" and the deck
      was not) from ``result.score_series``, where the run has a deck point.
    """
    t = np.asarray(result.t, float)
    skip = float(_scores_of(result)["scoring_window"]["skip_s"])
    valid = t >= skip
    out: dict[str, np.ndarray] = {}
    for key in result.keys("est"):
        o = key.name
        truth = result.series("truth", o)
        if truth is None:
            continue
        out[f"estimation.{o}.error"] = (np.asarray(result.store[key], float) - truth)[valid]
        sig = result.series("sigma", o)
        if sig is not None and np.all(np.isfinite(np.asarray(sig)[valid])):
            out[f"estimation.{o}.sigma"] = np.asarray(sig, float)[valid]
    for key in result.keys("pred"):
        o, h = key.name, key.horizon_s
        truth = result.series("truth", o)
        if truth is None:
            continue
        lab = horizon_label(h)
        pred = np.asarray(result.store[key], float)
        m = np.isfinite(pred) & (t - h >= skip - 1e-9)
        out[f"prediction.{lab}.{o}.error"] = pred[m] - truth[m]
        out[f"prediction.{lab}.{o}.truth"] = np.asarray(truth, float)[m]
        ps = result.series("pred_sigma", o, h)
        if ps is not None and np.all(np.isfinite(np.asarray(ps)[m])):
            out[f"prediction.{lab}.{o}.sigma"] = np.asarray(ps, float)[m]
    fs = getattr(result, "score_series", {}).get("deck.false_safe")
    if fs is not None:
        out["deck.false_safe"] = np.asarray(fs, float)
    return out


def gate_result(spec: GateSpec, result: Any, *, suite: str | None = None) -> GateReport:
    """:func:`evaluate_gates` on a run's ``Result``: its scores, and its series for "auto" tolerances
    (:func:`series_from_result`).  ``suite`` defaults to the scenario's name and the estimator's."""
    scores = _scores_of(result)
    if suite is None:
        est = scores.get("estimator", {}).get("name", "")
        scn = getattr(getattr(result, "scenario", None), "name", None) or result.meta.get("scenario", "run")
        suite = f"{scn}/{est}" if est else str(scn)
    return evaluate_gates(spec, scores, series=series_from_result(result), suite=suite)


def _scores_of(result: Any) -> Mapping[str, Any]:
    """A run's scores in their dict form: a Result's typed scores' ``to_dict()``, or a mapping as given."""
    s = result.scores
    return s.to_dict() if hasattr(s, "to_dict") else (s if isinstance(s, Mapping) else {})


def _nees(g: Gate, scores: Mapping) -> GateResult:
    name = g.name_for(None)
    nees = scores.get("consistency", {}).get("nees") if isinstance(scores.get("consistency"), Mapping) else None
    if not isinstance(nees, Mapping) or "mean" not in nees:
        return GateResult(name=name, measured=math.nan, bound=(g.lo, g.hi), passed=False,
                          detail="no NEES in the scores (an estimator without a covariance)")
    measured = float(nees["mean"])
    if g.auto_band:
        lo, hi = (float(b) for b in nees.get("band", (math.nan, math.nan)))
        rule = (f"95 % χ² band of the mean over {float(nees.get('n_eff', math.nan)):.4g} effective samples, "
                f"widened for the τ measured on this run (Student t, {float(nees.get('band_dof', math.nan)):.3g} dof)")
    else:
        lo, hi = g.lo, g.hi
        rule = f"band [{lo:g}, {hi:g}]"
    ok = math.isfinite(measured) and lo <= measured <= hi
    return GateResult(name=name, measured=measured, bound=(lo, hi), passed=bool(ok),
                      detail=rule if math.isfinite(measured) else f"{rule}; not measured ({measured})")
