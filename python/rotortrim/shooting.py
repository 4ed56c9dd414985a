"""Newton periodic shooting on the same period map and Jacobian: an independent cross-check of
the auto-pilot's trim."""

from __future__ import annotations

import numpy as np

from .errors import TrimNotConverged
from .jacobian import jacobian_full
from .results import TrimResult


def newton_trim(model, x, theta, *, tol=1e-6, max_iter=50, progress=None, **sampling):
    """Solve F(x0, Θ) = [x(τ) − x0; g − d] = 0 by Newton's method on the period map's Jacobian
    (least squares when there are more controls than constraints).

    A singular Jacobian (an unreachable target: the controls cannot move some constraint, or the
    orbit is not isolated) raises :class:`TrimNotConverged` naming the cause."""
    n = model.n_states
    v = np.concatenate([x, theta])
    errors, periodicity, history = [], [], []
    converged = False
    k = 0
    extra_periods = 0
    for k in range(1, max_iter + 1):
        jr = jacobian_full(model, v[:n], v[n:], **sampling)
        extra_periods += jr.periods - 1  # its base run is the iteration's period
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
            try:
                step = np.linalg.solve(jr.J, -F)
            except np.linalg.LinAlgError:
                raise TrimNotConverged(
                    f"Newton trim of '{model.name}': the Jacobian of [x(τ) − x0; g − d] is "
                    f"singular at iteration {k} (condition number "
                    f"{np.linalg.cond(jr.J):.2e}): the controls cannot reach the targets "
                    f"independently, or the periodic orbit is not isolated") from None
        else:
            step = np.linalg.lstsq(jr.J, -F, rcond=None)[0]
        v = v + step
    return TrimResult(
        model=model.name, method="newton", converged=converged, iterations=k,
        controls=v[n:].copy(), x0=v[:n].copy(), trim_errors=np.array(errors),
        periodicity=np.array(periodicity), control_history=np.array(history), tol=tol,
        control_names=model.control_names, constraint_names=model.constraint_names,
        state_names=model.state_names, parameters=model.parameters, measure="all",
        periods_flown=k, periods_jacobian=extra_periods, designs=0,
        quantities=model.quantities(),
    )
