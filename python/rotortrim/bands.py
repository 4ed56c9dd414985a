"""Band maths of a one-parameter sweep: the intervals where a column lies above a level (for a
stability map, where a multiplier leaves the unit circle), each edge interpolated linearly."""

from __future__ import annotations

import numpy as np


def crossing(x0: float, v0: float, x1: float, v1: float, level: float) -> float:
    """Where the straight line through (x0, v0) and (x1, v1) reaches ``level`` (``x1`` when
    either value is not finite or the line is flat)."""
    if not (np.isfinite(v0) and np.isfinite(v1)) or v1 == v0:
        return float(x1)
    return float(x0 + (level - v0) * (x1 - x0) / (v1 - v0))


def band_scan(x, v, level: float) -> list[tuple[float | None, float | None]]:
    """The intervals of ``x`` (sorted ascending) where ``v`` > ``level``.

    Parameters
    ----------
    x, v : array (k,)
        The grid, ascending, and the values on it (NaN counts as not above).
    level : float
        The threshold (1 for multiplier moduli).

    Returns
    -------
    list of (low, high)
        Each edge by linear interpolation between the neighbouring grid points; None where the
        band reaches the start (low) or the end (high) of the grid.
    """
    out: list[tuple[float | None, float | None]] = []
    lo: float | None | str = "none"
    for i in range(len(x)):
        above = bool(np.isfinite(v[i]) and v[i] > level)
        if above and lo == "none":
            lo = None if i == 0 else crossing(x[i - 1], v[i - 1], x[i], v[i], level)
        elif not above and lo != "none":
            out.append((lo, crossing(x[i - 1], v[i - 1], x[i], v[i], level)))  # type: ignore[arg-type]
            lo = "none"
    if lo != "none":
        out.append((lo, None))  # type: ignore[arg-type]
    return out


__all__ = ["band_scan", "crossing"]
