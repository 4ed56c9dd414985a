"""Result objects: arrays, a ``.to_dict()``/``.to_json()`` and a ``.plot()``."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .floquet import FloquetResult


def jsonable(v: Any):
    """Arrays, NumPy scalars and complex arrays (as [re, im] pairs) as JSON-ready values."""
    if isinstance(v, np.ndarray):
        if np.iscomplexobj(v):
            return [[float(z.real), float(z.imag)] for z in v.ravel()]
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, dict):
        return {k: jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    return v


def _matrices(res) -> dict:
    return {k: getattr(res, k) for k in ("A", "B", "G", "L") if getattr(res, k) is not None}


def save_matrices(res, path) -> None:
    """Write a result's discrete-model matrices to ``path`` (.npz)."""
    np.savez(path, **_matrices(res))


def discrete_system(res):
    """python-control's StateSpace of a result's discrete model, sampled every τ."""
    try:
        import control  # optional: python-control
    except ImportError:
        raise ImportError("discrete_system() needs python-control: pip install control") from None
    A, B = res.A, res.B
    n = A.shape[0]
    dt = res.interval if res.interval else True  # True: discrete, sampling time unspecified
    return control.ss(A, B, np.eye(n), np.zeros((n, B.shape[1])), dt)


def display(quantities: dict, name: str, values):
    """``values`` of the quantity ``name`` for display: angles in degrees, with the unit."""
    unit, angle = quantities.get(name, ("", False))
    if angle:
        return np.degrees(values), "deg"
    return values, unit


def _first_below(levels: np.ndarray, tol: float) -> int | None:
    """First 1-based index from which ``levels`` stays below ``tol``."""
    above = np.nonzero(levels >= tol)[0]
    if levels.size == 0:
        return None
    if above.size == 0:
        return 1
    k = int(above[-1]) + 1
    return k + 1 if k < levels.size else None


@dataclass
class TrimResult:
    """The outcome of :func:`rotortrim.trim`.

    ``trim_errors[k]`` = g − d and ``periodicity[k]`` = max|x_{k+1} − x_k| of period k+1, flown
    with controls ``control_history[k]``. ``controls`` and ``x0`` are the final trim settings and
    the periodic orbit's initial state.
    """

    model: str
    method: str
    converged: bool
    iterations: int
    controls: np.ndarray
    x0: np.ndarray
    trim_errors: np.ndarray  # (k, c)
    periodicity: np.ndarray  # (k,)
    control_history: np.ndarray  # (k, m)
    tol: float
    control_names: list[str]
    constraint_names: list[str]
    state_names: list[str]
    parameters: dict[str, float]
    measure: str = "all"
    observer: str | None = None
    A: np.ndarray | None = None
    B: np.ndarray | None = None
    G: np.ndarray | None = None
    L: np.ndarray | None = None
    floquet: FloquetResult | None = None
    periods_flown: int = 0  # sampling intervals of the loop (Newton: base runs of its Jacobians)
    periods_jacobian: int = 0  # further intervals simulated for the trim's Jacobians
    designs: int = 0  # gain designs (Riccati solutions for G, and L with an observer)
    seconds: float = 0.0  # wall time of the trim, the Floquet analysis excluded
    periods_floquet: int = 0  # intervals simulated for the Floquet analysis of the trim
    quantities: dict = field(default_factory=dict)  # name → (unit, is angle), from the model
    interval: float | None = None  # the sampling interval τ of the loop
    extra: dict = field(default_factory=dict)

    @property
    def periods_simulated(self) -> int:
        """Every sampling interval simulated: flown, for Jacobians, for the Floquet analysis."""
        return self.periods_flown + self.periods_jacobian + self.periods_floquet

    @property
    def error_level(self) -> np.ndarray:
        """max(max|e|, max|Δx|) per period."""
        e = np.max(np.abs(self.trim_errors), axis=1) if self.trim_errors.size else np.zeros(0)
        return np.maximum(e, self.periodicity) if e.size else self.periodicity

    def periods_to(self, tol: float) -> int | None:
        """The first period from which trim errors and periodicity stay below ``tol``."""
        return _first_below(self.error_level, tol)

    def to_dict(self, *, matrices: bool = False) -> dict:
        """The result as JSON-ready values; the discrete model's matrices (A, B, G, L: tens of
        megabytes for thousands of states) only with ``matrices=True`` (or see
        :meth:`save_matrices`)."""
        d = {
            "model": self.model,
            "method": self.method,
            "converged": bool(self.converged),
            "iterations": int(self.iterations),
            "periods_simulated": int(self.periods_simulated),
            "periods_flown": int(self.periods_flown),
            "periods_jacobian": int(self.periods_jacobian),
            "periods_floquet": int(self.periods_floquet),
            "designs": int(self.designs),
            "seconds": float(self.seconds),
            "tol": self.tol,
            "measure": self.measure,
            "observer": self.observer,
            "parameters": self.parameters,
            "control_names": self.control_names,
            "constraint_names": self.constraint_names,
            "state_names": self.state_names,
            "controls": self.controls,
            "x0": self.x0,
            "trim_errors": self.trim_errors,
            "periodicity": self.periodicity,
            "control_history": self.control_history,
            "periods_to_1e-3": self.periods_to(1e-3),
            "periods_to_1e-6": self.periods_to(1e-6),
            "interval": self.interval,
            "floquet": self.floquet.to_dict() if self.floquet is not None else None,
        }
        if matrices:
            d["discrete_model"] = _matrices(self)
        d.update(self.extra)
        return jsonable(d)

    def save_matrices(self, path) -> None:
        """The discrete model's matrices A, B, G, L (those that exist) as a NumPy ``.npz``."""
        save_matrices(self, path)

    def discrete_system(self):
        """The design's discrete model as python-control's ``StateSpace(A, B, I, 0, dt=τ)``
        (Z measured in full), for its analysis tools; needs python-control."""
        return discrete_system(self)

    def to_json(self, path=None, *, matrices: bool = False, **kw) -> str:
        text = json.dumps(self.to_dict(matrices=matrices), indent=kw.pop("indent", 1), **kw)
        if path is not None:
            with open(path, "w") as fh:
                fh.write(text)
        return text

    def plot(self, path=None, **kw):
        """The paper's Fig. 1 layout: trim errors on top, controls below, against period."""
        from .plotting import plot_trim

        return plot_trim(self, path, **kw)


@dataclass
class StabilizeResult:
    """The outcome of :func:`rotortrim.stabilize`: a controlled (or free) response."""

    model: str
    converged: bool
    periods: int
    control: bool
    periodicity: np.ndarray  # (k,) max|Δx| per period
    control_history: np.ndarray  # (k, m): control held during period k
    t: np.ndarray  # dense time
    x: np.ndarray  # (len(t), n)
    u: np.ndarray  # (len(t), m): the held control at each time
    state_names: list[str]
    control_names: list[str]
    parameters: dict[str, float]
    measure: str = "all"
    tol: float = 0.0
    A: np.ndarray | None = None
    B: np.ndarray | None = None
    G: np.ndarray | None = None
    L: np.ndarray | None = None
    spectral_radius_open: float | None = None
    spectral_radius_closed: float | None = None
    spectral_radius_observer: float | None = None
    x0: np.ndarray | None = None  # the initial disturbance
    interval: float | None = None  # sampling interval τ: the control changes every τ
    time_unit: str = ""  # of t and τ (the model's: "s", or "rad" of the azimuth ψ)
    quantities: dict = field(default_factory=dict)  # name → (unit, is angle), from the model
    extra: dict = field(default_factory=dict)

    #: At most this many time samples go into the JSON (every RK4 step of a long run would make
    #: it tens of megabytes); the per-period arrays are always complete.
    json_max_samples: int = 5_000

    def _stride(self) -> int:
        return max(1, -(-len(self.t) // self.json_max_samples))

    def state(self, name: str) -> np.ndarray:
        return self.x[:, self.state_names.index(name)]

    def periods_to(self, tol: float) -> int | None:
        return _first_below(self.periodicity, tol)

    def to_dict(self, *, matrices: bool = False) -> dict:
        """The result as JSON-ready values; the matrices only with ``matrices=True``."""
        d = {
            "model": self.model,
            "converged": bool(self.converged),
            "periods": int(self.periods),
            "control": bool(self.control),
            "measure": self.measure,
            "tol": self.tol,
            "parameters": self.parameters,
            "state_names": self.state_names,
            "control_names": self.control_names,
            "periodicity": self.periodicity,
            "control_history": self.control_history,
            "spectral_radius_open_loop": self.spectral_radius_open,
            "spectral_radius_closed_loop": self.spectral_radius_closed,
            "spectral_radius_observer": self.spectral_radius_observer,
            "periods_to_1e-6": self.periods_to(1e-6),
            "periods_to_1e-8": self.periods_to(1e-8),
            "x0": self.x0,
            "interval": self.interval,
            "time_unit": self.time_unit,
            "time_stride": self._stride(),
            "time": self.t[::self._stride()],
            "states": {n: self.x[::self._stride(), i] for i, n in enumerate(self.state_names)},
            "controls": {n: self.u[::self._stride(), i] for i, n in enumerate(self.control_names)},
        }
        if matrices:
            d["discrete_model"] = _matrices(self)
        d.update(self.extra)
        return jsonable(d)

    def save_matrices(self, path) -> None:
        """The matrices Φ, Γ, G, L (those that exist) as a NumPy ``.npz``."""
        save_matrices(self, path)

    def discrete_system(self):
        """(Φ, Γ) as python-control's ``StateSpace(Φ, Γ, I, 0, dt=τ)``; needs python-control."""
        return discrete_system(self)

    def to_json(self, path=None, *, matrices: bool = False, **kw) -> str:
        text = json.dumps(self.to_dict(matrices=matrices), indent=kw.pop("indent", None), **kw)
        if path is not None:
            with open(path, "w") as fh:
                fh.write(text)
        return text

    def plot(self, path=None, **kw):
        from .plotting import plot_stabilize

        return plot_stabilize(self, path, **kw)


@dataclass
class BlackBoxTrimResult(TrimResult):
    """A :class:`TrimResult` of :func:`trim_black_box`, with the identification's accounting.

    ``trim_errors[k]`` are the trim errors e of flown period k+1 and ``periodicity[k]`` the
    largest output increment max|Δy| there (0 with no outputs); ``x0`` is empty (the state is
    hidden). ``periods_identify`` periods went to the initial experiment and ``periods_flown``
    to the loop (including any re-identification's dithered periods).
    """

    identification: object | None = None  # a rotortrim.identify.Identification
    periods_identify: int = 0
    periods_flown: int = 0
    reidentifications: int = 0
    innovation_ratio: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def error_norms(self) -> np.ndarray:
        """max|e| per flown period."""
        return (np.max(np.abs(self.trim_errors), axis=1) if self.trim_errors.size
                else np.zeros(0))
