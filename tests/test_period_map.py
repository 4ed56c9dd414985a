"""Step 1, the period map: one period of the RK4 integration, x(T) and the constraint averages,
on closed forms and on any input (a result or a typed error)."""

from __future__ import annotations

import math

import numpy as np
import rotortrim
from _helpers import SETTINGS, arrays, outcome, shapes
from hypothesis import given
from hypothesis import strategies as st
from rotortrim import Model

FLAP = rotortrim.models.flap()
TWO_PI = 2.0 * math.pi


def test_returns_may_be_lists_tuples_and_ints():
    m = Model.from_python(lambda t, x, th: [x[1], -x[0]], n_states=2, n_controls=0,
                          period=TWO_PI, steps_per_period=256)
    x1, g = rotortrim.period_map(m, [1.0, 0.0], [])
    np.testing.assert_allclose(x1, [1.0, 0.0], atol=1e-7)  # oscillator: one period, RK4 O(h⁴)
    assert g.shape == (0,)
    m = Model.from_python(lambda t, x, th: (0, 1), n_states=2, n_controls=0, period=1.0)
    np.testing.assert_allclose(rotortrim.period_map(m, [0, 0], [])[0], [0, 1], atol=1e-14)
    m = Model.from_python(lambda t, x, th: -x[0], n_states=1, n_controls=0, period=1.0)
    np.testing.assert_allclose(rotortrim.period_map(m, [1.0], [])[0], [math.exp(-1)], atol=1e-9)


@SETTINGS
@given(x0=arrays(shapes(1, 4)), controls=arrays(shapes(1, 4)),
       steps=st.none() | st.integers(-2, 64), samples=st.integers(-1, 3))
def test_period_map_on_anything(x0, controls, steps, samples):
    out = outcome(rotortrim.period_map, FLAP, x0, controls, steps_per_period=steps,
                  samples_per_period=samples)
    if out is not None:
        x1, g = out
        assert x1.shape == (2,) and g.shape == (3,)
        assert np.all(np.isfinite(x1)) and np.all(np.isfinite(g))
