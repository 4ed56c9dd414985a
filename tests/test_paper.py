"""The paper's flap-lag-torsion cases (Figs. 1 and 2) and the `rotortrim paper` job."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import rotortrim
from rotortrim.paper import UNSTABLE


@pytest.fixture(scope="module")
def newton_case1():
    return rotortrim.trim(rotortrim.models.flap_lag_torsion(), method="newton", tol=1e-10)


@pytest.mark.parametrize("measure", ["all", "trim-errors"])
def test_cases_1_and_2_trim_from_zero_like_the_paper(measure, newton_case1):
    res = rotortrim.trim(rotortrim.models.flap_lag_torsion(), measure=measure, tol=1e-6)
    assert res.converged
    assert res.periods_to(1e-3) <= 25  # "after about 20 iterations, the system is trimmed"
    assert res.floquet.stable  # the baseline is inherently stable
    np.testing.assert_allclose(res.controls, newton_case1.controls, atol=1e-5)
    np.testing.assert_allclose(res.x0, newton_case1.x0, atol=1e-5)
    tight = rotortrim.trim(rotortrim.models.flap_lag_torsion(), measure=measure, tol=1e-9,
                           max_periods=300, floquet=False)
    np.testing.assert_allclose(tight.controls, newton_case1.controls, atol=1e-6)


def test_case3_has_a_lag_pair_outside_the_unit_circle():
    res = rotortrim.trim(rotortrim.models.flap_lag_torsion(**UNSTABLE), method="newton",
                         tol=1e-10)
    assert res.converged
    fl = res.floquet
    outside = [(z, lab) for z, lab in zip(fl.multipliers, fl.labels) if abs(z) > 1]
    assert len(outside) == 2 and all(lab == "lag" for _, lab in outside)
    assert abs(outside[0][0].imag) > 0 and np.isclose(outside[0][0], np.conj(outside[1][0]))


#: The packages of the optional extras (test, dask, numba, parquet, fmu, bench): the main job
#: must run without them, after the README's bare ``pip install .``.
EXTRAS_ONLY = ["scipy", "control", "sympy", "hypothesis", "dask", "distributed", "numba",
               "threadpoolctl", "pyarrow", "fmpy", "slycot", "pytest", "ruff"]

BLOCKER = """
import importlib.abc, sys
BLOCKED = set({blocked!r})
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"{{name}} is not installed (blocked: not a main dependency)")
        return None
sys.meta_path.insert(0, Block())
"""


def test_paper_job_writes_figures_and_table(tmp_path):
    """The main job with the main dependencies only (every optional extra blocked), as after
    the README's ``pip install .``; the scheduled case-3 runs beside the paper's."""
    from pathlib import Path

    import tomllib

    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]
    main = {d.split(">")[0].split("=")[0].split("[")[0].strip() for d in project["dependencies"]}
    assert "matplotlib" in main and not main & set(EXTRAS_ONLY)  # the job makes figures
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(BLOCKER.format(blocked=EXTRAS_ONLY))
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg",
           "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    probe = subprocess.run([sys.executable, "-c", "import scipy"], env=env, capture_output=True,
                           text=True)
    assert probe.returncode != 0 and "blocked" in probe.stderr  # the blocker works
    p = subprocess.run([sys.executable, "-m", "rotortrim.cli", "paper", "--out", str(out)],
                       capture_output=True, text=True, timeout=900, env=env)
    assert p.returncode == 0, p.stderr
    tmp_path = out
    for name in ("fig1_case1.png", "fig1b_case2_vs_case1.png", "fig2_case3.png",
                 "fig3_ground_resonance_controlled.png", "fig4_ground_resonance_free.png",
                 "case1.json", "case3.json", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0, name
    s = json.loads((tmp_path / "summary.json").read_text())
    rows = {r["case"]: r for r in s["flap_lag_torsion"]}
    assert rows["case1"]["converged"] and rows["case2"]["converged"]
    assert rows["case3"]["max_lag_multiplier"] > 1
    assert "case1" in p.stdout and "to 1e-3" in p.stdout
    gr = s["ground_resonance"]  # stdout states the settling criterion that Fig. 3 marks
    assert f"max|Δx| < {gr['tol']:g} from period {gr['settled_period']}" in p.stdout
    hidden = s["hidden_states"]  # the black-box runs agree with the full-state ones
    assert hidden["case1"]["converged"] and hidden["case1"]["minus_newton"] < 1e-6
    h = hidden["ground_resonance"]
    assert h["converged"]
    assert abs(h["identified_max_multiplier"] - h["full_state_max_multiplier"]) < 1e-3
    assert "hidden states" in p.stdout and (tmp_path / "hidden_ground_resonance.json").exists()
    for key, bound in (("case3-all-scheduled", 45), ("case3-scheduled", 60)):
        assert rows[key]["converged"] and rows[key]["periods_to_1e-6"] <= bound
        assert rows[key]["periods_jacobian"] == 0 and rows[key]["designs"] > 1
        assert key in p.stdout
