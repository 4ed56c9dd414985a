"""The :class:`Model` handle shared by every function of rotortrim."""

from __future__ import annotations

import numpy as np

from . import _core
from ._validate import vector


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
    parameters : dict
        Parameter values after defaults and derived values (built-in models).
    """

    def __init__(self, core: _core.Model, *, variant: str = "", keepalive=None):
        self._core = core
        self.variant = variant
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

    @property
    def parameters(self) -> dict[str, float]:
        return dict(self._core.parameter_values())

    @property
    def z_names(self) -> list[str]:
        """Names of the components of Z = [Δx; e]: the states, then the constraints."""
        return self.state_names + self.constraint_names

    # your own equations ---------------------------------------------------------------------
    @staticmethod
    def from_python(rhs, **options) -> Model:
        """A model on Python functions ``rhs(t, x, theta)`` (and ``constraints``), plain or
        ``vectorized``; see :func:`rotortrim.user_model.from_python` for the options."""
        from .user_model import from_python

        return from_python(rhs, **options)

    @staticmethod
    def from_numba(rhs, **options) -> Model:
        """A model on numba ``@cfunc``\\ s ``int32(float64, float64*, float64*, float64*)``
        called natively; see :func:`rotortrim.user_model.from_numba` for the options."""
        from .user_model import from_numba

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
        extra = f", constraints={self.variant!r}" if self.variant else ""
        return (
            f"Model({self.name!r}{extra}: {self.n_states} states, {self.n_controls} controls, "
            f"{self.n_constraints} constraints, T={self.period:.6g})"
        )

    def __reduce__(self):
        # Built-in models travel to worker processes (sweeps) by name and parameters.
        from . import models

        if self.name not in models.names():
            raise TypeError(f"model {self.name!r} is not built in and cannot be pickled")
        return (_rebuild, (self.name, self.variant, self.parameters))


def as_model(model) -> Model:
    """Accept a :class:`Model`, a built-in model name, or a core handle."""
    if isinstance(model, Model):
        return model
    if isinstance(model, str):
        from . import models

        return models.get(model)
    if isinstance(model, _core.Model):
        return Model(model)
    raise TypeError(f"expected a rotortrim Model or a model name, found {type(model).__name__}")


def _rebuild(name: str, variant: str, params: dict) -> Model:
    from . import models

    return models.get(name, constraints=variant or None, **params)
