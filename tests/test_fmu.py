"""Issue 12 case d: FMI 2.0 and 3.0 co-simulation FMUs compiled here from tests/fmu/ (the
delayed-inflow blade of examples/05 with its own RK4, history buffer and get/set FMU state, in
blade_core.h; delayed_blade.c and delayed_blade_fmi3.c the two FMI wrappers) with the FMI headers
fmpy ships and the system C compiler, driven through rotortrim.fmu.FMUSimulator and compared
with the Python version of the same blade."""

from __future__ import annotations

import math
import pickle
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from _helpers import assert_same_periods, load_script

fmpy = pytest.importorskip("fmpy", reason="fmpy is not installed (pip install 'rotortrim[fmu]')")

from rotortrim.blackbox import trim_black_box  # noqa: E402
from rotortrim.errors import DimensionError, InputError, ParameterError  # noqa: E402
from rotortrim.fmu import FMUError, FMUSimulator  # noqa: E402
from rotortrim.simulator import Simulator, check_simulator  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "tests" / "fmu"
CC = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")



ex = load_script("delayed_inflow_blade", "examples/05_delayed_inflow_blade.py")
hb = load_script("delayed_blade_harmonic_balance", "tools/delayed_blade_harmonic_balance.py")

CONTROLS = ["theta0", "theta_s", "theta_c"]
CONSTRAINTS = ["int_beta", "int_2beta_cos", "int_2beta_sin"]


# FMI version: (C source, directory of modelDescription.xml, binaries folder name)
BUILDS = {"2.0": ("delayed_blade.c", SRC, fmpy.platform),
          "3.0": ("delayed_blade_fmi3.c", SRC / "fmi3", fmpy.platform_tuple)}


@pytest.fixture(scope="module", params=sorted(BUILDS), ids=lambda v: f"fmi{v}")
def fmu_path(request, tmp_path_factory):
    if CC is None:
        pytest.skip("no C compiler (cc, gcc or clang) on PATH: cannot build the test FMU")
    if sys.platform.startswith("win"):
        pytest.skip("building the test FMU is scripted for POSIX compilers only")
    source, md_dir, platform = BUILDS[request.param]
    include = Path(fmpy.__file__).parent / "c-code"
    header = f"fmi{request.param[0]}Functions.h"
    assert (include / header).is_file(), f"fmpy ships no {header} in {include}"
    work = tmp_path_factory.mktemp(f"fmu{request.param[0]}")
    binaries = work / "binaries" / platform
    binaries.mkdir(parents=True)
    lib = binaries / ("delayed_blade" + fmpy.sharedLibraryExtension)
    cmd = [CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
           f"-I{include}", str(SRC / source), "-o", str(lib), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, f"{' '.join(cmd)}\n{r.stdout}\n{r.stderr}"
    path = work / "delayed_blade.fmu"
    with zipfile.ZipFile(path, "w") as z:
        z.write(md_dir / "modelDescription.xml", "modelDescription.xml")
        z.write(lib, f"binaries/{platform}/{lib.name}")
    return path


def _fmu(path, k_lambda=0.5, n=256, outputs=("beta", "beta_dot"), **kw):
    kw.setdefault("constraints", CONSTRAINTS)
    kw.setdefault("targets", ex.TARGETS)
    return FMUSimulator(path, controls=CONTROLS, outputs=list(outputs), period=2 * math.pi,
                        parameters={"k_lambda": k_lambda, "steps_per_period": n}, **kw)


def test_the_fmu_validates(fmu_path):
    """fmpy's own checks of the model description (schema, structure) find nothing."""
    md = fmpy.read_model_description(str(fmu_path), validate=True)
    assert md.coSimulation.canGetAndSetFMUstate and md.fmiVersion in BUILDS
    with _fmu(fmu_path) as fm:
        assert fm.fmi_version == int(md.fmiVersion[0])
        assert isinstance(fm, Simulator) and check_simulator(fm) is fm
    # Simulator.from_fmu is the same adapter.
    with Simulator.from_fmu(fmu_path, controls=CONTROLS, constraints=CONSTRAINTS,
                            period=2 * math.pi) as fm:
        assert isinstance(fm, FMUSimulator) and fm.output_names == []


@pytest.mark.parametrize("k_lambda", [0.5, 0.8])
def test_fmu_matches_the_python_blade(fmu_path, k_lambda, rng):
    """The same controls, period after period, give the same g and y as the Python simulator
    (same algorithm, two languages) to 1e-10, for the stable and the unstable blade."""
    py = ex.DelayedInflowBlade(k_lambda)
    with _fmu(fmu_path, k_lambda) as fm:
        assert fm.control_names == py.control_names and fm.output_names == py.output_names
        np.testing.assert_array_equal(fm.targets, py.targets)
        assert fm.period == py.period
        worst = 0.0
        for _ in range(12):
            theta = hb.trim(k_lambda=k_lambda) + rng.normal(scale=0.02, size=3)
            (g1, y1), (g2, y2) = py.advance(theta), fm.advance(theta)
            worst = max(worst, np.abs(g1 - g2).max(), np.abs(y1 - y2).max())
            assert np.abs(g1).max() > 1e-3  # the blade moves: the comparison is not 0 = 0
    assert worst < 1e-10, worst


def test_fmu_flown_with_the_harmonic_balance_trim_meets_the_targets(fmu_path):
    theta = hb.trim(k_lambda=0.5)
    with _fmu(fmu_path, 0.5) as fm:
        for _ in range(120):
            g, y = fm.advance(theta)
    assert np.abs(g - ex.TARGETS).max() < 1e-8
    np.testing.assert_allclose(y, hb.evaluate(hb.periodic_orbit(theta, k_lambda=0.5), 0.0), atol=1e-8)


def test_save_restore_repeats_exactly(fmu_path):
    """Restoring a saved state (history buffer included) repeats the same periods bit for bit,
    in the same instance and, through a pickled token, in a second instance."""
    theta = np.array([0.18, -0.1, 0.02])
    with _fmu(fmu_path, 0.8) as fm, _fmu(fmu_path, 0.8) as other:
        assert callable(getattr(fm, "save", None)) and callable(getattr(fm, "restore", None))
        fm.advance(theta)
        token = fm.save()
        first = [fm.advance(theta) for _ in range(3)]
        fm.advance(2 * theta)  # move away, then back
        fm.restore(token)
        assert fm.time == token.time
        again = [fm.advance(theta) for _ in range(3)]
        other.restore(pickle.loads(pickle.dumps(token)))
        third = [other.advance(theta) for _ in range(3)]
    assert_same_periods(first, again)
    assert_same_periods(first, third)


def test_clone_and_pickle_carry_the_state(fmu_path):
    """clone() and a pickle round trip (what a Dask worker receives) continue from the same
    state, history buffer and time included, as the original does."""
    theta = np.array([0.2, -0.1, 0.03])
    with _fmu(fmu_path, 0.8, outputs=["beta"]) as fm:
        for _ in range(2):
            fm.advance(theta)
        twins = [fm.clone(), pickle.loads(pickle.dumps(fm))]
        try:
            expected = [fm.advance(theta) for _ in range(2)]
            for twin in twins:
                assert twin.output_names == ["beta"] and twin.time == fm.time - 2 * fm.period
                for g, y in expected:
                    g2, y2 = twin.advance(theta)
                    np.testing.assert_array_equal(g, g2)
                    np.testing.assert_array_equal(y, y2)
        finally:
            for twin in twins:
                twin.close()


def test_sampled_constraints_converge_at_second_order(fmu_path):
    """constraint_kind="sample" (the adapter's trapezoidal rule on the sampled integrands) tends
    to the FMU's own integrals as (T/substeps)²."""
    theta = hb.trim(k_lambda=0.5)
    with _fmu(fmu_path) as fm:
        ref, _ = fm.advance(theta)
    # The integrands themselves are not FMU outputs; β is, and mean β is the first constraint.
    errs = []
    for substeps in (16, 32):
        with _fmu(fmu_path, constraints=["beta"], targets=[0.05], constraint_kind="sample",
                  substeps=substeps) as fm:
            g, _ = fm.advance(theta)
        errs.append(abs(g[0] - ref[0]))
    assert 3.0 < errs[0] / errs[1] < 5.0, errs
    # constraint_kind="mean" takes the variable's value at the period's end as the mean.
    with _fmu(fmu_path, constraints=["beta"], targets=[0.05], constraint_kind="mean") as fm:
        g, y = fm.advance(theta)
    assert g[0] == y[0] and abs(g[0] - ref[0]) > 1e-4  # β(T), not the mean of β


def test_bad_input_is_named(fmu_path):
    with pytest.raises(ParameterError, match="theta_x"):
        FMUSimulator(fmu_path, controls=["theta_x"], constraints=CONSTRAINTS, period=1.0)
    with pytest.raises(ParameterError, match="causality"):
        FMUSimulator(fmu_path, controls=["beta"], constraints=CONSTRAINTS, period=1.0)
    with pytest.raises(InputError, match="period"):
        FMUSimulator(fmu_path, controls=CONTROLS, constraints=CONSTRAINTS, period=-1.0)
    with pytest.raises(DimensionError, match="targets"):
        FMUSimulator(fmu_path, controls=CONTROLS, constraints=CONSTRAINTS, period=1.0, targets=[0, 0])
    with pytest.raises(InputError, match="does not exist"):
        FMUSimulator(fmu_path.with_name("missing.fmu"), controls=CONTROLS, constraints=[], period=1.0)
    with _fmu(fmu_path) as fm:
        with pytest.raises(DimensionError, match="controls"):
            fm.advance([0.1, 0.0])
        with pytest.raises(InputError, match="finite"):
            fm.advance([np.nan, 0.0, 0.0])
    # A period that is not a whole number of the FMU's internal steps: the FMU refuses the step.
    with FMUSimulator(fmu_path, controls=CONTROLS, constraints=CONSTRAINTS, period=1.0) as fm:
        with pytest.raises(FMUError, match="doStep"):
            fm.advance([0.1, 0.0, 0.0])
    fm.close()  # idempotent
    with pytest.raises(InputError, match="closed"):
        fm.advance([0.1, 0.0, 0.0])


@pytest.mark.parametrize("k_lambda", [0.5, 0.8])
def test_black_box_trim_of_the_fmu_matches_harmonic_balance(fmu_path, k_lambda):
    """Issue 12 case d: the trim through the FMU gives the harmonic-balance controls (and so the
    Python version's) within 1e-6 rad."""
    with _fmu(fmu_path, k_lambda) as fm:
        res = trim_black_box(fm, tol=1e-8)
    assert res.converged
    np.testing.assert_allclose(res.controls, hb.trim(k_lambda=k_lambda), atol=1e-6)
    python = trim_black_box(ex.DelayedInflowBlade(k_lambda), tol=1e-8)
    np.testing.assert_allclose(res.controls, python.controls, atol=1e-6)


def test_black_box_stabilization_of_the_unstable_fmu_matches_the_python_blade(fmu_path):
    """``rotortrim.stabilize(fmu)``: the unstable blade (k_λ = 0.8) held on a periodic orbit from
    β alone (the constraint means measured, not held); the FMU and the Python blade give the
    same loop to round-off, and the identified multiplier is the delay equation's."""
    import rotortrim

    with _fmu(fmu_path, 0.8, outputs=("beta",)) as fm:
        res = rotortrim.stabilize(fm, tol=1e-11)
    python = rotortrim.stabilize(ex.DelayedInflowBlade(0.8, outputs=("beta",)), tol=1e-11)
    assert res.converged and python.converged
    assert res.periods == python.periods
    np.testing.assert_allclose(res.controls, python.controls, atol=1e-9)
    lam = ex.discrete_multipliers(0.8)[0]
    assert abs(lam) > 1.02
    assert np.min(np.abs(res.identification.multipliers - lam)) < 1e-6


def test_command_line_trims_and_stabilizes_the_fmu(fmu_path, tmp_path, capsys):
    """``rotortrim fmu``: the trim from the constraint means alone equals the harmonic-balance
    trim; the stabilization of the unstable blade from β converges; the JSON is written; bad
    input is exit status 2 with the cause named."""
    import json

    from rotortrim.cli import main

    base = [str(fmu_path), "--controls", ",".join(CONTROLS), "--period", repr(2 * math.pi),
            "--set", "steps_per_period=256", "--quiet"]
    out = tmp_path / "trim.json"
    rc = main(["fmu"] + base + ["--constraints", ",".join(CONSTRAINTS), "--targets",
                                ",".join(repr(float(t)) for t in ex.TARGETS), "--set",
                                "k_lambda=0.5", "--tol", "1e-8", "--json", str(out)])
    assert rc == 0
    d = json.loads(out.read_text())
    assert d["converged"]
    np.testing.assert_allclose(d["controls"], hb.trim(k_lambda=0.5), atol=1e-6)
    assert "periods identifying" in capsys.readouterr().out
    out2 = tmp_path / "stab.json"
    rc = main(["fmu"] + base + ["--task", "stabilize", "--outputs", "beta", "--set",
                                "k_lambda=0.8", "--json", str(out2)])
    assert rc == 0 and json.loads(out2.read_text())["converged"]
    assert "UNSTABLE without the loop" in capsys.readouterr().out
    assert main(["fmu"] + base + ["--task", "trim"]) == 2
    assert "needs --constraints" in capsys.readouterr().err
    assert main(["fmu"] + base + ["--task", "stabilize", "--outputs", "beta", "--method",
                                  "predictive"]) == 2
    assert "for --task trim" in capsys.readouterr().err
    # the pulse route from saved FMU states gives the same trim
    out3 = tmp_path / "pulses.json"
    rc = main(["fmu"] + base + ["--constraints", ",".join(CONSTRAINTS), "--targets",
                                ",".join(repr(float(t)) for t in ex.TARGETS), "--set",
                                "k_lambda=0.5", "--tol", "1e-8", "--method", "pulses", "--json",
                                str(out3)])
    assert rc == 0
    np.testing.assert_allclose(json.loads(out3.read_text())["controls"], hb.trim(k_lambda=0.5),
                               atol=1e-6)
    assert main(["fmu"] + base + ["--outputs", "nonesuch", "--task", "stabilize"]) == 2
    assert "nonesuch" in capsys.readouterr().err
