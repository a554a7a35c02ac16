"""rotorsweep results as xarray Datasets and DataTrees, and the rotorsweep command from
Python.

``rotorsweep.open_dataset(DIR)`` (or ``xr.open_dataset(DIR, engine="rotorsweep")``) reads
any results directory the command writes (sweeps, merged shards, multistability and
continuation sweeps, run-ups, ``paper`` studies, ``simulate`` runs), its arrays lazily;
``rotorsweep.open_datatree(DIR)`` gives its tables of other shapes as child nodes.
``rotorsweep.sweep(spec)``, ``simulate``, ``verify`` and ``plot`` run the command the
package installed (``pip install`` builds it) and read what it wrote.
"""

from ._commands import find_binary, plot, run_command, simulate, verify
from ._open import RotorsweepError, open, open_dataset, open_datatree
from ._sweep import sweep, to_json, to_toml

try:
    from importlib.metadata import version as _version

    __version__ = _version("rotorsweep")
except Exception:  # a checkout on sys.path, not installed
    __version__ = "0.2.0"

__all__ = [
    "open_dataset", "open_datatree", "open", "sweep", "simulate", "verify", "plot",
    "run_command", "RotorsweepError", "find_binary", "to_toml", "to_json", "__version__",
]
