"""rotorsweep results as xarray Datasets, and sweeps from Python.

``rotorsweep.open(DIR)`` reads any results directory the ``rotorsweep`` command writes
(sweeps, merged shards, multistability and continuation sweeps, run-ups, ``simulate`` runs);
``rotorsweep.sweep(spec)`` runs the command on a spec (a TOML path or a dict in its shape)
and opens what it wrote.
"""

from ._open import RotorsweepError, open
from ._sweep import find_binary, sweep, to_toml

__version__ = "0.2.0"
__all__ = ["open", "sweep", "RotorsweepError", "find_binary", "to_toml", "__version__"]
