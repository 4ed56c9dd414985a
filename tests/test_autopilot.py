"""The auto-pilot (the trim loop): from zero like the paper, against Newton shooting, exact and
central Jacobians, non-convergence, the result's JSON and plot, and any trim option."""

from __future__ import annotations

import json

import numpy as np
import pytest
import rotortrim
from _helpers import arrays, mixed_float, outcome, shapes
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

FLAP = rotortrim.models.flap()


@pytest.mark.parametrize("measure", ["all", "trim-errors"])
def test_autopilot_trims_from_zero_like_the_paper(flap, measure):
    res = rotortrim.trim(flap, measure=measure, tol=1e-8, max_periods=200)
    assert res.converged
    assert res.periods_to(1e-3) <= 25  # "about 20 periods" with unit weights
    assert np.max(np.abs(res.trim_errors[-1])) < 1e-8
    assert res.floquet.stable
    newton = rotortrim.trim(flap, method="newton", tol=1e-12)
    assert newton.converged and newton.iterations <= 4
    np.testing.assert_allclose(res.controls, newton.controls, atol=1e-6)
    np.testing.assert_allclose(res.x0, newton.x0, atol=1e-6)
    # the orbit is periodic and meets the constraints
    x1, g = rotortrim.period_map(flap, newton.x0, newton.controls)
    np.testing.assert_allclose(x1, newton.x0, atol=1e-11)
    np.testing.assert_allclose(g, flap.targets, atol=1e-11)


def test_trim_result_json(flap, tmp_path):
    res = rotortrim.trim(flap)
    d = json.loads(res.to_json(tmp_path / "t.json"))
    for key in ("converged", "iterations", "controls", "x0", "trim_errors", "periodicity",
                "control_history", "floquet"):
        assert key in d
    assert len(d["trim_errors"]) == d["iterations"] == len(d["periodicity"])
    mults = d["floquet"]["multipliers"]
    mod = [np.hypot(*z) for z in mults]
    assert mod == sorted(mod, reverse=True)
    assert all(len(z) == 2 for z in mults)
    fig = res.plot(tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 10_000
    assert len(fig.axes) == 3  # trim errors, controls, convergence on a log scale


def test_not_converged_is_reported(flap):
    res = rotortrim.trim(flap, max_periods=3)
    assert not res.converged and res.iterations == 3 and len(res.trim_errors) == 3
    with pytest.raises(rotortrim.TrimNotConverged) as exc:
        rotortrim.trim(flap, max_periods=3, raise_on_failure=True)
    assert exc.value.result.iterations == 3


def test_trim_exact_and_central_agree():
    m = rotortrim.models.flap_lag_torsion()
    a = rotortrim.trim(m, difference="exact", tol=1e-9)
    b = rotortrim.trim(m, difference="central", tol=1e-9)
    n = rotortrim.trim(m, method="newton", tol=1e-10)
    assert a.converged and b.converged and n.converged
    assert np.max(np.abs(a.controls - n.controls)) < 1e-7
    assert np.max(np.abs(b.controls - n.controls)) < 1e-7
    assert np.allclose(np.sort(np.abs(a.floquet.multipliers)),
                       np.sort(np.abs(b.floquet.multipliers)), atol=1e-8)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(controls0=st.none() | arrays(shapes(1, 4)), x0=st.none() | arrays(shapes(1, 3)),
       max_periods=st.integers(-1, 6), tol=mixed_float,
       measure=st.sampled_from([None, "all", "trim-errors", "beta0,beta1c", "nothing"]),
       R=st.none() | st.floats(-1, 10), method=st.sampled_from(["autopilot", "newton"]))
def test_trim_on_anything(controls0, x0, max_periods, tol, measure, R, method):
    res = outcome(rotortrim.trim, FLAP, controls0=controls0, x0=x0, max_periods=max_periods,
                  tol=tol, measure=measure, R=R, method=method, steps_per_period=32,
                  floquet=False)
    if res is not None:
        assert 1 <= res.iterations <= max_periods
        assert np.all(np.isfinite(res.controls))
        if res.converged:
            assert res.error_level[-1] < tol
