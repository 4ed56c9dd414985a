"""The result of a sweep: :class:`SweepResult`, one row per case, and how its values are written
as text and read back (floats by ``repr``, so they round-trip exactly)."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field

import numpy as np

from ..bands import band_scan
from ..errors import InputError, ParameterError

#: Columns that hold text, not numbers, in a sweep file.
TEXT_COLUMNS = {"error", "start"}


def format_value(v) -> str:
    """A table value as the text of a CSV field ("" for None, floats by ``repr``)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v).replace("\r", " ").replace("\n", " ")


def parse_value(name: str, s: str):
    """The inverse of :func:`format_value` for column ``name``."""
    if s == "":
        return None
    if name in TEXT_COLUMNS:
        return s
    if s in ("True", "False"):
        return s == "True"
    try:
        return int(s)
    except ValueError:
        pass
    try:
        return float(s)
    except ValueError:
        return s


@dataclass
class SweepResult:
    """The table of a sweep: one row (a dict) per case, in grid order.

    Attributes
    ----------
    rows : list of dict
        Column name → value; a missing value (a failed case, a mode group absent) is None.
    columns : list of str
        The column order of the file: the parameters first, then ``converged`` and the outputs.
    parameters : list of str
        The parameter columns (swept, then fixed).
    swept : list of str
        The swept parameters, in grid order.
    summary : dict
        Counts and timings of the run: ``cases``, ``computed``, ``skipped`` (already in the file on
        resume), ``failed``, ``periods`` (simulated periods of the computed cases), ``warm_cases``,
        ``cold_periods_of_warm_cases`` and ``periods_saved`` (with ``compare_cold``),
        ``seconds``, ``backend``, ``workers``.
    out : str or None
        The file the rows were written to.
    """

    rows: list[dict]
    columns: list[str]
    parameters: list[str] = field(default_factory=list)
    swept: list[str] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    out: str | None = None

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, i):
        return self.rows[i]

    def column(self, name: str) -> np.ndarray:
        """One column as an array (numbers as float with None → NaN; text as objects)."""
        if name not in self.columns:
            raise ParameterError(f"no column {name!r}; columns are: {', '.join(self.columns)}")
        vals = [r.get(name) for r in self.rows]
        if name in TEXT_COLUMNS:
            return np.array(vals, dtype=object)
        return np.array([np.nan if v is None else float(v) for v in vals])

    def failed(self) -> list[dict]:
        """The rows whose case raised an error."""
        return [r for r in self.rows if r.get("error")]

    def bands(self, y: str = "max_multiplier", level: float = 1.0, param: str | None = None):
        """Intervals of a one-parameter sweep where ``y`` > ``level`` (unstable where |Λ| > 1).

        Returns a list of (low, high) with each edge found by linear interpolation between the
        neighbouring grid points (None where the band reaches the end of the grid).
        """
        param = param or (self.swept[0] if len(self.swept) == 1 else None)
        if param is None:
            raise InputError("bands() needs a one-parameter sweep, or name the parameter")
        x = self.column(param)
        v = self.column(y)
        order = np.argsort(x, kind="stable")
        return band_scan(x[order], v[order], level)

    def to_csv(self, path) -> None:
        """Write the table to ``path`` (CSV, the same format as a sweep's ``out`` file)."""
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(self.columns)
            for r in self.rows:
                w.writerow([format_value(r.get(c)) for c in self.columns])

    def to_dicts(self) -> list[dict]:
        return [dict(r) for r in self.rows]

    def plot(self, path=None, *, y: str = "max_multiplier", **kw):
        """A line plot (one swept parameter) or a heat map (two), with |Λ| = 1 marked."""
        # Imported on call, as the plot methods of results.py do: plotting is the layer above
        # the sweep package (it draws a SweepResult and uses sweep.bands), so this convenience
        # method reaches up to it only when called.
        from ..plotting import plot_sweep

        return plot_sweep(self, path, y=y, **kw)
