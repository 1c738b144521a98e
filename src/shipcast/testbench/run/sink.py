"""Where a run's series go while it runs: written in order, block by block, and read back one at a time.

The runner hands every series on ``t`` to a sink as it is produced (a segment of truth, a block of
estimates), never holding a whole record itself.  :class:`MemorySink` keeps them in memory (the tests,
``compare``, sweeps); :class:`shipcast.io.spool.NpySpool` appends them to one ``.npy`` file each, so a
long run's memory does not grow with its duration.  Both satisfy :class:`SeriesSink`.

Keys are :class:`~shipcast.testbench.run.series.SeriesKey` for the series of the Result, or plain strings for
the runner's own per-sample work (landing flags, candidate NEES series) that :meth:`SeriesSink.finish`
drops.
"""

from __future__ import annotations

from typing import Hashable, Iterator, Mapping, Protocol

import numpy as np

from .series import SeriesKey

__all__ = ["SeriesSink", "MemorySink", "gap_block", "row_chunks"]


class SeriesSink(Protocol):
    """Series written in order: ``write(key, start, block)`` puts rows ``start …`` of a series (``start`` ≥ the
    rows written so far; a gap is filled with NaN, or False / 0 for a bool / integer series); ``put(key,
    array)`` stores a whole small array (curves, the fan, the hull mesh); ``rows(key)``, ``read(key)`` (the
    rows written so far) and ``read_rows(key, start, stop)`` read back; ``rename(src, dst)`` gives a series another key; ``finish(n)`` ends the run and returns the Result's store
    (``SeriesKey`` entries only), every series on ``t`` cut to ``n`` rows."""

    def write(self, key: Hashable, start: int, block: np.ndarray) -> None: ...

    def put(self, key: SeriesKey, array: np.ndarray) -> None: ...

    def rows(self, key: Hashable) -> int: ...

    def read(self, key: Hashable) -> np.ndarray: ...

    def __contains__(self, key: Hashable) -> bool: ...

    def keys(self) -> Iterator[Hashable]: ...

    def rename(self, src: Hashable, dst: Hashable) -> None: ...

    def read_rows(self, key: Hashable, start: int, stop: int) -> np.ndarray: ...

    def finish(self, n: int) -> Mapping[SeriesKey, np.ndarray]: ...


def gap_block(rows: int, like: np.ndarray) -> np.ndarray:
    """(rows, *like.shape[1:]) of ``like``'s dtype holding "nothing": NaN, False or 0."""
    fill = np.nan if np.issubdtype(like.dtype, np.floating) else 0
    return np.full((rows, *like.shape[1:]), fill, dtype=like.dtype)


class MemorySink:
    """A :class:`SeriesSink` in memory: each series a list of blocks, joined once when read or finished."""

    def __init__(self):
        self._blocks: dict[Hashable, list[np.ndarray]] = {}
        self._rows: dict[Hashable, int] = {}
        self._whole: dict[SeriesKey, np.ndarray] = {}

    def write(self, key: Hashable, start: int, block: np.ndarray) -> None:
        block = np.asarray(block)
        if block.ndim < 1:
            raise ValueError(f"series {key}: a block needs a first (time) axis, got shape {block.shape}")
        have = self._rows.get(key, 0)
        if start < have:
            raise ValueError(f"series {key}: rows from {start} written after {have} rows (writes are in order)")
        parts = self._blocks.setdefault(key, [])
        if start > have:
            parts.append(gap_block(start - have, block))
        parts.append(block.copy())
        self._rows[key] = start + block.shape[0]

    def put(self, key: SeriesKey, array: np.ndarray) -> None:
        self._whole[key] = np.asarray(array)

    def rows(self, key: Hashable) -> int:
        return self._rows.get(key, 0)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._rows or key in self._whole

    def keys(self) -> Iterator[Hashable]:
        yield from self._rows
        yield from self._whole

    def read(self, key: Hashable) -> np.ndarray:
        if key in self._whole:
            return self._whole[key]
        parts = self._blocks[key]
        if len(parts) > 1:  # join once, so later reads are free
            self._blocks[key] = parts = [np.concatenate(parts)]
        return parts[0]

    def rename(self, src: Hashable, dst: Hashable) -> None:
        if dst in self:
            raise ValueError(f"series {dst} exists already")
        self._blocks[dst] = self._blocks.pop(src)
        self._rows[dst] = self._rows.pop(src)

    def read_rows(self, key: Hashable, start: int, stop: int) -> np.ndarray:
        return self.read(key)[start:stop]

    def finish(self, n: int) -> dict[SeriesKey, np.ndarray]:
        out: dict[SeriesKey, np.ndarray] = {}
        for key in self._rows:
            if isinstance(key, SeriesKey):
                out[key] = self.read(key)[:n]
        out.update(self._whole)
        self._blocks.clear()
        return out


def row_chunks(sink: SeriesSink, key: Hashable, start: int, stop: int, *, rows: int = 1 << 16):
    """The rows ``start`` … ``stop`` − 1 of a series in consecutive chunks of ``rows`` (bounded memory)."""
    for a in range(start, stop, rows):
        yield sink.read_rows(key, a, min(a + rows, stop))
