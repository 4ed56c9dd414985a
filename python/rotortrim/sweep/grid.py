"""The grid of a sweep: the model it sweeps (name, constraint set, fixed parameters), the swept
values (checked against the model's parameter table), the command line's ``--grid`` and
``--set``, and the chains of cases that continuation runs one after another."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable

import numpy as np

from .. import models
from ..errors import InputError, ParameterError
from ..model import Model


def model_info(name: str) -> models.ModelInfo:
    """The catalogue entry of the built-in model ``name``."""
    for info in models.catalogue():
        if info.name == name:
            return info
    raise ParameterError(f"unknown model {name!r}; built-in models are: "
                         f"{', '.join(models.names())}")


def model_spec(model) -> tuple[str, str, dict[str, float]]:
    """(name, constraint set, the explicitly fixed parameters) of a model or model name.

    A :class:`Model` carries every parameter after defaults and derived values. Those that differ
    from the defaults are kept fixed; a derived parameter (e.g. the flap model's inflow ``lam``)
    is kept only if it differs from the value the model derives from the others, so that it is
    derived afresh at each grid point otherwise.
    """
    if isinstance(model, str):
        info = model_info(model)
        return info.name, "", {}
    if not isinstance(model, Model):
        raise TypeError(f"expected a rotortrim Model or a model name, found {type(model).__name__}")
    if model.name not in models.names():
        raise InputError(f"model {model.name!r} is not built in; sweeps need a built-in model "
                         "(cases travel to worker processes by name and parameters)")
    info = model_info(model.name)
    values = model.parameters
    fixed = {}
    for p in info.parameters:
        if p.default is not None and p.name in values and values[p.name] != p.default:
            fixed[p.name] = float(values[p.name])
    derived = [p.name for p in info.parameters if p.default is None and p.name in values]
    for name in derived:  # in table order: a later one may be derived from an earlier one
        base = models.get(model.name, constraints=model.variant or None, **fixed).parameters
        if not math.isclose(values[name], base[name], rel_tol=1e-14, abs_tol=1e-300):
            fixed[name] = float(values[name])
    order = [p.name for p in info.parameters]
    return model.name, model.variant, {k: fixed[k] for k in order if k in fixed}


def normalize_grid(grid, valid: list[str]) -> dict[str, list[float]]:
    """The grid as name → list of floats; unknown names, non-numbers, empty or repeated values
    refused."""
    if not isinstance(grid, dict) or not grid:
        raise InputError("grid must be a non-empty dict: parameter name → sequence of values")
    out = {}
    for name, values in grid.items():
        if name not in valid:
            raise ParameterError(f"unknown parameter {name!r} in the grid; valid parameters: "
                                 f"{', '.join(valid)}")
        if isinstance(values, (str, bytes)):
            raise InputError(f"grid values of {name!r} must be numbers, found {values!r}")
        try:
            vals = [float(v) for v in np.atleast_1d(np.asarray(values, dtype=float))]
        except (TypeError, ValueError):
            raise InputError(f"grid values of {name!r} must be numbers") from None
        if not vals:
            raise InputError(f"grid values of {name!r} are empty")
        if len(set(vals)) != len(vals):
            raise InputError(f"grid values of {name!r} repeat a value")
        out[name] = vals
    return out


def check_ranges(grid: dict[str, list[float]], info: models.ModelInfo) -> None:
    """Refuse a grid value outside its parameter's range in the model's table, before any case
    runs (as ``--set`` and :func:`rotortrim.models.get` do)."""
    table = {p.name: p for p in info.parameters}
    for name, values in grid.items():
        p = table[name]
        bad = [v for v in values if not p.minimum <= v <= p.maximum]
        if bad:
            shown = ", ".join(f"{v:g}" for v in bad[:5]) + (", …" if len(bad) > 5 else "")
            raise InputError(f"grid values of {name!r} outside its range [{p.minimum:g}, "
                             f"{p.maximum:g}] ({p.doc}): {shown}")


def chains(shape: list[int], axis: int, warm: bool, workers: int) -> list[list[tuple]]:
    """Index tuples of the cases grouped into chains (grid lines along ``axis``), each line cut
    into contiguous segments when there are fewer lines than ``workers``."""
    if not warm:
        return [[idx] for idx in itertools.product(*[range(n) for n in shape])]
    others = [range(n) if k != axis else [None] for k, n in enumerate(shape)]
    lines = []
    for base in itertools.product(*others):
        lines.append([tuple(i if k == axis else base[k] for k in range(len(shape)))
                      for i in range(shape[axis])])
    pieces = max(1, min(shape[axis], math.ceil(workers / len(lines))))
    out = []
    for line in lines:
        for part in np.array_split(np.arange(len(line)), pieces):
            if len(part):
                out.append([line[i] for i in part])
    return out


def parse_grid(items: Iterable[str]) -> dict[str, list[float]]:
    """``name=start:stop:count`` (evenly spaced, both ends included), ``name=v1,v2,…`` or
    ``name=value``, one per item."""
    grid: dict[str, list[float]] = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"--grid expects name=start:stop:count or name=v1,v2,...; "
                             f"got {item!r}")
        name, spec = (s.strip() for s in item.split("=", 1))
        if name in grid:
            raise InputError(f"--grid {name} given twice")
        bad = InputError(f"--grid {name}: {spec!r} is not start:stop:count or a list of numbers")
        parts = spec.split(":") if ":" in spec else None
        if parts is not None and len(parts) != 3:
            raise bad
        if parts is not None and (not parts[2].strip().isdigit() or int(parts[2]) < 1):
            raise InputError(f"--grid {name}: the count {parts[2]!r} must be a positive integer")
        try:
            vals = [float(v) for v in (parts[:2] if parts else spec.split(","))]
        except ValueError:
            raise bad from None
        if not all(math.isfinite(v) for v in vals):
            raise bad
        grid[name] = ([float(v) for v in np.linspace(vals[0], vals[1], int(parts[2]))]
                      if parts else vals)
    if not grid:
        raise InputError("give at least one --grid name=start:stop:count")
    return grid


def parse_set(items: Iterable[str]) -> dict[str, float]:
    """``--set name=value`` items as a dict of floats."""
    params: dict[str, float] = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"--set expects name=value, got {item!r}")
        name, value = item.split("=", 1)
        try:
            params[name.strip()] = float(value)
        except ValueError:
            raise InputError(f"--set {name.strip()}: {value!r} is not a number") from None
    return params


__all__ = ["chains", "check_ranges", "model_info", "model_spec", "normalize_grid", "parse_grid", "parse_set"]
