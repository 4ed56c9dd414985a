"""The scalable `ring` model: trimmed by the auto-pilot with unit weights at n = 10 and 200, and
its parameter check."""

import numpy as np
import pytest
import rotortrim


@pytest.mark.parametrize("n", [10, 200])
def test_ring_is_trimmed_by_the_autopilot_with_unit_weights(n):
    m = rotortrim.models.get("ring", n=n)
    assert (m.n_states, m.n_controls, m.n_constraints) == (n, 3, 3)
    r = rotortrim.trim(m)
    assert r.converged and r.iterations < 60
    assert r.floquet.spectral_radius < 0.6
    x, g = rotortrim.period_map(m, r.x0, r.controls)
    assert np.max(np.abs(g - m.targets)) < 1e-6 and np.max(np.abs(x - r.x0)) < 1e-6


def test_ring_rejects_odd_n():
    with pytest.raises(rotortrim.RotortrimError, match="even integer"):
        rotortrim.models.get("ring", n=11)
