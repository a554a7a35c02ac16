"""The ``rotorsweep`` command from Python: finding it, running it with its progress shown (a
tqdm bar where tqdm is installed, the command's plain lines otherwise), and the commands
besides ``sweep``: ``simulate``, ``verify``, ``plot``. Everything goes through the command,
so its validation and its messages are its own."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import sysconfig
import threading
from pathlib import Path

from ._open import RotorsweepError, open_dataset

__all__ = ["find_binary", "run_command", "simulate", "verify", "plot"]

_EXE = "rotorsweep.exe" if os.name == "nt" else "rotorsweep"


def find_binary() -> str:
    """The ``rotorsweep`` command: ``$ROTORSWEEP_BIN``; else the one this package's wheel
    installed beside the interpreter (the environment's ``bin/``, the user scheme's, or a
    ``pip install --target`` directory's ``bin/``); else on ``PATH``; else the release
    build of a checkout this package sits in (``target/release/rotorsweep``)."""
    env = os.environ.get("ROTORSWEEP_BIN")
    if env:
        return env
    here = Path(__file__).resolve().parent
    candidates = [Path(sysconfig.get_path("scripts")) / _EXE]
    user = sysconfig.get_preferred_scheme("user") if hasattr(sysconfig, "get_preferred_scheme") else None
    if user:
        candidates.append(Path(sysconfig.get_path("scripts", scheme=user)) / _EXE)
    candidates += [Path(sys.executable).parent / _EXE, here.parent / "bin" / _EXE]
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return str(c)
    found = shutil.which("rotorsweep")
    if found:
        return found
    checkout = here.parents[1] / "target" / "release" / _EXE
    if checkout.is_file():
        return str(checkout)
    raise RotorsweepError(
        "no rotorsweep command: install the package with pip (it builds the command into "
        "the environment), or set ROTORSWEEP_BIN"
    )


def _executable(binary) -> str:
    if binary is None:
        return find_binary()
    if isinstance(binary, (str, os.PathLike)) and Path(binary).is_file() and os.access(binary, os.X_OK):
        return str(binary)
    raise RotorsweepError(f"binary={binary!r}: not an executable rotorsweep program")


_PERCENT = re.compile(r"^rotorsweep: +(\d+)% of the instance-steps")


class _Progress:
    """The command's progress lines as a tqdm bar (percent of the instance-steps) where
    tqdm is installed; printed as they come otherwise."""

    def __init__(self, show):
        if show not in (True, False, "bar", "lines"):
            raise RotorsweepError(f"progress={show!r}: one of True, False, 'bar', 'lines'")
        self.show = bool(show)
        self.bar = None
        if show in (True, "bar"):
            try:
                from tqdm.auto import tqdm
            except ImportError:
                tqdm = None
            if tqdm is None and show == "bar":
                raise RotorsweepError("progress='bar' needs tqdm (pip install tqdm)")
            if tqdm is not None:
                self.bar = tqdm(total=100, unit="%", desc="rotorsweep", leave=True)

    def line(self, line: str, sink) -> None:
        if not self.show or line.startswith("error"):
            return
        m = _PERCENT.match(line)
        if self.bar is not None and m:
            self.bar.update(int(m.group(1)) - self.bar.n)
        elif self.bar is not None:
            self.bar.write(line.rstrip(), file=sink)
        else:
            print(line.rstrip(), file=sink, flush=True)

    def close(self, ok: bool) -> None:
        if self.bar is not None:
            if ok:
                self.bar.update(100 - self.bar.n)
            self.bar.close()


def run_command(args: list[str], *, progress=True, binary=None) -> str:
    """Runs ``rotorsweep ARGS``; returns its standard output. A refusal raises
    :class:`RotorsweepError` with the command's own message. ``progress``: ``True`` a tqdm
    bar where tqdm is installed, else the command's lines; ``"bar"``, ``"lines"``, or
    ``False`` (nothing shown)."""
    exe = _executable(binary)
    shown = _Progress(progress)
    # The command's progress as plain lines (about one a second) through the pipe.
    env = dict(os.environ, ROTORSWEEP_PROGRESS="lines") if progress else None
    try:
        proc = subprocess.Popen([exe, *map(str, args)], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, env=env)
    except OSError as e:
        shown.close(False)
        raise RotorsweepError(f"cannot run {exe}: {e.strerror or e}") from None
    out: list[str] = []
    err: list[str] = []

    def relay(stream, sink, keep):
        for line in stream:
            keep.append(line)
            shown.line(line, sink)

    readers = [
        threading.Thread(target=relay, args=(proc.stdout, sys.stdout, out), daemon=True),
        threading.Thread(target=relay, args=(proc.stderr, sys.stderr, err), daemon=True),
    ]
    for r in readers:
        r.start()
    try:
        proc.wait()
    except KeyboardInterrupt:
        # Interrupted (a notebook's "interrupt kernel" signals this process alone): the
        # command is told too, as a terminal's Ctrl-C would, and waited for — it keeps what
        # it finished and releases its directory — then the interrupt goes on.
        _interrupt(proc)
        for r in readers:
            r.join(timeout=10)
        shown.close(False)
        raise
    for r in readers:
        r.join()
    shown.close(proc.returncode == 0)
    if proc.returncode != 0:
        # The command's message: its stderr from the first `error` line on (the causes and
        # hints below it), else whatever it said that was not progress.
        lines = [l.strip() for l in err if l.strip()]
        first = next((k for k, l in enumerate(lines) if l.startswith("error")), None)
        said = lines[first:] if first is not None else [
            l for l in lines + [l.strip() for l in out if l.strip()] if not _PERCENT.match(l)
        ]
        message = "\n".join(said) or f"failed with exit status {proc.returncode}"
        raise RotorsweepError(message.removeprefix("error: "))
    return "".join(out)


def _interrupt(proc: subprocess.Popen) -> None:
    """Sends the command an interrupt and waits for it to stop; a second interrupt while
    waiting kills it."""
    if proc.poll() is not None:
        return
    try:
        proc.send_signal(signal.SIGINT if os.name != "nt" else signal.CTRL_BREAK_EVENT)
        proc.wait()
    except KeyboardInterrupt:
        proc.kill()
        proc.wait()
        raise


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def simulate(out, *, speed=None, rpm=None, ramp=None, progress=True, binary=None, **options):
    """Runs ``rotorsweep simulate`` (one run at one speed, or a ramp) into the directory
    ``out`` and opens it as a Dataset (series over ``t``, the Poincaré points over ``rev``,
    the spectrum over ``frequency``, a ramp's bins over ``speed_bin``).

    ``speed`` [rad/s] or ``rpm``, or ``ramp=(from, to, rate)`` [rad/s, rad/s, rad/s²];
    every other option of the command by its name: ``kt=2.5e7``, ``kr=1.25e8``,
    ``preset="fig6a"``, ``method="rk4"``, ``steps_per_rev=256``, ``set=["f=0.12"]`` (a list
    repeats the flag), ``t_end=0.5``."""
    args = ["simulate", "--out", str(out)]
    if speed is not None:
        args += ["--speed", repr(float(speed))]
    if rpm is not None:
        args += ["--rpm", repr(float(rpm))]
    if ramp is not None:
        start, stop, rate = ramp
        args += ["--ramp-from", repr(float(start)), "--ramp-to", repr(float(stop)), "--ramp-rate", repr(float(rate))]
    for name, value in options.items():
        for v in value if isinstance(value, (list, tuple)) else [value]:
            if isinstance(v, bool):
                if v:
                    args.append(_flag(name))
            else:
                args += [_flag(name), str(v)]
    run_command(args, progress=progress, binary=binary)
    return open_dataset(out)


def verify(dir, *, samples: int | None = None, seed: int | None = None, cls: str | None = None,
           instances=None, binary=None, check: bool = False):
    """Runs ``rotorsweep verify DIR`` and returns its per-instance ledger (``verify.json``'s
    checks) as a :class:`pandas.DataFrame`, one row per instance checked: the stored, the
    reference and the twin's p2p and λ, the regime compared in, ``agrees`` and the reason
    where it does not. The command's exit status for disagreement is not an error here (the
    ledger says it) unless ``check=True``; a directory it cannot read raises."""
    import pandas as pd

    args = ["verify", str(dir)]
    if samples is not None:
        args += ["--samples", str(int(samples))]
    if seed is not None:
        args += ["--seed", str(int(seed))]
    if cls is not None:
        args += ["--class", cls]
    if instances is not None:
        args += ["--instances", ",".join(str(int(g)) for g in instances)]
    ledger = Path(dir) / "verify.json"
    before = ledger.stat().st_mtime_ns if ledger.is_file() else None
    try:
        run_command(args, progress=False, binary=binary)
        failed = None
    except RotorsweepError as e:
        failed = e
    written = ledger.is_file() and ledger.stat().st_mtime_ns != before
    if failed is not None and (check or not written):
        raise failed
    report = json.loads(ledger.read_text())
    frame = pd.DataFrame(report["checks"])
    if "regime" in frame:
        frame["regime"] = [r if isinstance(r, str) else json.dumps(r) for r in frame["regime"]]
    frame = frame.set_index("index")
    frame.attrs = {k: v for k, v in report.items() if k != "checks"}
    return frame


def plot(dir, kind: str | None = None, *, binary=None, **options) -> list[Path]:
    """Runs ``rotorsweep plot DIR`` (every figure that fits, or ``kind=``: ``amplitude``,
    ``bode``, ``map``, …; other options by name: ``instance=3``, ``speeds=[900, 1500]``,
    ``full=True``) and returns the paths it wrote."""
    args = ["plot", str(dir)]
    if kind is not None:
        args += ["--kind", kind]
    for name, value in options.items():
        if isinstance(value, bool):
            if value:
                args.append(_flag(name))
        elif isinstance(value, (list, tuple)):
            args += [_flag(name), ",".join(str(v) for v in value)]
        else:
            args += [_flag(name), str(value)]
    text = run_command(args, progress=False, binary=binary)
    return [Path(l[len("wrote "):].strip()) for l in text.splitlines() if l.startswith("wrote ")]
