"""Running a sweep from Python: the spec (a TOML path, or a dict in the TOML spec's shape) is
handed to the ``rotorsweep sweep`` command, so validation and its messages are the
command's own; the finished directory is opened as a Dataset."""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

from ._commands import _executable, run_command
from ._open import RotorsweepError, open_dataset

__all__ = ["sweep", "to_toml"]


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if hasattr(v, "tolist"):  # numpy arrays and scalars
        return _value(v.tolist())
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise RotorsweepError(f"spec value {v!r}: not a TOML value (number, string, bool, list, table)")


def _key(k) -> str:
    k = str(k)
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def to_toml(spec: dict) -> str:
    """A spec dict as TOML: top-level values first, then one [table] per nested dict (its
    own nested dicts inline, e.g. an axis range ``{start, stop, num}``)."""
    lines = []
    tables = []
    for k, v in spec.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    for name, table in tables:
        lines.append(f"\n[{_key(name)}]")
        lines.extend(f"{_key(k)} = {_value(v)}" for k, v in table.items())
    return "\n".join(lines) + "\n"


def sweep(
    spec,
    out=None,
    backend: str = "auto",
    precision: str = "f32",
    *,
    force: bool = False,
    progress=True,
    binary: str | None = None,
    extra_args=(),
):
    """Runs a sweep and returns its results as an :class:`xarray.Dataset`.

    ``spec`` is a path to a spec TOML file or a dict in its shape (``{"preset": …,
    "axes": {"speed": {"start": 200.0, "stop": 3000.0, "num": 64}, …}, …}``). ``out`` is
    the results directory (default: a new temporary one). ``backend`` is ``auto``, ``gpu``
    or ``cpu``; ``precision`` ``f32`` or ``f64``. A spec the command refuses raises
    :class:`RotorsweepError` with the command's message (it names the key or value).
    Progress is shown as it runs, in a notebook too: a tqdm bar of the share of the
    instance-steps done where tqdm is installed, else the command's own lines (the grid, that
    share about once a second, the summary); ``progress="lines"`` or ``"bar"`` chooses,
    ``False`` shows nothing.
    """
    exe = _executable(binary)
    if not isinstance(spec, (dict, str, os.PathLike)):
        raise RotorsweepError(f"spec: a path to a spec TOML file or a dict, not {type(spec).__name__}")
    if not isinstance(spec, dict) and not Path(spec).is_file():
        raise RotorsweepError(f"spec {spec}: no such file")
    # A temporary folder only where one is needed: the spec written from a dict (removed
    # after the run), the results when no `out` is given (kept: they are the answer).
    workdir = Path(tempfile.mkdtemp(prefix="rotorsweep-")) if isinstance(spec, dict) or out is None else None
    spec_path = Path(spec) if not isinstance(spec, dict) else workdir / "spec.toml"
    try:
        if isinstance(spec, dict):
            spec_path.write_text(to_toml(spec))
        results = _run(exe, spec_path, Path(out) if out is not None else workdir / "results",
                       backend, precision, force, progress, extra_args)
    except BaseException:
        if workdir is not None:
            shutil.rmtree(workdir, ignore_errors=True)
        raise
    if workdir is not None and out is not None:
        shutil.rmtree(workdir, ignore_errors=True)
    elif workdir is not None:
        (workdir / "spec.toml").unlink(missing_ok=True)
    return results


def _run(exe, spec_path, out, backend, precision, force, progress, extra_args):
    args = ["sweep", str(spec_path), "--out", str(out), "--backend", backend, "--precision", precision]
    if force:
        args.append("--force")
    args.extend(extra_args)
    run_command(args, progress=progress, binary=exe)
    return open_dataset(out)
