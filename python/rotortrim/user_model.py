"""Your own equations as a rotortrim model: plain or vectorized Python, or a numba ``@cfunc``.

Everything that works for a built-in model (:func:`rotortrim.trim`, :func:`rotortrim.stabilize`,
:func:`rotortrim.floquet`, :func:`rotortrim.jacobian`, :func:`rotortrim.period_map`) works for
these. The three ways, slowest to fastest:

``Model.from_python(rhs, ...)``
    ``rhs(t, x, theta)`` returns dx/dt (SciPy's argument order), ``x`` of shape (n,), ``theta``
    (m,). The core calls it once per RK4 stage and Jacobian column.
``Model.from_python(rhs, ..., vectorized=True)``
    As SciPy's ``solve_ivp(vectorized=True)``: ``x`` has shape (n, k), ``theta`` (m, k) and
    ``rhs`` returns (n, k); the Jacobian's k = 2(n + m) + 1 columns then integrate in lockstep
    with one Python call per RK4 stage for all of them.
``Model.from_numba(rhs, ...)``
    ``rhs`` is a numba ``@cfunc`` with the C signature
    ``int32(float64 t, float64* x, float64* theta, float64* out)`` returning 0 on success; the
    core calls its address directly, without the GIL and in parallel (native speed).

Errors from user code: an exception raised in ``rhs`` or ``constraints`` propagates as itself,
with a note of the model and time; a wrong-shaped return raises :class:`DimensionError` naming
the expected and found shapes; a non-finite value (or, for numba, a non-zero status) raises
:class:`SimulationDiverged` with the period and time.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import _core
from ._validate import positive_float, positive_int, vector
from .errors import DimensionError, InputError
from .model import Model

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
                constraint_names=None, state_bound: float | None = None) -> Model:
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
        },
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
               state_bound: float | None = None) -> Model:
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
        },
    )
    return Model(core, keepalive=(rhs, constraints))


__all__ = ["from_python", "from_numba", "check_cfunc", "NUMBA_SIGNATURE"]
