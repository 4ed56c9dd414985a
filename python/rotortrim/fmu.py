"""FMI co-simulation FMUs as black-box simulators (issue 12), through fmpy.

``FMUSimulator`` wraps an FMI 2.0 or 3.0 co-simulation FMU in the ``Simulator`` interface: the library
sees the controls it sets, the constraint means over each period and a few outputs at the period's
end, never the FMU's states. fmpy is an optional dependency (``pip install 'rotortrim[fmu]'``).

How the constraint means g are obtained (``constraint_kind``):

``"integral"`` (default)
    Each constraint variable is the running integral ∫₀ᵗ G dt of its integrand, computed by the
    FMU with its own integrator; the adapter reads it at both ends of the period and returns
    g = (I(t + T) − I(t)) / T. Exact to the FMU's own quadrature, whatever the sub-steps.
``"mean"``
    Each constraint variable already is the mean over the period just completed (the FMU averages
    internally); the adapter reads it at the period's end.
``"sample"``
    Each constraint variable is the integrand G itself; the adapter samples it at the ends of the
    ``substeps`` communication steps (and at the period's start) and integrates with the
    trapezoidal rule, so g is accurate to O((T/substeps)²) only: use many sub-steps, or one of the
    first two kinds when the FMU can provide it.
"""

from __future__ import annotations

import shutil
import threading
import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .errors import DimensionError, InputError, ParameterError, RotortrimError, SimulationDiverged

CONSTRAINT_KINDS = ("integral", "mean", "sample")


def _fmpy():
    try:
        import fmpy
        import fmpy.fmi2
        import fmpy.fmi3
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError("FMUSimulator needs fmpy: pip install 'rotortrim[fmu]' (or fmpy>=0.3)") from exc
    return fmpy


class FMUError(RotortrimError, RuntimeError):
    """An FMI call failed (its status was error or fatal); the message names the call."""


class _Token:
    """A saved FMU state: the serialized bytes when the FMU can serialize (picklable, usable by
    another instance of the same FMU), else a handle that this instance frees when the token is
    garbage collected or the simulator is closed."""

    __slots__ = ("time", "data", "handle", "__weakref__")

    def __init__(self, time, data=None, handle=None):
        self.time, self.data, self.handle = time, data, handle

    def __reduce__(self):
        if self.data is None:
            raise TypeError("this FMU cannot serialize its state (canSerializeFMUstate is false): "
                            "its save() tokens live only in this process")
        return (_Token, (self.time, self.data))


REAL_TYPES = ("Real", "Float64")


class FMUSimulator:
    """An FMI 2.0 or 3.0 co-simulation FMU as a ``Simulator``: controls are FMU inputs held over
    each period, constraints and outputs are FMU variables (scalar Real in FMI 2.0, Float64 in
    FMI 3.0).

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file (a zip with ``modelDescription.xml`` and the binaries for this platform).
    controls : sequence of str
        The m FMU input variables (Real) that carry the controls, in the FMU's units.
    constraints : sequence of str
        The c FMU variables (Real) from which the constraint means come; see ``constraint_kind``
        and the module docstring.
    outputs : sequence of str, optional
        The p FMU variables (Real) read at the end of each period (default none).
    period : float
        The period T in the FMU's time units (> 0).
    targets : sequence of float, optional
        The c values the trim drives the constraint means to (default zeros).
    constraint_kind : {"integral", "mean", "sample"}
        How the constraint variables give the means (default ``"integral"``).
    substeps : int
        Communication steps per period (default 1; the FMU may sub-step internally in any case).
    parameters : mapping of str to value, optional
        Start values set after instantiation, before initialization (parameters, and inputs'
        initial values).
    start_time : float
        Communication time of the first period's start (default 0).

    Notes
    -----
    ``save()`` and ``restore()`` exist only when the FMU declares ``canGetAndSetFMUstate``
    (``canGetAndSetFMUState`` in FMI 3.0); a token is the serialized state when it also declares
    ``canSerializeFMUstate`` (then it pickles). FMI 3.0 FMUs are instantiated without event mode
    or early return; a step that asks for either is an error. One instance is one FMU instance:
    calls are serialized by a lock, so experiments run in parallel only across several
    ``FMUSimulator`` of the same file (a serialized token restores into any of them). Call
    ``close()`` (or use it in a ``with`` block) to free the instance and its extracted files.
    """

    def __init__(self, path, controls: Sequence[str] | None = None,
                 constraints: Sequence[str] | None = None, outputs: Sequence[str] | None = (),
                 period: float | None = None, targets=None,
                 constraint_kind: str = "integral", substeps: int = 1,
                 parameters: Mapping[str, float] | None = None, start_time: float = 0.0):
        fmpy = _fmpy()
        if controls is None or constraints is None:
            raise InputError("FMUSimulator needs controls=[FMU input names] and constraints=[FMU "
                             "variable names] (constraints=[] for none)")
        for what, names in (("controls", controls), ("constraints", constraints), ("outputs", outputs)):
            if isinstance(names, str):
                raise InputError(f"{what} must be a list of FMU variable names, not the str {names!r}")
        outputs = () if outputs is None else outputs
        self._args = dict(path=str(path), controls=list(controls), constraints=list(constraints),
                          outputs=list(outputs), period=period,
                          targets=None if targets is None else np.asarray(targets, float).tolist(),
                          constraint_kind=constraint_kind, substeps=substeps,
                          parameters=dict(parameters or {}), start_time=start_time)
        path = Path(path)
        if not path.is_file():
            raise InputError(f"FMU file {str(path)!r} does not exist")
        if period is None or not np.isfinite(period) or period <= 0:
            raise InputError(f"period must be a finite time > 0 in the FMU's units; got {period!r}")
        if constraint_kind not in CONSTRAINT_KINDS:
            raise InputError(f"constraint_kind must be one of {CONSTRAINT_KINDS}; got {constraint_kind!r}")
        if int(substeps) != substeps or substeps < 1:
            raise InputError(f"substeps must be a whole number ≥ 1; got {substeps!r}")
        try:
            md = fmpy.read_model_description(str(path))
        except Exception as exc:
            raise InputError(f"{str(path)!r} is not a readable FMU: {exc}") from exc
        version = str(md.fmiVersion).split(".")[0]
        if version not in ("2", "3"):
            raise InputError(f"{path.name}: FMI version {md.fmiVersion} is not supported "
                             "(FMUSimulator handles FMI 2.0 and 3.0 co-simulation FMUs)")
        self.fmi_version = int(version)
        if md.coSimulation is None:
            raise InputError(f"{path.name} has no co-simulation interface (model exchange only)")
        variables = {v.name: v for v in md.modelVariables}

        def lookup(names, what, causalities=None):
            names = list(names)
            out = []
            for n in names:
                v = variables.get(n)
                if v is None:
                    valid = sorted(k for k, w in variables.items() if w.type in REAL_TYPES
                                   and (causalities is None or w.causality in causalities))
                    raise ParameterError(f"{what} {n!r} is not a variable of {path.name}; "
                                         f"valid real ones: {valid}")
                if v.type not in REAL_TYPES or getattr(v, "dimensions", None):
                    raise ParameterError(f"{what} {n!r} of {path.name} is {v.type}"
                                         f"{' (an array)' if getattr(v, 'dimensions', None) else ''}, "
                                         "not a scalar Real/Float64")
                if causalities is not None and v.causality not in causalities:
                    raise ParameterError(f"{what} {n!r} of {path.name} has causality "
                                         f"{v.causality!r}; expected one of {causalities}")
                out.append(v.valueReference)
            return names, out

        self.control_names, self._u = lookup(controls, "control", ("input",))
        self.constraint_names, self._g = lookup(constraints, "constraint")
        self.output_names, self._y = lookup(outputs, "output")
        if not self.control_names:
            raise InputError("controls: give at least one FMU input")
        c = len(self.constraint_names)
        self.targets = np.zeros(c) if targets is None else np.asarray(targets, dtype=float).reshape(-1)
        if self.targets.shape != (c,):
            raise DimensionError(f"targets: expected shape ({c},) for {c} constraints but found "
                                 f"{np.shape(targets)}")
        if not np.all(np.isfinite(self.targets)):
            raise InputError(f"targets must be finite; got {self.targets}")
        self.period = float(period)
        self.constraint_kind = constraint_kind
        self.substeps = int(substeps)
        self.time = float(start_time)
        self.model_description = md
        self._lock = threading.Lock()
        self._tokens: list[weakref.finalize] = []

        unzipdir = fmpy.extract(str(path))
        self._cleanup_dir = weakref.finalize(self, shutil.rmtree, unzipdir, True)
        slave = fmpy.fmi2.FMU2Slave if self.fmi_version == 2 else fmpy.fmi3.FMU3Slave
        self._fmu = slave(guid=md.guid, unzipDirectory=unzipdir,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="rotortrim")
        fmu = self._fmu
        self._get_real, self._set_real = ((fmu.getReal, fmu.setReal) if self.fmi_version == 2
                                          else (fmu.getFloat64, fmu.setFloat64))
        self._open = False
        with self._fmi("instantiate"):
            fmu.instantiate()
        self._open = True
        self._free = weakref.finalize(self, _free_instance, fmu, self._tokens)
        if self.fmi_version == 2:
            with self._fmi("setupExperiment"):
                fmu.setupExperiment(startTime=self.time)
        for name, value in (parameters or {}).items():
            v = variables.get(name)
            if v is None:
                raise ParameterError(f"parameter {name!r} is not a variable of {path.name}; "
                                     f"valid: {sorted(variables)}")
            setter, cast = _setter(fmu, self.fmi_version, v.type)
            if setter is None:
                raise ParameterError(f"parameter {name!r} of {path.name} has type {v.type}, which "
                                     "FMUSimulator cannot set")
            with self._fmi(f"set {name}"):
                setter([v.valueReference], [cast(value)])
        with self._fmi("enterInitializationMode"):
            if self.fmi_version == 2:
                fmu.enterInitializationMode()
            else:
                fmu.enterInitializationMode(startTime=self.time)
        with self._fmi("exitInitializationMode"):
            fmu.exitInitializationMode()
        cs = md.coSimulation
        self.can_serialize = bool(cs.canSerializeFMUstate)
        if cs.canGetAndSetFMUstate:
            self.save, self.restore = self._save, self._restore

    def _fmi(self, what):
        return _FMICall(what, self)

    def advance(self, controls):
        """Run one period with the controls held; return (g, y).

        Parameters
        ----------
        controls : array_like, shape (m,)
            The FMU input values over this period, in the FMU's units.

        Returns
        -------
        g : ndarray, shape (c,)
            The constraint means over the period (see ``constraint_kind``).
        y : ndarray, shape (p,)
            The outputs at the period's end.
        """
        u = np.asarray(controls, dtype=float).reshape(-1) if np.ndim(controls) else None
        m = len(self.control_names)
        if u is None or u.shape != (m,):
            raise DimensionError(f"controls: expected shape ({m},) for {self.control_names} but "
                                 f"found {np.shape(controls)}")
        if not np.all(np.isfinite(u)):
            raise InputError(f"controls must be finite; got {u}")
        with self._lock:
            self._check_open()
            fmu, dt, t0 = self._fmu, self.period / self.substeps, self.time
            with self._fmi("set (controls)"):
                self._set_real(self._u, list(u))
            kind = self.constraint_kind
            if self._g and kind in ("integral", "sample"):
                with self._fmi("get (constraints)"):
                    g0 = np.array(self._get_real(self._g))
                acc = 0.5 * g0 if kind == "sample" else None
            for j in range(self.substeps):
                t = t0 + j * dt
                try:
                    r = fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
                    if self.fmi_version == 3 and any(r[:3]):
                        raise RuntimeError("it asked for event handling, termination or returned "
                                           f"early (eventHandlingNeeded, terminateSimulation, "
                                           f"earlyReturn = {r[:3]}), which FMUSimulator does not do")
                except Exception as exc:
                    self.time = t
                    raise FMUError(f"{self._name()}: doStep from t = {t} by {dt} failed ({exc}); "
                                   "its state is now undefined (restore a saved one)") from exc
                if self._g and kind == "sample":
                    with self._fmi("get (constraints)"):
                        gj = np.array(self._get_real(self._g))
                    acc = acc + (gj if j < self.substeps - 1 else 0.5 * gj)
            self.time = t0 + self.period
            with self._fmi("get (constraints, outputs)"):
                vals = np.array(self._get_real(self._g + self._y)) if (self._g or self._y) else np.zeros(0)
            c = len(self._g)
            gend, y = vals[:c], vals[c:]
            if not c:
                g = np.zeros(0)
            elif kind == "integral":
                g = (gend - g0) / self.period
            elif kind == "mean":
                g = gend
            else:
                g = acc / self.substeps
        if not (np.all(np.isfinite(g)) and np.all(np.isfinite(y))):
            raise SimulationDiverged(f"{self._name()}: non-finite constraint means or outputs at "
                                     f"t = {self.time}: g = {g}, y = {y}")
        return g, y

    def _save(self):
        """The FMU state now (get FMU state, serialized when the FMU can), with the time."""
        with self._lock:
            self._check_open()
            with self._fmi("getFMUState"):
                state = self._fmu.getFMUState()
            if self.can_serialize:
                try:
                    with self._fmi("serializeFMUState"):
                        data = self._fmu.serializeFMUState(state)
                finally:
                    with self._fmi("freeFMUState"):
                        self._fmu.freeFMUState(state)
                return _Token(self.time, data=data)
            token = _Token(self.time, handle=state)
            self._tokens[:] = [f for f in self._tokens if f.alive]
            self._tokens.append(weakref.finalize(token, _free_state, self._fmu, state))
            return token

    def _restore(self, token):
        """Return the FMU to a state from ``save()`` (of this instance, or of any instance of
        the same FMU when the token is serialized)."""
        if not isinstance(token, _Token):
            raise InputError(f"restore: expected a token from save(), got {type(token).__name__}")
        with self._lock:
            self._check_open()
            if token.data is not None:
                with self._fmi("deserializeFMUState"):
                    state = self._fmu.deserializeFMUState(token.data)
                try:
                    with self._fmi("setFMUState"):
                        self._fmu.setFMUState(state)
                finally:
                    with self._fmi("freeFMUState"):
                        self._fmu.freeFMUState(state)
            else:
                if token.handle is None:
                    raise InputError("restore: this token's FMU state was freed")
                with self._fmi("setFMUState"):
                    self._fmu.setFMUState(token.handle)
            self.time = token.time

    def _check_open(self):
        if not self._open:
            raise InputError(f"{self._name()} is closed")

    def _name(self):
        return f"FMU {self.model_description.modelName!r}"

    def close(self):
        """Free the saved states, the FMU instance and its extracted files (idempotent)."""
        with self._lock:
            if self._open:
                self._open = False
                self._free()
            self._cleanup_dir()

    def clone(self):
        """A new instance of the same FMU with the same settings, in this one's current state
        (through a serialized FMU state): for experiments in parallel."""
        return _rebuild(self._args, self._portable_token("clone"))

    def __reduce__(self):
        """Pickles (e.g. to a Dask worker that sees the same .fmu path) as its settings and its
        serialized current state."""
        return (_rebuild, (self._args, self._portable_token("pickle")))

    def _portable_token(self, what):
        if not (callable(getattr(self, "save", None)) and self.can_serialize):
            raise TypeError(f"cannot {what} {self._name()}: it does not declare both "
                            "canGetAndSetFMUstate and canSerializeFMUstate")
        return self.save()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return (f"FMUSimulator({self.model_description.modelName!r}, controls={self.control_names}, "
                f"constraints={self.constraint_names}, outputs={self.output_names}, "
                f"period={self.period})")


class _FMICall:
    """Context manager turning fmpy's exceptions into FMUError naming the call."""

    def __init__(self, what, sim):
        self.what, self.sim = what, sim

    def __enter__(self):
        return self

    def __exit__(self, typ, exc, tb):
        if exc is not None and not isinstance(exc, RotortrimError):
            raise FMUError(f"{self.sim._name()}: {self.what} failed: {exc}") from exc
        return False


def _rebuild(args, token):
    sim = FMUSimulator(**args)
    sim.restore(token)
    return sim


def _setter(fmu, version, typ):
    """(setter, cast) for a variable of FMI type ``typ``, or (None, None)."""
    if version == 2:
        name, cast = {"Real": ("setReal", float), "Integer": ("setInteger", int),
                      "Enumeration": ("setInteger", int), "Boolean": ("setBoolean", bool),
                      "String": ("setString", str)}.get(typ, (None, None))
    else:
        cast = (float if typ.startswith("Float") else int if "Int" in typ or typ == "Enumeration"
                else bool if typ == "Boolean" else str if typ == "String" else None)
        name = "setInt64" if typ == "Enumeration" else f"set{typ}"
    setter = getattr(fmu, name, None) if name and cast else None
    return setter, cast


def _free_state(fmu, state):
    try:
        fmu.freeFMUState(state)
    except Exception:  # the instance may be gone already; nothing left to free
        pass


def _free_instance(fmu, tokens):
    for f in tokens:  # the saved states first, while the instance that owns them exists
        f()
    tokens.clear()
    try:
        fmu.terminate()
    finally:
        fmu.freeInstance()
