"""The command line's ``--duration`` and ``--seed`` applied to a scenario, checked like the file's own keys."""

from __future__ import annotations

import re
from dataclasses import replace

from shipcast import units

from .fields import MAX_DURATION_S, ScenarioError
from .schema import Scenario

__all__ = ["with_overrides"]


def with_overrides(scn: Scenario, *, duration: str | float | None = None, seed: str | int | None = None) -> Scenario:
    """``scn`` with the command line's ``--duration`` and ``--seed`` applied, checked like the file's keys
    (the duration obeys the same 24 h cap, the seed is an integer ≥ 0)."""
    truth = scn.truth
    if duration is not None:
        try:
            d = units.parse_quantity(duration, "time", name="--duration")
        except units.UnitError as exc:
            raise ScenarioError(str(exc)) from None
        if not (truth.dt_s < d <= MAX_DURATION_S):
            raise ScenarioError(f"--duration: {duration!r} must be longer than the physics step ({truth.dt_s:g} s) "
                                f"and at most {MAX_DURATION_S:g} s (24 h)")
        truth = replace(truth, duration_s=d)
    if seed is not None:
        text = str(seed).strip()
        if not re.fullmatch(r"\+?\d+", text) or int(text) > 2**63 - 1:
            raise ScenarioError(f"--seed: {seed!r} must be an integer ≥ 0 and < 2**63")
        truth = replace(truth, seed=int(text))
    if truth is scn.truth:
        return scn
    try:
        return replace(scn, truth=truth)
    except ScenarioError as exc:
        raise ScenarioError(f"{scn.source}: with --duration/--seed: {exc}") from None
