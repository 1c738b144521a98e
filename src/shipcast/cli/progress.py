"""Progress of a run's stages: a tqdm bar on a terminal, a log-friendly line every 10 % otherwise.

The callback has the runner's signature ``progress(stage, done, total)``.  The rate is measured from the
first report of a stage (tqdm's ``initial``), so a stage whose first report comes after a chunk of work
shows the rate of the work it has seen, not that chunk divided by a few microseconds.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, TextIO

__all__ = ["ProgressReporter"]


class ProgressReporter:
    """``progress(stage, done, total)`` for the CLI.

    Parameters
    ----------
    stream : where to write (default sys.stderr).
    tty : draw tqdm bars (default: ``stream.isatty()``); else print ``PREFIX: truth  30 % (…)`` lines at
        every ``step_percent`` (10 by default).
    prefix : the command name the lines start with.
    """

    def __init__(self, *, stream: TextIO | None = None, tty: bool | None = None, prefix: str = "shipcast run",
                 step_percent: int = 10, clock: Callable[[], float] = time.perf_counter):
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)()) if tty is None else bool(tty)
        self.prefix, self.step, self.clock = prefix, int(step_percent), clock
        self._bars: dict = {}
        self._state: dict[str, tuple[float, int, int]] = {}  # stage -> (start time, start count, next percent)

    def __call__(self, stage: str, done: int, total: int) -> None:
        if self.tty:
            self._bar(stage, done, total)
        else:
            self._line(stage, done, total)

    def _bar(self, stage: str, done: int, total: int) -> None:
        from tqdm import tqdm  # CLI only; a dependency of shipcast

        bar = self._bars.get(stage)
        if bar is None:
            bar = self._bars[stage] = tqdm(total=total, initial=done, desc=f"{stage:>7}", unit="step",
                                           unit_scale=True, leave=False, file=self.stream, dynamic_ncols=True)
        bar.update(done - bar.n)

    def _line(self, stage: str, done: int, total: int) -> None:
        now = self.clock()
        if stage not in self._state:
            self._state[stage] = (now, done, self.step)
        t0, d0, nxt = self._state[stage]
        pct = 100.0 * done / total if total else 100.0
        if pct + 1e-9 < nxt and done < total:
            return
        while nxt <= pct + 1e-9:
            nxt += self.step
        self._state[stage] = (t0, d0, nxt)
        el = now - t0
        rate = (done - d0) / el if el > 0 and done > d0 else float("nan")
        rate_s = f", {rate:,.0f} steps/s" if rate == rate else ""
        print(f"{self.prefix}: {stage} {pct:3.0f} % ({done}/{total} steps, {el:.1f} s{rate_s})",
              file=self.stream, flush=True)

    def close(self) -> None:
        for b in self._bars.values():
            b.close()
        self._bars.clear()
