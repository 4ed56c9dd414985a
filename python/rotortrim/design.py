"""The auto-pilot's design: from a Jacobian of the period map to the discrete model of Eq. (11),
the controller gain G and, when not everything is measured, the observer gain L and its
estimator. One object, re-designed whenever a strategy brings a new Jacobian.

The prescribed rate
-------------------
The paper designs with unit weights and notes that convergence "could be improved by other
weighting factors". A weight that a user can reason about is the *rate*: ``rate=α`` solves the
Riccati equation for (A/α, B/α) instead of (A, B). The gain it gives places every closed-loop
eigenvalue of A − BG inside the circle |z| < α (the scaled closed loop (A − BG)/α is stable), so
that the error of the linearized loop shrinks at least as fast as α^k. α = 1 is the paper's
design; α = 0.9 asks for at least 10 % per period. A smaller α asks for larger gains: too small,
and the nonlinear loop overshoots (or no gain exists: a mode that the controls cannot reach and
that decays slower than α makes (A/α, B/α) not stabilizable, which is reported). The observer's
``observer_rate`` does the same for the error dynamics E_k = (A − LCA) E_{k−1}.
"""

from __future__ import annotations

import numpy as np

from .discrete import discrete_model
from .errors import InputError, RiccatiError
from .observer import Estimator
from .riccati import dlqr, observer_gain


def _rate(value, what: str) -> float:
    rate = float(value)
    if not (np.isfinite(rate) and 0.0 < rate <= 1.0):
        raise InputError(f"{what} must be in (0, 1] (every closed-loop eigenvalue inside |z| < "
                         f"{what}); found {value!r}")
    return rate


class Design:
    """G (and L) designed from a Jacobian J of F = [x(τ) − x0; g − d] w.r.t. [x0; Θ].

    Parameters
    ----------
    n_states : int
    Q, R : arrays or None
        Riccati weights on Z and ΔΘ (default identity, the paper's unit weights).
    C : array or None
        The measurement matrix of Y = C Z (None: everything measured).
    observer : {"current", "paper"}
    rate, observer_rate : float in (0, 1]
        The prescribed rates (see the module's docstring); 1 is the paper's design.
    names : list of str, optional
        The names of Z's components, for the messages of an undetectable observer.
    """

    def __init__(self, n_states: int, *, Q=None, R=None, C=None, observer="current", rate=1.0,
                 observer_rate=1.0, names=None):
        self.n = n_states
        self.names = names  # of Z's components, for messages
        self.Q, self.R, self.C, self.kind = Q, R, C, observer
        self.rate = _rate(rate, "rate")
        self.observer_rate = _rate(observer_rate, "observer_rate")
        self.designs = 0
        self.A = self.B = self.G = self.L = self.lqr = None
        self.estimator: Estimator | None = None

    def update(self, J) -> None:
        """Re-design from the Jacobian ``J``: Eq. (11), then G and (with an observer) L."""
        A, B = discrete_model(J, self.n)
        a = self.rate
        try:
            lqr = dlqr(A / a, B / a, self.Q, self.R)
        except RiccatiError as exc:
            if a < 1.0:
                exc.add_note(f"with rate={a:g}: the DARE is solved for (A/{a:g}, B/{a:g}); a "
                             f"mode the controls cannot reach must decay faster than {a:g} per "
                             f"period; try a rate closer to 1")
            raise
        L = None
        if self.C is not None:
            b = self.observer_rate
            L = observer_gain(A / b, self.C, names=self.names).L
            if self.estimator is None:
                self.estimator = Estimator(A, B, self.C, L, self.kind)
            else:
                self.estimator.retune(A, B, L)
        self.A, self.B, self.G, self.L, self.lqr = A, B, lqr.G, L, lqr
        self.designs += 1

    @property
    def closed_loop_radius(self) -> float:
        """ρ(A − BG) of the current design."""
        return float(np.max(np.abs(np.linalg.eigvals(self.A - self.B @ self.G))))

    def summary(self) -> dict:
        out = {"closed_loop_spectral_radius": self.closed_loop_radius,
               "gain_max": float(np.abs(self.G).max()), "rate": self.rate}
        if self.estimator is not None:
            out["observer_spectral_radius"] = float(
                np.max(np.abs(np.linalg.eigvals(self.estimator.Ac))))
            out["observer_rate"] = self.observer_rate
        return out
