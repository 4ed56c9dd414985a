"""Parameter sweeps and stability maps: many trims or Floquet analyses over a grid of parameters,
in parallel on one machine or on a Dask cluster, each result written to disk as it finishes.

>>> import rotortrim
>>> res = rotortrim.sweep("flap", {"mu": [0.0, 0.1, 0.2]}, task="trim", workers=1)
>>> [round(r["mu"], 1) for r in res.rows], all(r["converged"] for r in res.rows)
([0.0, 0.1, 0.2], True)

The package follows the data path:

========================  ===================================================================
module                    holds
========================  ===================================================================
``grid``                  the swept model and its fixed parameters, the grid, ``--grid`` and
                          ``--set``, the chains of continuation
``tasks``                 one case: the model rebuilt, trim / floquet / stabilize, its row;
                          ``ModelSource``, what the driver needs of a model's sweep
``simulators``            the same for a ``factory(**params) -> Simulator``: the simulator
                          built per case, its black-box trim or stabilization, its row;
                          ``SimulatorSource``
``backends``              where cases run: this process, a process pool, a Dask cluster
``store``                 the sweep file: its lock, its settings, appended rows, resume,
                          Parquet, reading back
``table``                 :class:`SweepResult` and the text form of its values
``bands``                 the band maths (where a column exceeds a level), also for plots
``progress``              the progress bar
``run``                   :func:`sweep`, the driver (one loop for either source)
``commands``              ``rotortrim sweep`` and ``rotortrim plot-sweep``
========================  ===================================================================

Design
------
* **Sources.** What is swept is a *source*: a built-in model by name (``tasks.ModelSource``;
  cases travel as the model's name and parameters) or a factory of Simulators
  (``simulators.SimulatorSource``; cases travel with the factory). Each gives the driver the
  checked grid, the fixed parameters, the columns, the settings for the file, its case
  function and the case's arguments; the driver, the backends and the file are shared.
* **Cases and chains.** The grid is the product of the swept values (first parameter slowest).
  With ``warm_start`` the cases are strung into *chains*, the lines of the grid along one
  parameter (``continuation``, default the first): each case of a chain starts from its
  converged predecessor's controls and periodic orbit (a Simulator's: its controls alone, as
  ``controls0``). Chains run in parallel, the cases of a chain one after another; when there
  are fewer lines than workers, lines are cut into contiguous segments so that every worker
  has one (each segment's first case starts cold).
* **Scheduling.** The driver in the calling process submits the first case of every chain and,
  as each case comes back, writes its row and submits the chain's next case with the warm
  state. The same loop serves the local process pool (``concurrent.futures``, ``spawn``
  context) and a ``dask.distributed`` client.
* **Losing nothing, mixing nothing.** Only the calling process writes the file, under an
  exclusive lock for the whole run (a second writer gets :class:`SweepFileLocked`): one line per
  finished case, flushed and ``fsync``'d, so a kill loses at most the cases in flight. The
  settings that change results are recorded in the file; ``resume=True`` refuses other settings,
  cuts a truncated last line, keys the finished rows by their swept parameter values and skips
  them; ``retry_failed=True`` runs the failed ones again.
* **Failures are rows.** Any exception in a case (a bad parameter value, a diverging simulation,
  a trim that does not converge, a worker process that dies) becomes a row with ``converged``
  False and the one-line ``error``; the sweep goes on.
"""

from __future__ import annotations

from ..bands import band_scan
from .grid import parse_grid
from .run import sweep
from .store import SweepFileLocked, read_sweep
from .table import SweepResult

#: Deprecated private name of :func:`rotortrim.sweep.bands.band_scan` (plotting used it).

__all__ = ["SweepFileLocked", "SweepResult", "band_scan", "cmd_plot_sweep", "cmd_sweep", "parse_grid",
           "print_summary", "read_sweep", "sweep"]


def __getattr__(name: str):
    """The command-line entry points (``cmd_sweep``, ``cmd_plot_sweep``, ``print_summary``) load
    with :mod:`rotortrim.sweep.commands`, which imports the plotting layer: not at ``import
    rotortrim``."""
    if name in ("cmd_sweep", "cmd_plot_sweep", "print_summary"):
        from . import commands

        return getattr(commands, name)
    raise AttributeError(f"module 'rotortrim.sweep' has no attribute {name!r}")
