"""Stabilize: the discrete loop on an unstable periodic system without trim constraints (the
flap's Mathieu-type instability at μ = 1, and a user Mathieu oscillator)."""

from __future__ import annotations

import math

import numpy as np
import rotortrim
from _helpers import mathieu
from rotortrim import Model


def test_stabilize_unstable_linear_periodic_system():
    """The flapping blade at μ = 1 with a Lock number of 50 has a parametric (Mathieu-type) flap
    instability: a real multiplier outside the unit circle. Stabilize it with the pitch inputs
    held constant over each revolution."""
    m = rotortrim.models.get("flap", gamma=50.0, mu=1.0)
    open_loop = rotortrim.floquet(m)
    assert open_loop.spectral_radius > 1.0
    x0 = np.array([0.05, 0.0])
    free = rotortrim.stabilize(m, x0=x0, periods=15, control=False)
    ctl = rotortrim.stabilize(m, x0=x0, periods=15)
    assert free.periodicity[-1] > free.periodicity[0]
    assert ctl.converged and ctl.periodicity[-1] < 1e-8
    assert ctl.spectral_radius_closed < 1
    # the control is held constant over each period: a staircase
    per = len(ctl.t) // 15
    assert np.all(np.diff(ctl.u[1:per, 0]) == 0)


def test_stabilize_user_model():
    m = Model.from_python(mathieu, n_states=2, n_controls=1, period=math.pi,
                          steps_per_period=200, state_names=["x", "x_dot"])
    free = rotortrim.stabilize(m, x0=[0.1, 0.0], periods=20, control=False)
    ctl = rotortrim.stabilize(m, x0=[0.1, 0.0], periods=40)
    assert free.periodicity[-1] > free.periodicity[0]
    assert ctl.spectral_radius_closed < 1 < ctl.spectral_radius_open
    assert ctl.converged and ctl.periodicity[-1] < 1e-8
    measured = rotortrim.stabilize(m, x0=[0.1, 0.0], periods=60, measure=["x"])
    assert measured.converged
