"""The :class:`Model` handle shared by every function of rotortrim, and the constructors of a
model on your own equations (:func:`from_python`, :func:`from_numba`).

A model carries its meaning with it: names, units, which quantities are angles, the mode group
of each state, reference scales for the Riccati weights, and the defaults of a stabilization run.
The built-in models declare these in Rust (``crates/rotor_core/src/models/``); a user's model
passes them as keyword arguments (:data:`METADATA`). No module of rotortrim keeps a table keyed
by a model's name.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import _core
from ._validate import positive_float, positive_int, vector
from .errors import DimensionError, InputError

#: The metadata keywords of :func:`from_python` and :func:`from_numba` (see there).
METADATA = ("time_unit", "rate_unit", "state_units", "control_units", "constraint_units",
            "state_angles", "control_angles", "constraint_angles", "state_groups",
            "state_scales", "control_scales", "output_scale_factor", "default_disturbance",
            "default_periods")


class Model:
    """A periodic-coefficient system x' = f(x, t, Θ) with trim constraints g = (1/T)∫G dt = d.

    Get one from :mod:`rotortrim.models` (built-in Rust models) or from
    ``Model.from_python`` / ``Model.from_numba`` (your own equations). The arithmetic runs in the
    compiled core; this object only carries the handle and its metadata.

    Attributes
    ----------
    name : str
    n_states, n_controls, n_constraints : int
    period : float
        The fundamental period T (one revolution) in the model's time unit.
    passages_per_period : int
        How many times per period the model may be sampled (blade passages; 1 for most).
    state_names, control_names, constraint_names : list of str
    targets : ndarray
        The desired constraint values d.
    constraints : str
        The constraint set chosen (``""`` when the model offers one only).
    parameters : dict
        Parameter values after defaults and derived values (built-in models).
    time_unit, rate_unit : str
        Of t (and the period), and of the Floquet exponents ("per rev" when t is the azimuth).
    state_units, control_units, constraint_units : list of str
    state_angles, control_angles, constraint_angles : list of bool
        Which quantities are angles (radians in the model, degrees on screen).
    state_groups : list of str
        The mode group of each state ("flap", "lag", "pitch", "roll", …), for mode labels.
    state_scales, control_scales : ndarray or None
        Reference magnitudes that make unit Riccati weights sensible (None: unscaled).
    output_scale_factor : float or None
        The observer's measurement reference, as a fraction of the measured quantity's.
    default_disturbance : ndarray
        The initial state of :func:`rotortrim.stabilize` when none is given.
    default_periods : tuple of int
        The periods :func:`rotortrim.stabilize` flies by default, (controlled, free).
    """

    def __init__(self, core: _core.Model, *, keepalive=None):
        self._core = core
        self._keepalive = keepalive  # user callables the core refers to

    # metadata ---------------------------------------------------------------------------------
    name = property(lambda self: self._core.name)
    n_states = property(lambda self: self._core.n_states)
    n_controls = property(lambda self: self._core.n_controls)
    n_constraints = property(lambda self: self._core.n_constraints)
    period = property(lambda self: self._core.period)
    passages_per_period = property(lambda self: self._core.passages_per_period)
    default_steps_per_period = property(lambda self: self._core.default_steps_per_period)
    state_names = property(lambda self: list(self._core.state_names))
    control_names = property(lambda self: list(self._core.control_names))
    constraint_names = property(lambda self: list(self._core.constraint_names))
    targets = property(lambda self: np.asarray(self._core.targets))
    constraints = property(lambda self: self._core.constraints)
    time_unit = property(lambda self: self._core.time_unit)
    rate_unit = property(lambda self: self._core.rate_unit)
    state_units = property(lambda self: list(self._core.state_units))
    control_units = property(lambda self: list(self._core.control_units))
    constraint_units = property(lambda self: list(self._core.constraint_units))
    state_angles = property(lambda self: list(self._core.state_angles))
    control_angles = property(lambda self: list(self._core.control_angles))
    constraint_angles = property(lambda self: list(self._core.constraint_angles))
    state_groups = property(lambda self: list(self._core.state_groups))
    output_scale_factor = property(lambda self: self._core.output_scale_factor)
    default_periods = property(lambda self: tuple(self._core.default_periods))
    has_exact_jacobian = property(lambda self: bool(self._core.has_exact_jacobian))

    @property
    def variant(self) -> str:
        """Deprecated name of :attr:`constraints`."""
        return self.constraints

    @property
    def state_scales(self) -> np.ndarray | None:
        s = self._core.state_scales
        return None if s is None else np.asarray(s, dtype=float)

    @property
    def control_scales(self) -> np.ndarray | None:
        s = self._core.control_scales
        return None if s is None else np.asarray(s, dtype=float)

    @property
    def default_disturbance(self) -> np.ndarray:
        return np.asarray(self._core.default_disturbance, dtype=float)

    @property
    def parameters(self) -> dict[str, float]:
        return dict(self._core.parameter_values())

    @property
    def z_names(self) -> list[str]:
        """Names of the components of Z = [Δx; e]: the states, then the constraints."""
        return self.state_names + self.constraint_names

    def quantity(self, name: str) -> tuple[str, bool]:
        """(unit, is_angle) of the control, constraint or state called ``name``."""
        for names, units, angles in (
                (self.control_names, self.control_units, self.control_angles),
                (self.constraint_names, self.constraint_units, self.constraint_angles),
                (self.state_names, self.state_units, self.state_angles)):
            if name in names:
                i = names.index(name)
                return units[i], bool(angles[i])
        raise InputError(f"model '{self.name}' has no quantity {name!r}")

    def with_hold(self, hold: dict) -> Model:
        """This model with the period means of the named states held at the given values: the
        means become its trim constraints (``mean_<state>``, targets the values), its own
        constraints replaced; used by ``stabilize(..., hold=...)``."""
        values = [(str(k), float(vector(v, 1, f"hold[{k!r}]")[0])) for k, v in hold.items()]
        return Model(_core.with_hold(self._core, values), keepalive=self._keepalive)

    def quantities(self) -> dict[str, tuple[str, bool]]:
        """Every state, control and constraint name → (unit, is_angle)."""
        out = {}
        for names, units, angles in (
                (self.state_names, self.state_units, self.state_angles),
                (self.constraint_names, self.constraint_units, self.constraint_angles),
                (self.control_names, self.control_units, self.control_angles)):
            out.update({nm: (u, bool(a)) for nm, u, a in zip(names, units, angles)})
        return out

    # your own equations ---------------------------------------------------------------------
    @staticmethod
    def from_python(rhs, **options) -> Model:
        """A model on Python functions ``rhs(t, x, theta)`` (and ``constraints``), plain or
        ``vectorized``; see :func:`rotortrim.model.from_python` for the options."""
        return from_python(rhs, **options)

    @staticmethod
    def from_numba(rhs, **options) -> Model:
        """A model on numba ``@cfunc``\\ s ``int32(float64, float64*, float64*, float64*)``
        called natively; see :func:`rotortrim.model.from_numba` for the options."""
        return from_numba(rhs, **options)

    # evaluation -------------------------------------------------------------------------------
    def rhs(self, t: float, x, theta) -> np.ndarray:
        """f(x, t, Θ)."""
        return self._core.rhs(
            float(t), vector(x, self.n_states, "x"), vector(theta, self.n_controls, "theta")
        )

    def constraint_integrands(self, t: float, x, theta) -> np.ndarray:
        """G(x, t, Θ), whose time averages are the constraints g."""
        return self._core.constraint_integrands(
            float(t), vector(x, self.n_states, "x"), vector(theta, self.n_controls, "theta")
        )

    def __repr__(self) -> str:
        extra = f", constraints={self.constraints!r}" if self.constraints else ""
        return (
            f"Model({self.name!r}{extra}: {self.n_states} states, {self.n_controls} controls, "
            f"{self.n_constraints} constraints, T={self.period:.6g})"
        )

    def __reduce__(self):
        # Built-in models travel to worker processes (sweeps) by name and parameters.
        if self.name not in builtin_names():
            raise TypeError(f"model {self.name!r} is not built in and cannot be pickled")
        return (builtin, (self.name, self.constraints, self.parameters))


def builtin_names() -> list[str]:
    """The names of the built-in models."""
    return [entry[0] for entry in _core.catalogue()]


def builtin(name: str, constraints: str = "", params: dict | None = None) -> Model:
    """The built-in model ``name`` (see :func:`rotortrim.models.get`, which validates the
    keyword form)."""
    values = [(k, float(v)) for k, v in (params or {}).items()]
    return Model(_core.builtin_model(name, values, constraints or ""))


def as_model(model) -> Model:
    """Accept a :class:`Model`, a built-in model name, or a core handle."""
    if isinstance(model, Model):
        return model
    if isinstance(model, str):
        return builtin(model)
    if isinstance(model, _core.Model):
        return Model(model)
    raise TypeError(f"expected a rotortrim Model or a model name, found {type(model).__name__}")


def _metadata(arguments: dict) -> dict:
    """The metadata keywords among a constructor's ``arguments`` (those given), checked in type
    here and in value (lengths, finiteness, positivity) by the core."""
    out = {}
    for key in METADATA:
        value = arguments.get(key)
        if value is None:
            continue
        if key in ("state_scales", "control_scales", "default_disturbance"):
            value = [float(v) for v in np.ravel(np.asarray(value, dtype=float))]
        elif key == "default_periods":
            value = tuple(positive_int(v, "default_periods") for v in value)
        elif key == "output_scale_factor":
            value = positive_float(value, key)
        elif key in ("time_unit", "rate_unit"):
            if not isinstance(value, str):
                raise InputError(f"{key} must be a string; found {value!r}")
        else:
            if isinstance(value, str):
                raise InputError(f"{key} must be a list, not a single string")
            value = [bool(v) for v in value] if key.endswith("_angles") else [str(v) for v in value]
        out[key] = value
    return out


#: The numba signature a cfunc must have: int32(float64, float64*, float64*, float64*).
NUMBA_SIGNATURE = "int32(float64, CPointer(float64), CPointer(float64), CPointer(float64))"


def _names(value, n: int, what: str):
    if value is None:
        return None
    if isinstance(value, str):
        raise InputError(f"{what} must be a list of {n} strings, not a single string")
    names = list(value)
    if len(names) != n:
        raise DimensionError(
            f"incompatible dimensions of {what}; expected ({n},) but found ({len(names)},)"
        )
    if not all(isinstance(s, str) and s for s in names):
        raise InputError(f"{what} must be non-empty strings; found {names!r}")
    if len(set(names)) != n:
        raise InputError(f"{what} must be distinct; found {names!r}")
    return names


def _n_constraints(constraints, targets, n_constraints, constraint_names, probe):
    """The number of constraints from whichever of targets / n_constraints / names is given."""
    known = {}
    if targets is not None:
        shape = np.shape(targets)
        if len(shape) != 1:
            raise DimensionError(f"targets must be 1-D; found shape {shape}")
        known["targets"] = shape[0]
    if n_constraints is not None:
        known["n_constraints"] = positive_int(n_constraints, "n_constraints", minimum=0)
    if constraint_names is not None and not isinstance(constraint_names, str):
        known["constraint_names"] = len(list(constraint_names))
    if len(set(known.values())) > 1:
        raise DimensionError(
            "the number of constraints is inconsistent: "
            + ", ".join(f"{k} gives {v}" for k, v in known.items())
        )
    c = next(iter(known.values()), None)
    if constraints is None:
        if c:
            raise InputError(f"{next(iter(known))} gives {c} constraints but constraints=None")
        return 0
    if not callable(constraints):
        raise InputError(f"constraints must be callable; found {type(constraints).__name__}")
    if c is None:
        if probe is None:
            raise InputError("give targets or n_constraints with a numba constraints function")
        c = probe()
    if c == 0:
        raise InputError("constraints is given but there are no constraints (targets is empty)")
    return c


def _common(name, default_name, n_states, n_controls, period, steps_per_period, state_names,
            control_names, state_bound):
    n = positive_int(n_states, "n_states")
    m = positive_int(n_controls, "n_controls", minimum=0)
    return dict(
        name=str(name) if name is not None else default_name,
        n_states=n,
        n_controls=m,
        period=positive_float(period, "period"),
        steps_per_period=None if steps_per_period is None
        else positive_int(steps_per_period, "steps_per_period"),
        state_names=_names(state_names, n, "state_names"),
        control_names=_names(control_names, m, "control_names"),
        state_bound=None if state_bound is None else positive_float(state_bound, "state_bound"),
    )


def _targets(targets, c):
    return None if targets is None else [float(v) for v in vector(targets, c, "targets")]


def from_python(rhs: Callable, *, n_states: int, n_controls: int, period: float,
                constraints: Callable | None = None, targets=None, n_constraints: int | None = None,
                steps_per_period: int | None = None, vectorized: bool = False,
                name: str | None = None, state_names=None, control_names=None,
                constraint_names=None, state_bound: float | None = None,
                time_unit: str | None = None, rate_unit: str | None = None,
                state_units=None, control_units=None, constraint_units=None,
                state_angles=None, control_angles=None, constraint_angles=None,
                state_groups=None, state_scales=None, control_scales=None,
                output_scale_factor: float | None = None, default_disturbance=None,
                default_periods=None) -> Model:
    """A model x' = f(x, t, Θ) with constraint integrands G(x, t, Θ) written in Python.

    Parameters
    ----------
    rhs : callable ``rhs(t, x, theta) -> dx/dt``
        Shapes (n,) and (m,) in, (n,) out; with ``vectorized=True``, (n, k) and (m, k) in,
        (n, k) out. Anything ``numpy.asarray`` turns into floats of that shape may be returned.
    n_states, n_controls : int
        n ≥ 1 and m ≥ 0.
    period : float
        The period T > 0 of the coefficients (one revolution), in the model's time unit.
    constraints : callable ``constraints(t, x, theta) -> G``, optional
        The trim-constraint integrands, shape (c,) (vectorized: (c, k)); their averages over a
        period are brought to ``targets``. None (default) makes a stabilization problem.
    targets : array (c,), optional
        The desired constraint values d (default zeros).
    n_constraints : int, optional
        c; otherwise taken from ``targets`` or ``constraint_names``, else found by calling
        ``constraints`` once at t = 0, x = 0, Θ = 0.
    steps_per_period : int, optional
        Default RK4 steps per period (default 128, as the built-in ``flap``).
    vectorized : bool
        Whether ``rhs`` and ``constraints`` accept k states at once (default False).
    name : str, optional
        Used in messages (default: the name of ``rhs``).
    state_names, control_names, constraint_names : list of str, optional
    state_bound : float, optional
        A state with |x_i| above it stops the run with SimulationDiverged (default 1e6).
    time_unit, rate_unit, state_units, …, default_periods : optional
        What the quantities mean, as the built-in models declare it (:data:`METADATA` lists the
        keywords): ``time_unit`` (of t and the period, e.g. "s"), ``rate_unit`` (of Floquet
        exponents, e.g. "1/s"), ``state_units`` / ``control_units`` / ``constraint_units``
        (lists of strings), ``state_angles`` / ``control_angles`` / ``constraint_angles``
        (lists of bools: printed in degrees), ``state_groups`` (the mode label of each state,
        e.g. "flap"), ``state_scales`` / ``control_scales`` (reference magnitudes for the
        Riccati weights), ``output_scale_factor``, ``default_disturbance`` (x0 of
        :func:`rotortrim.stabilize`) and ``default_periods`` ((controlled, free) periods of
        :func:`rotortrim.stabilize`). Defaults: no units, no angles, groups from the state
        names, unit scales, a disturbance of zeros, (50, 50) periods.

    Returns
    -------
    Model
        Integrated in lockstep: the Jacobian's columns advance together, one call per RK4 stage
        (vectorized) or one per stage and column (plain), all under the GIL.
    """
    if not callable(rhs):
        raise InputError(f"rhs must be callable; found {type(rhs).__name__}")
    if not isinstance(vectorized, (bool, np.bool_)):
        raise InputError(f"vectorized must be True or False; found {vectorized!r}")
    meta = _common(name, getattr(rhs, "__name__", "user"), n_states, n_controls, period,
                   steps_per_period, state_names, control_names, state_bound)
    n, m = meta["n_states"], meta["n_controls"]

    def probe() -> int:
        x = np.zeros((n, 1)) if vectorized else np.zeros(n)
        th = np.zeros((m, 1)) if vectorized else np.zeros(m)
        g = np.asarray(constraints(0.0, x, th), dtype=float)
        if vectorized and g.ndim == 2 and g.shape[1] == 1:
            return g.shape[0]
        if g.ndim != 1:
            raise DimensionError(
                f"incompatible dimensions of the value returned by constraints; expected "
                f"({'c, 1' if vectorized else 'c,'}) but found {g.shape}"
            )
        return g.shape[0]

    c = _n_constraints(constraints, targets, n_constraints, constraint_names, probe)
    core = _core.python_model(
        rhs, constraints, bool(vectorized), meta.pop("name"), n, m, c, meta.pop("period"),
        targets=_targets(targets, c),
        constraint_names=_names(constraint_names, c, "constraint_names"), **{
            k: meta[k] for k in ("steps_per_period", "state_names", "control_names", "state_bound")
        }, **_metadata(locals()),
    )
    return Model(core, keepalive=(rhs, constraints))


def _import_numba():
    try:
        import numba
    except ImportError:  # pragma: no cover - numba is an optional extra
        raise ImportError(
            "Model.from_numba needs numba: pip install 'rotortrim[numba]'"
        ) from None
    return numba


def check_cfunc(func, what: str = "rhs") -> int:
    """The address of ``func`` after checking that it is a nopython numba ``@cfunc`` with the
    signature ``int32(float64, float64*, float64*, float64*)``; a TypeError otherwise."""
    numba = _import_numba()
    from numba.core.ccallback import CFunc
    from numba.core.registry import CPUDispatcher

    if isinstance(func, CPUDispatcher):
        raise TypeError(
            f"{what} is a numba @jit/@njit function; rotortrim needs a C callback: decorate it "
            f"with @numba.cfunc({NUMBA_SIGNATURE!r})"
        )
    if not isinstance(func, CFunc):
        raise TypeError(
            f"{what} must be a numba @cfunc with the signature {NUMBA_SIGNATURE}; found "
            f"{type(func).__name__}"
        )
    if func._compiler.targetoptions.get("forceobj") or func._compiler.targetoptions.get(
            "nopython") is False:
        raise TypeError(f"{what} is compiled in object mode; use nopython mode")
    t = numba.types
    ptr = t.CPointer(t.float64)
    expected = t.int32(t.float64, ptr, ptr, ptr)
    sig = func._sig
    if tuple(sig.args) != tuple(expected.args) or sig.return_type != expected.return_type:
        raise TypeError(
            f"{what} has the numba signature {sig}; expected {expected} "
            f"(t, x, theta, out) returning 0 on success"
        )
    addr = func.address
    if not addr:
        raise TypeError(f"{what} has no compiled address")
    return int(addr)


def from_numba(rhs, *, n_states: int, n_controls: int, period: float, constraints=None,
               targets=None, n_constraints: int | None = None,
               steps_per_period: int | None = None, name: str | None = None, state_names=None,
               control_names=None, constraint_names=None,
               state_bound: float | None = None, time_unit: str | None = None, rate_unit: str | None = None,
               state_units=None, control_units=None, constraint_units=None,
               state_angles=None, control_angles=None, constraint_angles=None,
               state_groups=None, state_scales=None, control_scales=None,
               output_scale_factor: float | None = None, default_disturbance=None,
               default_periods=None) -> Model:
    """A model whose f and G are numba ``@cfunc``\\ s, called natively from Rust.

    Each function has the C signature ``int32(float64 t, float64* x, float64* theta,
    float64* out)`` (:data:`NUMBA_SIGNATURE`): it reads x[0..n] and theta[0..m], writes
    out[0..n] (constraints: out[0..c]) and returns 0 on success; a non-zero status stops the run
    with :class:`SimulationDiverged`. The core calls it through its address with the GIL
    released, from several threads at once: keep it free of global state. An exception inside
    a cfunc cannot propagate (numba prints it and returns); compile with
    ``error_model="numpy"`` so that a division by zero gives inf, which is caught.

    The signatures are checked before the first call (a TypeError for a @jit function, object
    mode or a different signature). ``targets`` or ``n_constraints`` must give c when
    ``constraints`` is given. Other parameters as :func:`from_python`.
    """
    rhs_addr = check_cfunc(rhs, "rhs")
    meta = _common(name, getattr(rhs, "__name__", "numba"), n_states, n_controls, period,
                   steps_per_period, state_names, control_names, state_bound)
    c = _n_constraints(constraints, targets, n_constraints, constraint_names, None)
    g_addr = check_cfunc(constraints, "constraints") if constraints is not None else None
    core = _core.cfunc_model(
        rhs_addr, g_addr, (rhs, constraints), meta.pop("name"), meta["n_states"],
        meta["n_controls"], c, meta.pop("period"), targets=_targets(targets, c),
        constraint_names=_names(constraint_names, c, "constraint_names"), **{
            k: meta[k] for k in ("steps_per_period", "state_names", "control_names", "state_bound")
        }, **_metadata(locals()),
    )
    return Model(core, keepalive=(rhs, constraints))


