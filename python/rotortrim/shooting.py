"""Newton periodic shooting on the same period map and Jacobian: an independent cross-check of
the auto-pilot's trim."""

from __future__ import annotations

import numpy as np

from .results import TrimResult
from .simulate import jacobian_full


def newton_trim(model, x, theta, *, tol=1e-6, max_iter=50, progress=None, **sampling):
    """Solve F(x0, Θ) = [x(τ) − x0; g − d] = 0 by Newton's method with the finite-difference
    Jacobian (least squares when there are more controls than constraints)."""
    n, m = model.n_states, model.n_controls
    v = np.concatenate([x, theta])
    errors, periodicity, history = [], [], []
    converged = False
    k = 0
    for k in range(1, max_iter + 1):
        jr = jacobian_full(model, v[:n], v[n:], **sampling)
        F = jr.F
        errors.append(F[n:])
        periodicity.append(float(np.max(np.abs(F[:n]), initial=0.0)))
        history.append(v[n:].copy())
        level = float(np.max(np.abs(F)))
        if progress is not None:
            progress(k, max_iter, level)
        if level < tol:
            converged = True
            break
        if jr.J.shape[0] == jr.J.shape[1]:
            step = np.linalg.solve(jr.J, -F)
        else:
            step = np.linalg.lstsq(jr.J, -F, rcond=None)[0]
        v = v + step
    return TrimResult(
        model=model.name, method="newton", converged=converged, iterations=k,
        controls=v[n:].copy(), x0=v[:n].copy(), trim_errors=np.array(errors),
        periodicity=np.array(periodicity), control_history=np.array(history), tol=tol,
        control_names=model.control_names, constraint_names=model.constraint_names,
        state_names=model.state_names, parameters=model.parameters, measure="all",
        periods_simulated=k * (2 * (n + m) + 1),
    )
