"""Floquet analysis of a periodic orbit: multipliers, exponents, frequencies, damping, labels."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._validate import any_matrix, matrix, positive_float, vector
from .errors import InputError, TrimNotConverged
from .jacobian import jacobian_full
from .model import as_model
from .period_map import check_steps


def stem(name: str) -> str:
    """The group stem of a state name: ``beta1_dot`` → ``beta``."""
    base = name[:-4] if name.endswith("_dot") else name
    return base.rstrip("0123456789") or base


@dataclass
class FloquetResult:
    """Floquet multipliers Λ = eig(Φ) of a periodic orbit, largest modulus first.

    The exponents are η = ln(Λ)/τ: ``damping`` = −Re η (1/time; positive is damped) and
    ``frequencies`` = Im η, the principal value in (−π/τ, π/τ]; the true frequency is
    ``frequencies + k * frequency_ambiguity`` for an unknown integer k (2π/τ per sample).
    """

    multipliers: np.ndarray
    exponents: np.ndarray
    eigenvectors: np.ndarray
    monodromy: np.ndarray
    interval: float
    state_names: list[str]
    x0: np.ndarray | None = None
    controls: np.ndarray | None = None
    labels: list[str] = field(default_factory=list)
    groups: list[str] = field(default_factory=list)  # the mode group of each state
    rate_unit: str = "1/time"  # of the exponents, damping and frequencies
    periods: int = 0  # sampling intervals simulated for the analysis (orbit search included)

    @property
    def modulus(self) -> np.ndarray:
        return np.abs(self.multipliers)

    @property
    def spectral_radius(self) -> float:
        return float(self.modulus.max()) if self.modulus.size else 0.0

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    @property
    def frequencies(self) -> np.ndarray:
        return self.exponents.imag

    @property
    def damping(self) -> np.ndarray:
        return -self.exponents.real

    @property
    def frequency_ambiguity(self) -> float:
        return 2 * np.pi / self.interval

    def participation(self) -> list[dict[str, float]]:
        """For each mode, the share of |eigenvector|² in each group of states (flap, lag, …)."""
        groups = self.groups or [stem(n) for n in self.state_names]
        names = list(dict.fromkeys(groups))  # in order of first appearance
        index = {g: i for i, g in enumerate(names)}
        rows = np.array([index[g] for g in groups], dtype=int)
        w = np.abs(self.eigenvectors) ** 2  # (states, modes)
        shares = np.zeros((len(names), w.shape[1]))
        np.add.at(shares, rows, w)  # vectorized: O(n²) in NumPy, not in Python
        totals = shares.sum(axis=0)
        totals[totals == 0] = 1.0
        shares /= totals
        return [{g: float(shares[i, k]) for i, g in enumerate(names)}
                for k in range(w.shape[1])]

    def to_dict(self) -> dict:
        return {
            "interval": self.interval,
            "multipliers": [[float(z.real), float(z.imag)] for z in self.multipliers],
            "modulus": self.modulus.tolist(),
            "exponents": [[float(z.real), float(z.imag)] for z in self.exponents],
            "damping": self.damping.tolist(),
            "frequencies": self.frequencies.tolist(),
            "frequency_ambiguity": self.frequency_ambiguity,
            "labels": list(self.labels),
            "spectral_radius": self.spectral_radius,
            "stable": self.stable,
            "rate_unit": self.rate_unit,
        }

    def table(self, time_unit: str | None = None) -> str:
        """A text table of the modes (rates in ``time_unit``, default :attr:`rate_unit`)."""
        time_unit = self.rate_unit if time_unit is None else time_unit
        rows = [f"{'mode':>4} {'label':<8} {'|Λ|':>10} {'Λ':>26} {'damping':>12} {'frequency':>12}"]
        for k, z in enumerate(self.multipliers):
            lab = self.labels[k] if k < len(self.labels) else ""
            rows.append(
                f"{k + 1:>4} {lab:<8} {abs(z):>10.6f} {z.real:>12.6f}{z.imag:+12.6f}i "
                f"{self.damping[k]:>12.6f} {self.frequencies[k]:>12.6f}"
            )
        rows.append(
            f"damping = -Re(ln Λ)/τ and frequency = Im(ln Λ)/τ in {time_unit}; frequencies are "
            f"known only modulo {self.frequency_ambiguity:.6g} (2π/τ, τ = {self.interval:.6g})."
        )
        return "\n".join(rows)


def floquet_of_monodromy(phi, interval: float, state_names=None, *, groups=None,
                         rate_unit: str = "1/time") -> FloquetResult:
    """Decompose a monodromy matrix Φ sampled over ``interval``; ``groups`` (one per state, e.g.
    a model's ``state_groups``) label the modes by where their eigenvectors live (default: the
    stems of the state names)."""
    phi = any_matrix(phi, "monodromy matrix")
    phi = matrix(phi, (phi.shape[0], phi.shape[0]), "monodromy matrix")
    interval = positive_float(interval, "interval")
    mult, vecs, expo = _core.floquet(phi, interval)
    names = list(state_names) if state_names is not None else [f"x{i}" for i in range(len(mult))]
    groups = list(groups) if groups is not None else [stem(n) for n in names]
    if len(groups) != len(names):
        raise InputError(f"groups has {len(groups)} entries for {len(names)} states")
    res = FloquetResult(mult, expo, vecs, phi, float(interval), names, groups=groups,
                        rate_unit=rate_unit)
    res.labels = [max(p, key=p.get) if p else "" for p in res.participation()]
    return res


def periodic_orbit(model, controls, x0=None, *, tol=1e-11, max_iter=30, **sampling) -> np.ndarray:
    """The initial state of the periodic orbit at fixed controls, by Newton shooting on x."""
    return shoot_orbit(model, controls, x0, tol=tol, max_iter=max_iter, **sampling)[0]


def shoot_orbit(model, controls, x0=None, *, tol=1e-11, max_iter=30, **sampling):
    """Newton shooting on x(τ) − x0 = 0 at fixed controls: (x0 of the orbit, its last Jacobian,
    the sampling intervals simulated). The one periodic-orbit search of rotortrim."""
    model = as_model(model)
    n = model.n_states
    x = np.zeros(n) if x0 is None else vector(x0, n, "x0")
    th = vector(controls, model.n_controls, "controls")
    periods = 0
    for _ in range(max_iter):
        jr = jacobian_full(model, x, th, **sampling)
        periods += jr.periods
        r = jr.F[:n]
        if np.max(np.abs(r), initial=0.0) < tol * max(1.0, np.max(np.abs(x), initial=0.0)):
            return x, jr, periods
        try:
            x = x - np.linalg.solve(jr.J[:n, :n], r)
        except np.linalg.LinAlgError:
            raise TrimNotConverged(
                f"model '{model.name}' has no isolated periodic orbit at these controls: "
                f"Φ − I is singular (a Floquet multiplier equals 1), so x(τ) = x0 does not fix "
                f"x0") from None
    raise TrimNotConverged(f"no periodic orbit found within {max_iter} Newton iterations")


def floquet(model, *, controls=None, x0=None, steps_per_period=None, samples_per_period=1,
            find_orbit=True, difference="auto") -> FloquetResult:
    """Floquet analysis of the periodic orbit of ``model`` at fixed ``controls``.

    Parameters
    ----------
    model : Model or str
    controls : array (m,), optional
        The controls (e.g. a trim's); default zeros.
    x0 : array (n,), optional
        A point on the orbit. If ``find_orbit`` (default), Newton shooting from ``x0`` (or 0)
        first converges onto the periodic orbit.
    steps_per_period, samples_per_period : int, optional
        RK4 steps per period; samples per period (blade passages) — the multipliers are then
        those of one passage.
    difference : {"auto", "exact", "central", "forward"}
        How the monodromy is computed; "auto" (default): exact when the model provides it
        (resolves multipliers down to ~1e-15), else central differences (~1e-10).
    """
    model = as_model(model)
    sampling = dict(steps_per_period=steps_per_period, samples_per_period=samples_per_period,
                    difference=difference)
    th = np.zeros(model.n_controls) if controls is None else vector(controls, model.n_controls,
                                                                    "controls")
    check_steps(model, steps_per_period, th)
    periods = 0
    if find_orbit:
        x, jr, periods = shoot_orbit(model, th, x0, **sampling)
    else:
        x = np.zeros(model.n_states) if x0 is None else vector(x0, model.n_states, "x0")
        jr = jacobian_full(model, x, th, **sampling)
        periods = jr.periods
    res = floquet_of_monodromy(jr.monodromy(model.n_states), model.period / samples_per_period,
                               model.state_names, groups=model.state_groups,
                               rate_unit=model.rate_unit)
    res.x0, res.controls, res.periods = x, th, periods
    return res
