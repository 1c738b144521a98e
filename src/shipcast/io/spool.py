"""A run's series on disk while it runs: one ``.npy`` file per series, written by appends.

:class:`NpySpool` is the :class:`~shipcast.testbench.run.sink.SeriesSink` of ``shipcast run``: each series
is a ``.npy`` file in a spool folder (inside the run's own incoming folder), created with the record's
planned shape in its header and appended to block by block (plain ``write`` calls, no memory map, so the
resident memory stays that of one block).  A series is read back whole only when a score asks for it
(:meth:`NpySpool.read`: 8 bytes × N, 6.9 MB for 24 h at 10 Hz).

:meth:`NpySpool.finish` gives the Result's store, a :class:`SpooledStore`: a mapping that loads a series
when it is looked up, and whose :class:`SpooledArray` entries
:func:`shipcast.io.results.write_timeseries` copies into ``timeseries.npz`` piecewise, with the header of
the rows actually written (a partial run's shorter record included).  :meth:`NpySpool.close` deletes
the folder.
"""

from __future__ import annotations

import logging
import shutil
from pathlib import Path
from typing import Hashable, Iterator, Mapping

import numpy as np
from numpy.lib import format as npy

from ..testbench.run.series import SeriesKey
from .series_names import series_name
from ..testbench.run.sink import gap_block

LOG = logging.getLogger(__name__)

__all__ = ["NpySpool", "SpooledArray", "SpooledStore", "NpzStore", "npz_store", "COPY_BYTES", "SPOOL_NAME"]

#: the spool folder's name inside a run's incoming folder (removed before the run is published)
SPOOL_NAME = ".spool"
#: bytes per read or write when a spooled series is copied (bounded memory)
COPY_BYTES = 4 << 20


class SpooledArray:
    """The first ``rows`` rows of a spooled ``.npy`` file: ``shape``, ``dtype``, :meth:`load` (a fresh array)
    and :meth:`write_npy` (an ``.npy`` of those rows into an open binary file, piecewise)."""

    def __init__(self, path: Path, *, dtype: np.dtype, trail: tuple[int, ...], rows: int, offset: int):
        self.path, self.dtype, self.trail, self.rows, self.offset = path, np.dtype(dtype), trail, int(rows), offset

    @property
    def shape(self) -> tuple[int, ...]:
        return (self.rows, *self.trail)

    @property
    def ndim(self) -> int:
        return 1 + len(self.trail)

    @property
    def nbytes(self) -> int:
        return self.rows * int(np.prod(self.trail, dtype=np.int64)) * self.dtype.itemsize

    def load(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Rows ``start`` … ``stop`` − 1 (default: all) as a fresh array."""
        stop = self.rows if stop is None else max(start, min(stop, self.rows))
        per_row = int(np.prod(self.trail, dtype=np.int64))
        count = (stop - start) * per_row
        with open(self.path, "rb") as fh:
            fh.seek(self.offset + start * per_row * self.dtype.itemsize)
            a = np.fromfile(fh, dtype=self.dtype, count=count)
        if a.size != count:
            raise OSError(f"{self.path}: {a.size} values on disk, {count} expected")
        return a.reshape((stop - start, *self.trail))

    def write_npy(self, out) -> None:
        npy.write_array_header_1_0(out, {"descr": npy.dtype_to_descr(self.dtype), "fortran_order": False,
                                         "shape": self.shape})
        left = self.nbytes
        with open(self.path, "rb") as fh:
            fh.seek(self.offset)
            while left:
                buf = fh.read(min(COPY_BYTES, left))
                if not buf:
                    raise OSError(f"{self.path}: ended {left} bytes early")
                out.write(buf)
                left -= len(buf)


class SpooledStore(Mapping):
    """A Result's store on disk: ``store[key]`` loads the series (a fresh ndarray); :meth:`raw` gives the
    :class:`SpooledArray` (or the in-memory array of a small whole series) without loading it."""

    def __init__(self, entries: Mapping[SeriesKey, "SpooledArray | np.ndarray"]):
        self._entries = dict(entries)

    def __getitem__(self, key: SeriesKey) -> np.ndarray:
        e = self._entries[key]
        return e.load() if isinstance(e, SpooledArray) else e

    def raw(self, key: SeriesKey):
        return self._entries[key]

    def __iter__(self) -> Iterator[SeriesKey]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key) -> bool:
        return key in self._entries


class _File:
    __slots__ = ("path", "dtype", "trail", "rows", "fh", "offset")


class NpySpool:
    """A :class:`~shipcast.testbench.run.sink.SeriesSink` on disk (module doc).  ``folder`` must not exist yet (it
    is created); ``n_rows``: the record's planned samples, written in each file's header."""

    def __init__(self, folder: str | Path, *, n_rows: int):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True)
        self.n_rows = int(n_rows)
        self._files: dict[Hashable, _File] = {}
        self._whole: dict[SeriesKey, np.ndarray] = {}
        self._count = 0

    def _create(self, key: Hashable, block: np.ndarray) -> _File:
        f = _File()
        self._count += 1
        f.path = self.folder / f"{self._count:05d}.npy"
        f.dtype, f.trail, f.rows = block.dtype, tuple(block.shape[1:]), 0
        f.fh = open(f.path, "wb")
        npy.write_array_header_1_0(f.fh, {"descr": npy.dtype_to_descr(f.dtype), "fortran_order": False,
                                          "shape": (self.n_rows, *f.trail)})
        f.offset = f.fh.tell()
        self._files[key] = f
        return f

    def write(self, key: Hashable, start: int, block: np.ndarray) -> None:
        block = np.asarray(block)
        if block.ndim < 1:
            raise ValueError(f"series {key}: a block needs a first (time) axis, got shape {block.shape}")
        f = self._files.get(key) or self._create(key, block)
        if start < f.rows:
            raise ValueError(f"series {key}: rows from {start} written after {f.rows} rows (writes are in order)")
        if tuple(block.shape[1:]) != f.trail:
            raise ValueError(f"series {key}: block rows of shape {block.shape[1:]}, the series has {f.trail}")
        if start > f.rows:
            f.fh.write(gap_block(start - f.rows, block.astype(f.dtype, copy=False)).tobytes())
        f.fh.write(np.ascontiguousarray(block, dtype=f.dtype).tobytes())
        f.rows = start + block.shape[0]

    def put(self, key: SeriesKey, array: np.ndarray) -> None:
        self._whole[key] = np.asarray(array)

    def rows(self, key: Hashable) -> int:
        f = self._files.get(key)
        return 0 if f is None else f.rows

    def __contains__(self, key: Hashable) -> bool:
        return key in self._files or key in self._whole

    def keys(self) -> Iterator[Hashable]:
        yield from list(self._files)
        yield from list(self._whole)

    def _entry(self, key: Hashable, rows: int | None = None) -> SpooledArray:
        f = self._files[key]
        f.fh.flush()
        return SpooledArray(f.path, dtype=f.dtype, trail=f.trail, rows=f.rows if rows is None else min(rows, f.rows),
                            offset=f.offset)

    def read(self, key: Hashable) -> np.ndarray:
        if key in self._whole:
            return self._whole[key]
        return self._entry(key).load()

    def read_rows(self, key: Hashable, start: int, stop: int) -> np.ndarray:
        if key in self._whole:
            return self._whole[key][start:stop]
        return self._entry(key).load(start, stop)

    def rename(self, src: Hashable, dst: Hashable) -> None:
        if dst in self:
            raise ValueError(f"series {dst} exists already")
        self._files[dst] = self._files.pop(src)

    def finish(self, n: int) -> SpooledStore:
        """The Result's store: every series of the Result (``SeriesKey`` entries), those on ``t`` cut to ``n``
        rows; the runner's own (string-keyed) series are left out.  The files stay until :meth:`close`."""
        entries: dict[SeriesKey, SpooledArray | np.ndarray] = {}
        for key, f in self._files.items():
            f.fh.close()
            if isinstance(key, SeriesKey):
                entries[key] = SpooledArray(f.path, dtype=f.dtype, trail=f.trail, rows=min(n, f.rows), offset=f.offset)
        entries.update(self._whole)
        return SpooledStore(entries)

    def close(self) -> None:
        """Close and delete the spool folder (the store it gave reads from it: write the result first)."""
        for f in self._files.values():
            if not f.fh.closed:
                f.fh.close()
        shutil.rmtree(self.folder, ignore_errors=True)
        LOG.debug("removed the spool %s", self.folder)

    def __enter__(self) -> "NpySpool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class NpzStore(Mapping):
    """A Result's store read from its written ``timeseries.npz``: ``store[key]`` loads that member (the
    file stays open, so the store reads on after the run's folder is renamed by its publication)."""

    def __init__(self, keys, path: str | Path):
        self._z = np.load(path, allow_pickle=False)
        self._names = {k: series_name(k) for k in keys}

    def __getitem__(self, key: SeriesKey) -> np.ndarray:
        return self._z[self._names[key]]

    def __iter__(self) -> Iterator[SeriesKey]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __contains__(self, key) -> bool:
        return key in self._names

    def close(self) -> None:
        self._z.close()


def npz_store(store: Mapping[SeriesKey, np.ndarray], path: str | Path) -> NpzStore:
    """The store ``store`` as written to ``path`` (every one of its keys is a member there)."""
    return NpzStore(list(store), path)
