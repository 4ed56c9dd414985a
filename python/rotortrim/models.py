"""The built-in models (implemented in Rust).

>>> import rotortrim
>>> m = rotortrim.models.flap(mu=0.3)
>>> m.n_states, m.control_names
(2, ['theta0', 'theta_s', 'theta_c'])

``get(name, **params)`` builds any of them by name; an unknown parameter is rejected with the
list of valid ones. ``catalogue()`` lists every model with its parameters and defaults.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import _core
from .errors import InputError, ParameterError
from .model import Model, builtin, builtin_names


@dataclass(frozen=True)
class ParameterInfo:
    name: str
    default: float | None  # None: derived from the other parameters
    minimum: float
    maximum: float
    doc: str


@dataclass(frozen=True)
class ModelInfo:
    name: str
    doc: str
    constraint_sets: list[str]  # the first is the default; empty when the model has one
    parameters: list[ParameterInfo]

    @property
    def variants(self) -> list[str]:
        """Deprecated name of :attr:`constraint_sets`."""
        return self.constraint_sets


def catalogue() -> list[ModelInfo]:
    """Every built-in model with its parameter table."""
    return [
        ModelInfo(name, doc, list(variants), [ParameterInfo(*p) for p in params])
        for name, doc, variants, params in _core.catalogue()
    ]


def names() -> list[str]:
    """The names of the built-in models."""
    return builtin_names()


def get(name: str, *, constraints: str | None = None, **params: float) -> Model:
    """Build the built-in model ``name`` with parameters ``params``.

    Parameters
    ----------
    name : str
        e.g. ``"flap"``, ``"flap-lag-torsion"``, ``"ground-resonance"``.
    constraints : str, optional
        The constraint set, for models that offer several (``"coning"`` or ``"thrust"`` for
        ``flap-lag-torsion``); default: the model's first.
    **params : float
        Parameter values by their public names (see ``rotortrim models``).
    """
    values = []
    for key, value in params.items():
        if isinstance(value, bool):
            raise InputError(f"parameter '{key}' must be a number; found {value!r}")
        try:
            values.append((key, float(value)))
        except (TypeError, ValueError):
            raise InputError(f"parameter '{key}' must be a number; found {value!r}") from None
    return builtin(name, constraints or "", dict(values))


def flap(**params: float) -> Model:
    """The rigid flapping blade in forward flight (models.md §0): 2 states, 3 controls.

    β'' + (γ/8)(1 + (4/3)μ sinψ)β' + [P + (γ/8)((4/3)μ cosψ + μ² sin2ψ)]β
    = (γ/8)[θ(1 + (8/3)μ sinψ + 2μ² sin²ψ) − λ(4/3 + 2μ sinψ)], θ = θ0 + θs sinψ + θc cosψ.

    Defaults: gamma=5, P=1.05², mu=0.3, CT=0.003, lam from momentum theory,
    beta0_target=(γ/P)(3CT/(4σa) + λ/48) with sigma=0.1, a=2π; beta1c_target=beta1s_target=0.
    """
    return get("flap", **params)


def flap_lag_torsion(constraints: str | None = None, **params: float) -> Model:
    """The paper's rigid flap-lag-torsion blade (6 states, 3 controls); see docs/flap_lag_torsion.md."""
    return get("flap-lag-torsion", constraints=constraints, **params)


def ground_resonance(**params: float) -> Model:
    """Hammond's four-bladed ground-resonance model (12 states, 1 control: base roll moment)."""
    return get("ground-resonance", **params)


__all__ = ["get", "catalogue", "names", "flap", "flap_lag_torsion", "ground_resonance",
           "ModelInfo", "ParameterInfo", "ParameterError"]
