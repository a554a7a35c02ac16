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

__all__ = ["sweep", "to_toml", "to_json"]


def _plain(v, where: str):
    """`v` with numpy's scalars and arrays as Python's numbers and lists, tuples as lists.
    Anything else that a spec cannot hold is refused, naming its key."""
    if isinstance(v, dict):
        return {str(k): _plain(x, f"{where}.{k}" if where else str(k)) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x, where) for x in v]
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):
        return _plain(v.tolist(), where)
    if isinstance(v, bool):
        return v
    if isinstance(v, float) and not math.isfinite(v):
        raise RotorsweepError(f"spec key {where}: {v!r} is not a finite number")
    if isinstance(v, (int, float, str)):
        # numpy's float64 is a float: as Python's own.
        return float(v) if isinstance(v, float) else int(v) if isinstance(v, int) else str(v)
    raise RotorsweepError(f"spec key {where}: {v!r} is not a spec value (number, string, bool, list, table)")


def to_json(spec: dict) -> str:
    """A spec dict as the JSON the command reads (`rotorsweep sweep SPEC.json`): its keys in
    their order (the axes' order is the grid's), any Unicode, numbers exactly."""
    if not isinstance(spec, dict):
        raise RotorsweepError(f"spec: a dict, not {type(spec).__name__}")
    return json.dumps(_plain(spec, ""), ensure_ascii=False, allow_nan=False)


def to_toml(spec: dict) -> str:
    """A spec dict as TOML, its keys in their order: top-level values first, then one
    [table] per nested dict, its own nested dicts inline (an axis range). Every key and
    scalar is written by tomli_w, so any Unicode and numpy's numbers come out valid."""
    import tomli_w

    def key(k: str) -> str:
        return tomli_w.dumps({k: 0}).rsplit(" = ", 1)[0]

    def value(v) -> str:
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{key(k)} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return tomli_w.dumps({"v": v})[len("v = "):].rstrip("\n")

    if not isinstance(spec, dict):
        raise RotorsweepError(f"spec: a dict, not {type(spec).__name__}")
    plain = _plain(spec, "")
    lines = [f"{key(k)} = {value(v)}" for k, v in plain.items() if not isinstance(v, dict)]
    for name, table in ((k, v) for k, v in plain.items() if isinstance(v, dict)):
        lines.append(f"\n[{key(name)}]")
        lines.extend(f"{key(k)} = {value(v)}" for k, v in table.items())
    return "\n".join(lines) + "\n"


def sweep(
    spec,
    out=None,
    backend: str = "auto",
    precision: str = "f32",
    *,
    force: bool = False,
    resume: bool = False,
    progress=True,
    binary: str | None = None,
    extra_args=(),
):
    """Runs a sweep and returns its results as an :class:`xarray.Dataset`.

    ``spec`` is a path to a spec TOML file or a dict in its shape (``{"preset": …,
    "axes": {"speed": {"start": 200.0, "stop": 3000.0, "num": 64}, …}, …}``); a dict's
    ``model`` (a model file, docs/model-file.md) is a path from the working directory, or
    the model's tables as a dict. ``out`` is
    the results directory (default: a new temporary one). ``backend`` is ``auto``, ``gpu``
    or ``cpu``; ``precision`` ``f32`` or ``f64``. A spec the command refuses raises
    :class:`RotorsweepError` with the command's message (it names the key or value).
    Progress is shown as it runs, in a notebook too: a tqdm bar of the share of the
    instance-steps done where tqdm is installed, else the command's own lines (the grid, that
    share about once a second, the summary); ``progress="lines"`` or ``"bar"`` chooses,
    ``False`` shows nothing. ``resume=True`` continues an interrupted run in ``out`` from
    what it kept (an interrupt, a notebook's included, stops the command and keeps its
    finished instances); ``force=True`` starts over.
    """
    exe = _executable(binary)
    if not isinstance(spec, (dict, str, os.PathLike)):
        raise RotorsweepError(f"spec: a path to a spec TOML file or a dict, not {type(spec).__name__}")
    if not isinstance(spec, dict) and not Path(spec).is_file():
        raise RotorsweepError(f"spec {spec}: no such file")
    if isinstance(spec, dict) and isinstance(spec.get("model"), (str, os.PathLike)):
        # A model file named in a dict is where the caller is, not where the spec is written.
        spec = {**spec, "model": str(Path(spec["model"]).resolve())}
    # A temporary folder only where one is needed: the spec written from a dict (removed
    # after the run), the results when no `out` is given (kept: they are the answer).
    workdir = Path(tempfile.mkdtemp(prefix="rotorsweep-")) if isinstance(spec, dict) or out is None else None
    spec_path = Path(spec) if not isinstance(spec, dict) else workdir / "spec.json"
    try:
        if isinstance(spec, dict):
            spec_path.write_text(to_json(spec), encoding="utf-8")
        try:
            results = _run(exe, spec_path, Path(out) if out is not None else workdir / "results",
                           backend, precision, force, resume, progress, extra_args)
        except RotorsweepError as e:
            if not isinstance(spec, dict):
                raise
            # The spec written from the dict is deleted below: the message names the dict.
            raise RotorsweepError(str(e).replace(str(spec_path), "the spec (from a dict)")) from None
    except BaseException:
        if workdir is not None:
            shutil.rmtree(workdir, ignore_errors=True)
        raise
    if workdir is not None and out is not None:
        shutil.rmtree(workdir, ignore_errors=True)
    elif workdir is not None:
        (workdir / "spec.json").unlink(missing_ok=True)
    return results


def _run(exe, spec_path, out, backend, precision, force, resume, progress, extra_args):
    args = ["sweep", str(spec_path), "--out", str(out), "--backend", backend, "--precision", precision]
    if force:
        args.append("--force")
    if resume:
        args.append("--resume")
    args.extend(extra_args)
    run_command(args, progress=progress, binary=exe)
    return open_dataset(out)
