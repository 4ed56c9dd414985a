"""Deprecated: the period map, the Jacobian and the discrete model now live in
:mod:`rotortrim.period_map`, :mod:`rotortrim.jacobian` and :mod:`rotortrim.discrete`."""

from .discrete import discrete_model, monodromy
from .jacobian import (
    DIFFERENCES,
    JacobianResult,
    has_exact_jacobian,
    jacobian,
    jacobian_full,
    resolve_difference,
    set_threads,
)
from .period_map import Trajectory, interval, period_map, trajectory

__all__ = ["discrete_model", "monodromy", "DIFFERENCES", "JacobianResult", "has_exact_jacobian",
           "jacobian", "jacobian_full", "resolve_difference", "set_threads", "Trajectory",
           "interval", "period_map", "trajectory"]
