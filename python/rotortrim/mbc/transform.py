"""The multiblade (Coleman) transformation of blade coordinates and of the whole model state.

Multiblade coordinates, for N ≥ 3 blades at azimuths ψ_k = Ωt + 2π(k−1)/N (ν_n below is the
cyclic order n = 1..⌊(N−1)/2⌋)::

    ξ_0  = (1/N) Σ_k ξ_k                         collective
    ξ_nc = (2/N) Σ_k ξ_k cos nψ_k                 cyclic, cosine
    ξ_ns = (2/N) Σ_k ξ_k sin nψ_k                 cyclic, sine
    ξ_d  = (1/N) Σ_k ξ_k (−1)^(k−1)               differential (even N only)
    ξ_k  = ξ_0 + Σ_n (ξ_nc cos nψ_k + ξ_ns sin nψ_k) + ξ_d (−1)^(k−1)

The parameters of the model (rotor speed Ω, blade count N, ...) are those of the core's model:
:func:`resolve` builds it (the registry's ground resonance model unless a :class:`Model` is given)
and returns its validated parameter values, so the ranges and defaults are the Rust model's.
"""

from __future__ import annotations

import numpy as np

from .. import models
from ..errors import InputError
from ..model import Model

__all__ = [
    "azimuths",
    "from_multiblade",
    "mbc_basis",
    "mbc_names",
    "mbc_to_model",
    "model_to_mbc",
    "resolve",
    "state_transformation",
    "to_multiblade",
]


def build(params: dict, model: Model | None = None) -> Model:
    """The core model with ``params`` changed from ``model``'s values.

    Parameters
    ----------
    params : dict
        Parameter values by their public names; each one replaces the model's.
    model : Model, optional
        The base model; default the registry's ground resonance model
        (:func:`rotortrim.models.ground_resonance`) at its defaults.

    Returns
    -------
    Model
        Validated by the core: unknown names, values outside their ranges, a non-integer blade
        count and a mass matrix that is not positive definite raise typed errors naming them.
    """
    if model is None:
        return models.ground_resonance(**params)
    if not isinstance(model, Model):
        raise InputError(f"model must be a rotortrim Model, found {type(model).__name__}")
    if not params:
        return model
    sets = model.constraints if isinstance(getattr(model, "constraints", None), str) else ""
    return models.get(model.name, constraints=sets or None, **{**model.parameters, **params})


def resolve(params: dict, *, need_mbc: bool = False, model: Model | None = None) -> dict:
    """The full parameter table of the model ``params`` describe, validated by the core.

    Returns the model's parameter values (defaults filled in) with the integer parameters ``N``
    and ``inoperative`` as ``int``. With ``need_mbc`` a rotor of fewer than 3 blades (no
    multiblade transformation) raises :class:`~rotortrim.errors.InputError`.
    """
    p = dict(build(params, model).parameters)
    for name in ("N", "inoperative"):
        p[name] = int(p[name])
    if need_mbc and p["N"] < 3:
        raise InputError(f"the multiblade transformation needs N >= 3 blades, got N = {p['N']}")
    return p


def azimuths(t: float, N: int = 4, Omega: float = 27.0) -> np.ndarray:
    """Blade azimuths ψ_k = Ωt + 2π(k−1)/N, k = 1..N (rad; ``t`` in s, ``Omega`` in rad/s)."""
    return Omega * t + 2 * np.pi * np.arange(N) / N


def mbc_names(N: int = 4) -> list[str]:
    """Names of the multiblade lag coordinates, in order: xi_0, xi_1c, xi_1s, ..., [xi_d]."""
    names = ["xi_0"]
    for n in range(1, (N - 1) // 2 + 1):
        names += [f"xi_{n}c", f"xi_{n}s"]
    if N % 2 == 0:
        names.append("xi_d")
    return names


def mbc_basis(psi: float, N: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """The multiblade basis at blade-1 azimuth ``psi`` (rad) and its ψ-derivative.

    Returns
    -------
    L, dL : ndarray, shape (N, N)
        ξ = L q with q the multiblade coordinates (order of :func:`mbc_names`), and
        dL/dψ, so that ξ̇ = L q̇ + Ω (dL/dψ) q. ``L⁻¹ = diag(1/N, 2/N, ..., 1/N) Lᵀ``.
    """
    if N < 3:
        raise InputError(f"the multiblade transformation needs N >= 3 blades, got N = {N}")
    psi_k = psi + 2 * np.pi * np.arange(N) / N
    cols, dcols = [np.ones(N)], [np.zeros(N)]
    for n in range(1, (N - 1) // 2 + 1):
        cols += [np.cos(n * psi_k), np.sin(n * psi_k)]
        dcols += [-n * np.sin(n * psi_k), n * np.cos(n * psi_k)]
    if N % 2 == 0:
        cols.append((-1.0) ** np.arange(N))
        dcols.append(np.zeros(N))
    return np.column_stack(cols), np.column_stack(dcols)


def _mbc_weights(N: int) -> np.ndarray:
    """diag of L⁻¹ Lᵀ⁻¹ scaling: 1/N for collective and differential, 2/N for cyclic."""
    w = np.full(N, 2.0 / N)
    w[0] = 1.0 / N
    if N % 2 == 0:
        w[-1] = 1.0 / N
    return w


def to_multiblade(xi, psi: float, xi_dot=None, Omega: float = 27.0):
    """Rotating blade coordinates → multiblade coordinates.

    q = L(ψ)⁻¹ ξ and q̇ = L⁻¹ (ξ̇ − Ω L'(ψ) q), with L from :func:`mbc_basis`.

    Parameters
    ----------
    xi : array_like, shape (N,) or (N, k)
        Blade lag angles ξ_1..ξ_N, rad.
    psi : float
        Azimuth of blade 1, rad.
    xi_dot : array_like, optional
        Lag rates, rad/s; when given the multiblade rates are returned too.
    Omega : float
        Rotor speed, rad/s (only for the rates).

    Returns
    -------
    q or (q, q_dot)
    """
    xi = np.asarray(xi)
    n_b = xi.shape[0]
    L, dL = mbc_basis(psi, n_b)
    Linv = _mbc_weights(n_b)[:, None] * L.T
    q = Linv @ xi
    if xi_dot is None:
        return q
    return q, Linv @ (np.asarray(xi_dot) - Omega * (dL @ q))


def from_multiblade(q, psi: float, q_dot=None, Omega: float = 27.0):
    """Multiblade coordinates → rotating blade coordinates: ξ = L q, ξ̇ = L q̇ + Ω L' q.

    Parameters and shapes as in :func:`to_multiblade` (``q`` of length N).
    """
    q = np.asarray(q)
    L, dL = mbc_basis(psi, q.shape[0])
    xi = L @ q
    if q_dot is None:
        return xi
    return xi, L @ np.asarray(q_dot) + Omega * (dL @ q)


def state_transformation(t: float, **params) -> np.ndarray:
    """The matrix T(t) with x_model = T(t) z_mbc (``t`` in s).

    x_model = (ξ_1..ξ_N, pitch, roll, ξ̇_1..ξ̇_N, pitch', roll'),
    z_mbc = (q, pitch, roll, q̇, pitch', roll'), q as in :func:`mbc_names`::

        T = [ diag(L, 1, 1)       0            ]
            [ Ω diag(L', 0, 0)    diag(L, 1, 1) ]

    T has period 2π/Ω; its inverse is :func:`model_to_mbc` applied to the identity.
    """
    p = resolve(params, need_mbc=True)
    return _transformation(t, p["N"], p["Omega"])


def _transformation(t: float, n: int, om: float) -> np.ndarray:
    L, dL = mbc_basis(om * t, n)
    m = n + 2
    T = np.zeros((2 * m, 2 * m))
    T[:n, :n] = L
    T[m : m + n, m : m + n] = L
    T[m : m + n, :n] = om * dL
    for j in (n, n + 1):
        T[j, j] = T[m + j, m + j] = 1.0
    return T


def model_to_mbc(x, t: float = 0.0, **params) -> np.ndarray:
    """Model state(s) at time ``t`` (s) → MBC state(s); ``x`` of shape (2N+4,) or (2N+4, k)."""
    return np.linalg.solve(state_transformation(t, **params), np.asarray(x))


def mbc_to_model(z, t: float = 0.0, **params) -> np.ndarray:
    """MBC state(s) → model state(s) at time ``t`` (s)."""
    return state_transformation(t, **params) @ np.asarray(z)
