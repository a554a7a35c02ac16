"""Lazy NPY arrays: a results directory's arrays are memory-mapped, and read, only when a
value is asked for.

Opening a directory reads each NPY file's header (its shape and dtype, checked against the
manifest) and nothing else. The first read of any value of an array checks the whole file
against the checksum the manifest records, once (a streamed SHA-256 that does not hold the
file in memory: about 1.3 s a GB, README "Python"), then memory-maps it, so that reading one
cell of a 10^6-instance Poincaré array touches a few pages of it.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
from xarray.backends import BackendArray
from xarray.core import indexing


class NpyFile:
    """One NPY file the manifest records: its header read on open, its checksum checked and
    its content memory-mapped on first read."""

    def __init__(self, path: Path, sha256: str | None, checked, error):
        self.path = path
        self._sha256 = sha256
        self._checked = checked
        self._error = error
        self._array = None
        self._lock = threading.Lock()
        try:
            with path.open("rb") as f:
                version = np.lib.format.read_magic(f)
                read = (
                    np.lib.format.read_array_header_1_0
                    if version == (1, 0)
                    else np.lib.format.read_array_header_2_0
                )
                shape, fortran, dtype = read(f)
                offset = f.tell()
        except FileNotFoundError:
            raise error(f"{path} is missing (the manifest describes it)") from None
        except (ValueError, OSError, EOFError) as e:
            raise error(f"{path}: not a readable NPY array ({e})") from None
        if fortran:
            raise error(f"{path}: a Fortran-ordered array (rotorsweep writes C order)")
        self.shape = tuple(shape)
        self.dtype = dtype
        # A truncated (or overlong) file is refused on open, though its checksum is checked
        # only when it is first read.
        size = path.stat().st_size
        expected = offset + int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
        if size != expected:
            raise error(
                f"{path}: {size} bytes, not the {expected} its header's shape "
                f"{list(shape)} of {dtype} needs (truncated or damaged)"
            )

    def array(self) -> np.ndarray:
        """The whole array, memory-mapped read-only, after its checksum was checked."""
        with self._lock:
            if self._array is None:
                self._checked(self.path, self._sha256)
                self._array = np.load(self.path, mmap_mode="r", allow_pickle=False)
            return self._array

    @property
    def loaded(self) -> bool:
        """Whether a value was read (so the checksum was checked and the file mapped)."""
        return self._array is not None


class NpyColumn(BackendArray):
    """Column `column` of the last axis of an (instances, n, columns) NPY file — or the
    whole (instances, n) file when `column` is None — as an array over the grid's dimensions
    `grid` and the file's own axis n, read lazily."""

    def __init__(self, file: NpyFile, grid: list[int], column: int | None):
        self.file = file
        self.column = column
        self.shape = tuple(grid) + (file.shape[1],)
        self.dtype = file.dtype

    def __getitem__(self, key):
        return indexing.explicit_indexing_adapter(
            key, self.shape, indexing.IndexingSupport.BASIC, self._raw
        )

    def _raw(self, key: tuple):
        array = self.file.array()
        if self.column is None:
            view = array.reshape(self.shape)
        else:
            view = array.reshape(self.shape + (array.shape[2],))[..., self.column]
        # A copy of only the selected values (a memory map must not leak out of the file).
        return np.array(view[key])


def lazy(file: NpyFile, grid: list[int], column: int | None = None):
    """`file`'s column as xarray's lazily indexed array (what a Variable holds)."""
    return indexing.LazilyIndexedArray(NpyColumn(file, grid, column))


class WindowClock(BackendArray):
    """Each instance's clock over its own sampled window, computed when read: at sample k
    (from 0) of an instance whose window began at revolution `start` (its `settled_rev`),
    ``(start + (k + 1) * step) * scale`` — revolutions from the run's start with `step` 1
    and `scale` 1, or seconds with `step` 1/samples_per_rev and `scale` 2π/ω. `start` and
    `scale` are arrays over the grid's dimensions; the result adds the window's axis of
    `n` samples."""

    def __init__(self, start: np.ndarray, scale: np.ndarray, n: int, step: float):
        self.start = np.asarray(start, dtype=float)
        self.scale = np.broadcast_to(np.asarray(scale, dtype=float), self.start.shape)
        self.step = step
        self.shape = self.start.shape + (n,)
        self.dtype = np.dtype(float)

    def __getitem__(self, key):
        return indexing.explicit_indexing_adapter(
            key, self.shape, indexing.IndexingSupport.BASIC, self._raw
        )

    def _raw(self, key: tuple):
        grid, along = key[:-1], key[-1]
        start, scale = self.start[grid], self.scale[grid]
        k = np.arange(self.shape[-1])[along]
        values = (np.asarray(start)[..., None] + (np.atleast_1d(k) + 1) * self.step) * np.asarray(scale)[..., None]
        return values[..., 0] if np.ndim(k) == 0 else values


def window_clock(start, scale, n: int, step: float):
    """:class:`WindowClock` as xarray's lazily indexed array."""
    return indexing.LazilyIndexedArray(WindowClock(start, scale, n, step))
