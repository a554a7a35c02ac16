"""Lazy NPY arrays: a results directory's arrays are memory-mapped, and read, only when a
value is asked for.

Opening a directory reads each NPY file's header (its shape and dtype, checked against the
manifest) and nothing else. The first read of any value of an array checks the whole file
against the checksum the manifest records, once (a streamed SHA-256 that does not hold the
file in memory: about 1.3 s a GB, README "Python"), through a handle that every later read
goes through, reading only the rows asked for: one cell of a 10^6-instance Poincaré array
reads one instance's row of it.
"""

from __future__ import annotations

import hashlib
import os
import threading
from pathlib import Path

import numpy as np
from xarray.backends import BackendArray
from xarray.core import indexing


class NpyFile:
    """One NPY file the manifest records: its header read on open; on first read its
    checksum checked through an open handle, which every later read goes through.

    No memory map: a file truncated under a map kills the interpreter with SIGBUS when a
    lost page is touched, and one overwritten in place would return its new bytes as data.
    Through the handle a truncation is a short read, and a file changed since its checksum
    was checked (its size or modification time) is refused — both as the package's error.
    A file replaced by another (renamed over) is still read as it was checked."""

    def __init__(self, path: Path, sha256: str | None, error):
        self.path = path
        self._sha256 = sha256
        self._error = error
        self._file = None
        self._stamp = None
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
        self._offset = offset
        # A truncated (or overlong) file is refused on open, though its checksum is checked
        # only when it is first read.
        self._size = offset + int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
        size = path.stat().st_size
        if size != self._size:
            raise error(
                f"{path}: {size} bytes, not the {self._size} its header's shape "
                f"{list(shape)} of {dtype} needs (truncated or damaged)"
            )

    def _open(self):
        """The handle, opened and its content checked against the manifest's checksum on
        first use (a streamed SHA-256 through the same handle)."""
        if self._file is None:
            try:
                f = self.path.open("rb", buffering=0)
            except OSError as e:
                raise self._error(f"{self.path}: cannot be read ({e})") from None
            stat = os.fstat(f.fileno())
            if stat.st_size != self._size:
                f.close()
                raise self._error(f"{self.path}: {stat.st_size} bytes, not {self._size} (truncated or damaged)")
            if self._sha256 is not None:
                h = hashlib.sha256()
                for block in iter(lambda: f.read(1 << 20), b""):
                    h.update(block)
                if h.hexdigest() != self._sha256:
                    f.close()
                    raise self._error(
                        f"{self.path.name} differs from the checksum manifest.json recorded (edited or damaged)"
                    )
            self._stamp = (stat.st_size, stat.st_mtime_ns)
            self._file = f
        return self._file

    def rows(self, ids: np.ndarray) -> np.ndarray:
        """Rows `ids` (indices along the first axis) of the array, read through the handle."""
        row_shape = self.shape[1:]
        row_bytes = int(np.prod(row_shape, dtype=np.int64)) * self.dtype.itemsize
        out = np.empty((len(ids),) + row_shape, dtype=self.dtype)
        if len(ids) == 0:
            return out
        with self._lock:
            f = self._open()
            stat = os.fstat(f.fileno())
            if (stat.st_size, stat.st_mtime_ns) != self._stamp:
                raise self._error(
                    f"{self.path}: changed since its checksum was checked (it is being rewritten, "
                    "or was edited): open the directory again"
                )
            # Runs of consecutive rows, one read each.
            breaks = np.flatnonzero(np.diff(ids) != 1) + 1
            for run in np.split(np.arange(len(ids)), breaks):
                first, count = int(ids[run[0]]), len(run)
                f.seek(self._offset + first * row_bytes)
                want = count * row_bytes
                data = bytearray()
                while len(data) < want:
                    chunk = f.read(want - len(data))
                    if not chunk:
                        raise self._error(f"{self.path}: truncated after its checksum was checked")
                    data += chunk
                out[run[0]:run[0] + count] = np.frombuffer(bytes(data), dtype=self.dtype).reshape((count,) + row_shape)
        return out

    @property
    def loaded(self) -> bool:
        """Whether a value was read (so the checksum was checked and the handle opened)."""
        return self._file is not None


class NpyColumn(BackendArray):
    """Column `column` of the last axis of an (instances, n, columns) NPY file — or the
    whole (instances, n) file when `column` is None — as an array over the grid's dimensions
    `grid` and the file's own axis n, read lazily."""

    def __init__(self, file: NpyFile, grid: list[int], column: int | None):
        self.file = file
        self.column = column
        self.grid = tuple(grid)
        self.shape = self.grid + (file.shape[1],)
        self.dtype = file.dtype

    def __getitem__(self, key):
        return indexing.explicit_indexing_adapter(
            key, self.shape, indexing.IndexingSupport.BASIC, self._raw
        )

    def _raw(self, key: tuple):
        # The instances the key selects (in the order and shape it selects them), read.
        count = int(np.prod(self.grid, dtype=np.int64))
        ids = np.arange(count, dtype=np.int64).reshape(self.grid)[key[:-1]]
        rows = self.file.rows(np.atleast_1d(ids).ravel())
        if self.column is not None:
            rows = rows[..., self.column]
        rows = rows[:, key[-1]]
        return rows.reshape(np.shape(ids) + rows.shape[1:])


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
