"""The :class:`Simulator` interface: a simulation whose state the library can neither see nor set.

A simulator is sampled once per period with its controls held constant over the period. The
library drives it only through :meth:`Simulator.advance`; what it measures per period is the
average of each trim constraint over the period (the trim errors e = g − d) and a few outputs at
the period's end. Identification (:func:`rotortrim.identify`) and the black-box auto-pilot
(:func:`rotortrim.blackbox.trim_black_box`) need nothing else.

The interface is duck-typed: any object with the attributes and the method below works;
subclassing :class:`Simulator` only adds the documentation, the adapters and
:func:`check_simulator`'s checks.

========================  ===================================================================
``period``                float > 0: the sampling interval, in the simulator's own time unit
``control_names``         list of m ≥ 1 str: the controls Θ (rad for the blade models)
``constraint_names``      list of c ≥ 0 str: the trim constraints g
``targets``               array (c,): the desired constraint values d
``output_names``          list of p ≥ 0 str: quantities measured at each period's end
``advance(controls)``     run one period from wherever the simulation is, the controls held;
                          return ``(g, y)``: g (c,) the constraint averages over that period,
                          y (p,) the outputs at its end
``save()``, ``restore``   optional: ``save() -> token`` and ``restore(token)`` return the
                          simulation to a saved point (FMI's get/set FMU state)
``clone()``               optional: an independent copy in the current state (experiments
                          from one saved state then run in parallel threads)
``output_scales``,        optional: reference magnitudes of the outputs (p,) and controls (m,)
``control_scales``        for the unit weights of :func:`rotortrim.stabilize` on a simulator
========================  ===================================================================

A black box must be *repeatable* (the same controls from the same point give the same g and y)
and must hold the controls over each period: see docs/black_box.md.
"""

from __future__ import annotations

from abc import ABCMeta

import numpy as np

from ._validate import as_float, positive_int, vector
from .errors import DimensionError, InputError, ParameterError, SimulationDiverged
from .period_map import period_map

#: The attributes of the protocol (set per instance; :func:`check_simulator` checks them).
PROTOCOL = ("period", "control_names", "constraint_names", "targets", "output_names", "advance")


class Simulator(metaclass=ABCMeta):
    """Base class of simulators (documentation and adapters; see the module docstring).

    Subclasses set ``period``, ``control_names``, ``constraint_names``, ``targets`` and
    ``output_names`` and implement :meth:`advance`; they may add ``save``/``restore``. Any class
    with an ``advance`` method is a Simulator to ``isinstance`` (duck typing, as for
    ``collections.abc``), subclass or not; its attributes are :func:`check_simulator`'s to check.
    """

    @classmethod
    def __subclasshook__(cls, other):
        if cls is Simulator and any(callable(vars(k).get("advance")) for k in other.__mro__):
            return True
        return NotImplemented

    period: float = 1.0
    control_names: list[str] = []
    constraint_names: list[str] = []
    targets: np.ndarray = np.zeros(0)
    output_names: list[str] = []

    def advance(self, controls) -> tuple[np.ndarray, np.ndarray]:
        """Run one period with ``controls`` (m,) held; return ``(g, y)`` (see the module)."""
        raise NotImplementedError(f"{type(self).__name__} must implement advance(controls)")

    # adapters ---------------------------------------------------------------------------------
    @staticmethod
    def from_model(model, outputs=(), x0=None, *, steps_per_period=None) -> ModelSimulator:
        """A rotortrim Model seen as a black box: only the named state ``outputs`` (at each
        period's end) and the trim constraints are shown; ``outputs=[]`` shows the trim errors
        alone. ``x0`` (n,) is the initial state (default 0)."""
        return ModelSimulator(model, outputs=outputs, x0=x0, steps_per_period=steps_per_period)

    @staticmethod
    def from_fmu(path, controls=None, constraints=None, outputs=None, period=None, targets=None,
                 **options):
        """An FMI 2.0/3.0 co-simulation FMU (through fmpy, an optional extra); see
        :class:`rotortrim.fmu.FMUSimulator`."""
        from .fmu import FMUSimulator

        return FMUSimulator(path, controls=controls, constraints=constraints, outputs=outputs,
                            period=period, targets=targets, **options)

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(period={getattr(self, 'period', None)!r}, controls="
                f"{list(getattr(self, 'control_names', []))}, constraints="
                f"{list(getattr(self, 'constraint_names', []))}, outputs="
                f"{list(getattr(self, 'output_names', []))})")


class ModelSimulator(Simulator):
    """A :class:`rotortrim.Model` behind the :class:`Simulator` interface.

    The state ``x`` is kept here; the library's black-box code never reads it (the tests do, as
    the full-state truth). ``save``/``restore`` copy it.
    """

    def __init__(self, model, outputs=(), x0=None, *, steps_per_period=None):
        from .model import as_model

        self.model = as_model(model)
        names = self.model.state_names
        if isinstance(outputs, str):
            outputs = [s.strip() for s in outputs.split(",") if s.strip()]
        outputs = list(outputs)
        unknown = [s for s in outputs if s not in names]
        if unknown:
            raise ParameterError(f"unknown output {unknown} for model '{self.model.name}'; "
                                 f"outputs are state names: {', '.join(names)}")
        self._index = [names.index(s) for s in outputs]
        self.output_names = outputs
        # reference magnitudes for designs on the outputs (None where the model declares none)
        scales = self.model.state_scales
        self.output_scales = (None if scales is None
                              else np.asarray(scales, dtype=float)[self._index].copy())
        self.control_scales = self.model.control_scales
        self.control_names = self.model.control_names
        self.constraint_names = self.model.constraint_names
        self.targets = np.asarray(self.model.targets, dtype=float)
        self.period = float(self.model.period)
        n = self.model.n_states
        self.x = np.zeros(n) if x0 is None else vector(x0, n, "x0")
        self.steps_per_period = (None if steps_per_period is None
                                 else positive_int(steps_per_period, "steps_per_period"))
        self.periods_run = 0

    def advance(self, controls):
        th = vector(controls, self.model.n_controls, "controls")
        x, g = period_map(self.model, self.x, th, steps_per_period=self.steps_per_period,
                          period=self.periods_run + 1)
        self.x = np.asarray(x, dtype=float)
        self.periods_run += 1
        return np.asarray(g, dtype=float), self.x[self._index].copy()

    def save(self):
        return (self.x.copy(), self.periods_run)

    def restore(self, token):
        self.x = np.array(token[0], dtype=float)

    def clone(self) -> ModelSimulator:
        """An independent copy in this one's current state (the model shared: it is not
        modified by a period): for experiments in parallel threads. Tokens of ``save`` are
        portable between a simulator and its clones."""
        other = object.__new__(ModelSimulator)
        other.__dict__.update(self.__dict__)
        other.x = self.x.copy()
        other._index = list(self._index)
        return other


def _names(value, what: str, *, minimum: int) -> list[str]:
    if isinstance(value, str) or not hasattr(value, "__iter__"):
        raise InputError(f"simulator {what} must be a list of str; found {value!r}")
    names = list(value)
    bad = [s for s in names if not isinstance(s, str) or not s]
    if bad:
        raise InputError(f"simulator {what} must be non-empty str; found {bad}")
    if len(set(names)) != len(names):
        raise InputError(f"simulator {what} has repeated names: {names}")
    if len(names) < minimum:
        raise InputError(f"simulator {what} needs at least {minimum} name(s); found {names}")
    return names


def check_simulator(sim) -> Simulator:
    """Check that ``sim`` offers the :class:`Simulator` interface; return it.

    Raises
    ------
    InputError
        A missing or invalid attribute (named in the message), ``advance`` not callable, only one
        of ``save``/``restore``.
    DimensionError
        ``targets`` not of length c.
    """
    missing = [a for a in ("period", "control_names", "constraint_names", "targets",
                           "output_names", "advance") if not hasattr(sim, a)]
    if missing:
        raise InputError(f"{type(sim).__name__} is not a Simulator: it has no "
                         f"{', '.join(missing)} (see rotortrim.simulator)")
    try:
        period = float(sim.period)
    except (TypeError, ValueError):
        raise InputError(f"simulator period must be a number; found {sim.period!r}") from None
    if not np.isfinite(period) or period <= 0:
        raise InputError(f"simulator period must be finite and positive; found {sim.period!r}")
    _names(sim.control_names, "control_names", minimum=1)
    c = len(_names(sim.constraint_names, "constraint_names", minimum=0))
    _names(sim.output_names, "output_names", minimum=0)
    targets = as_float(sim.targets, "simulator targets").reshape(-1) if c or np.size(
        sim.targets) else np.zeros(0)
    if targets.shape != (c,):
        raise DimensionError(f"incompatible dimensions of simulator targets; expected ({c},) but "
                             f"found {np.shape(sim.targets)}")
    if not np.all(np.isfinite(targets)):
        raise InputError("invalid value for simulator targets: contains NaN or infinity")
    if not callable(sim.advance):
        raise InputError(f"simulator advance must be callable; found {sim.advance!r}")
    has = [callable(getattr(sim, a, None)) for a in ("save", "restore")]
    if any(has) and not all(has):
        raise InputError("a simulator must offer both save() and restore(token), or neither")
    return sim


def can_save(sim) -> bool:
    """Whether ``sim`` offers ``save`` and ``restore``."""
    return callable(getattr(sim, "save", None)) and callable(getattr(sim, "restore", None))


def can_clone(sim) -> bool:
    """Whether ``sim`` offers ``clone()`` (an independent copy in its current state, e.g.
    :meth:`ModelSimulator.clone`, :meth:`rotortrim.fmu.FMUSimulator.clone`)."""
    return callable(getattr(sim, "clone", None))


def advance(sim, controls, period: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``sim.advance(controls)`` with its answer checked: g (c,) and y (p,) finite.

    Raises
    ------
    DimensionError
        g or y of the wrong length.
    SimulationDiverged
        A non-finite g or y.
    """
    where = "" if period is None else f" in period {period}"
    out = sim.advance(np.array(controls, dtype=float))
    try:
        g, y = out
    except (TypeError, ValueError):
        raise InputError(f"simulator advance must return (g, y){where}; found {out!r}") from None
    c, p = len(sim.constraint_names), len(sim.output_names)
    g = as_float(g, "constraint values g").reshape(-1) if np.size(g) else np.zeros(0)
    y = as_float(y, "outputs y").reshape(-1) if np.size(y) else np.zeros(0)
    if g.shape != (c,):
        raise DimensionError(f"incompatible dimensions of constraint values g{where}; expected "
                             f"({c},) but found {g.shape}")
    if y.shape != (p,):
        raise DimensionError(f"incompatible dimensions of outputs y{where}; expected ({p},) but "
                             f"found {y.shape}")
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(y))):
        raise SimulationDiverged(f"the simulator returned a non-finite value{where}")
    return g, y
