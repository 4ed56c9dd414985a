"""rotortrim: trim and stabilize nonlinear periodic-coefficient (rotorcraft) systems.

The discrete auto-pilot of the paper "The Use of Discrete Observer Theory to Trim and Stabilize
Periodic Coefficient Dynamic Systems": sample the simulation once per period, treat the errors in
periodicity and trim as a discrete system built from a finite-difference Jacobian of the
one-period map, design the gain by the discrete Riccati equation, and feed it back into the
nonlinear simulation once per period, with an observer when states cannot be measured.

>>> import rotortrim
>>> res = rotortrim.trim(rotortrim.models.flap(lam=0.03, beta0_target=0.05))
>>> res.converged
True
"""

from . import models
from .autopilot import trim
from .blackbox import trim_black_box
from .discrete import discrete_model, monodromy
from .errors import (
    DimensionError,
    InputError,
    LinearAlgebraError,
    ParameterError,
    RiccatiError,
    RotortrimError,
    SimulationDiverged,
    StabilizationFailed,
    TrimNotConverged,
)
from .floquet import FloquetResult, floquet, floquet_of_monodromy, periodic_orbit
from .identify import Identification, identify
from .jacobian import jacobian, set_threads
from .model import Model
from .period_map import period_map, trajectory
from .results import StabilizeResult, TrimResult
from .riccati import LQR, dare, dlqr, observer_gain, place
from .simulator import Simulator
from .stabilize import stabilize
from .sweep import SweepResult, read_sweep, sweep

__version__ = "0.1.0"

__all__ = [
    "models", "Model", "trim", "stabilize", "floquet", "floquet_of_monodromy", "periodic_orbit",
    "dare", "dlqr", "observer_gain", "place", "LQR", "period_map", "trajectory", "jacobian",
    "discrete_model", "monodromy", "set_threads", "TrimResult", "StabilizeResult", "FloquetResult",
    "RotortrimError", "InputError", "DimensionError", "ParameterError", "LinearAlgebraError",
    "RiccatiError", "SimulationDiverged", "TrimNotConverged", "StabilizationFailed", "sweep", "SweepResult",
    "read_sweep", "Simulator", "identify", "Identification", "trim_black_box",
]
