"""xarray's entry point: ``xr.open_dataset(DIR, engine="rotorsweep")`` and
``xr.open_datatree(DIR, engine="rotorsweep")`` (registered under ``xarray.backends`` in
pyproject.toml)."""

from __future__ import annotations

import os
from pathlib import Path

from xarray.backends import BackendEntrypoint

from ._open import open_dataset, open_datatree


class RotorsweepBackendEntrypoint(BackendEntrypoint):
    """A rotorsweep results directory (``sweep``, ``paper``, merged shards) or ``simulate``
    directory, as :func:`rotorsweep.open_dataset` opens it."""

    description = "rotorsweep results directories (manifest.json, instances.csv, NPY arrays)"
    open_dataset_parameters = ("filename_or_obj", "drop_variables")

    def open_dataset(self, filename_or_obj, *, drop_variables=None):
        ds = open_dataset(_path(filename_or_obj))
        return ds.drop_vars(drop_variables or [], errors="ignore")

    def open_datatree(self, filename_or_obj, **_):
        return open_datatree(_path(filename_or_obj))

    def guess_can_open(self, filename_or_obj) -> bool:
        try:
            p = Path(_path(filename_or_obj))
        except TypeError:
            return False
        return p.is_dir() and ((p / "manifest.json").is_file() or (p / "summary.json").is_file())


def _path(filename_or_obj) -> str:
    if isinstance(filename_or_obj, (str, os.PathLike)):
        return os.fspath(filename_or_obj)
    raise TypeError(f"rotorsweep opens a results directory's path, not {type(filename_or_obj).__name__}")
