"""Sweeps over Simulators: ``rotortrim.sweep(factory, grid)`` with ``factory(**params) ->
Simulator``. Each row's black-box trim is checked against the full-state Newton trim and Floquet
analysis of the same model point; warm starts, the file (settings, resume, Parquet), the local
pool, Dask, failures as rows and the refused inputs; the example of docs/sweeps.md runs."""

from __future__ import annotations

import collections
import csv
import functools
import json
import pathlib
import re

import numpy as np
import pytest
import rotortrim
from _helpers import flap_blade, fmu_blade, ground_resonance_box, load_script
from rotortrim import models
from rotortrim.errors import InputError, ParameterError
from rotortrim.simulator import ModelSimulator

MU = [0.0, 0.1, 0.2, 0.3]
#: The trim tolerance of the sweeps here: max|e| below it puts the controls within 1e-6 rad of
#: the full-state trim (the flap's trim errors move about as much as its controls).
TOL = 1e-9

COLUMNS = ["mu", "converged", "theta0", "theta_s", "theta_c", "max_multiplier", "order",
           "iterations", "periods", "periods_identify", "start", "seconds", "error"]


@functools.cache
def full_state(mu: float):
    """The full-state truth at one point: Newton shooting's trim (to 1e-12) and the Floquet
    multipliers of the trimmed orbit."""
    m = models.get("flap", mu=mu)
    res = rotortrim.trim(m, method="newton", tol=1e-12)
    assert res.converged
    return res


def _data_rows(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def _check_against_full_state(res):
    for r in res.rows:
        truth = full_state(r["mu"])
        assert r["converged"] and r["error"] is None, r
        got = np.array([r[c] for c in ("theta0", "theta_s", "theta_c")])
        np.testing.assert_allclose(got, truth.controls, rtol=0, atol=1e-6)


# --------------------------------------------------------------------------------------------
# the table


def test_each_row_is_the_full_state_trim_of_its_point():
    seen = []
    res = rotortrim.sweep(flap_blade, {"mu": MU}, workers=1, tol=TOL,
                          progress=lambda done, total, row: seen.append((done, total, row["mu"])))
    assert res.columns == COLUMNS and [r["mu"] for r in res] == MU
    assert seen == [(k + 1, len(MU), mu) for k, mu in enumerate(MU)]
    _check_against_full_state(res)
    for r in res.rows:
        truth = full_state(r["mu"])
        # the flap model has 2 states: the identification finds order 2, and its multipliers
        # are the Floquet multipliers of the model (a linear model: the same at any trim)
        assert r["order"] == 2
        assert r["max_multiplier"] == pytest.approx(truth.floquet.spectral_radius, rel=1e-4)
        assert r["periods"] == r["periods_identify"] + r["iterations"]
        assert r["periods_identify"] > 0 and r["iterations"] > 0
    assert res.summary["periods"] == sum(r["periods"] for r in res.rows)
    # the controls change with μ: the table is not one trim copied four times
    assert np.ptp(res.column("theta_s")) > 0.01


def test_warm_start_passes_the_converged_controls_and_saves_periods():
    res = rotortrim.sweep(flap_blade, {"mu": MU}, workers=1, tol=TOL, compare_cold=True)
    assert [r["start"] for r in res] == ["cold"] + ["warm"] * (len(MU) - 1)
    assert "cold_periods" in res.columns and res.rows[0]["cold_periods"] is None
    _check_against_full_state(res)
    s = res.summary
    assert s["warm_cases"] == len(MU) - 1
    assert s["periods_saved"] == s["cold_periods_of_warm_cases"] - s["warm_periods_of_warm_cases"]
    # observed: every warm case of this sweep flies fewer periods than its cold twin
    assert all(r["cold_periods"] > r["periods"] for r in res.rows[1:]), res.rows
    # the cold twin of a warm case is the case of a cold sweep
    cold = rotortrim.sweep(flap_blade, {"mu": MU}, workers=1, tol=TOL, warm_start=False)
    assert [r["periods"] for r in cold.rows[1:]] == [r["cold_periods"] for r in res.rows[1:]]


def test_a_two_parameter_sweep_and_a_failing_case_as_a_row(tmp_path):
    """γ = 0 leaves the controls without effect: that case's identification or design fails,
    its row says so, and the sweep goes on (the next case of its chain starts from the last
    converged controls)."""
    out = tmp_path / "gamma.csv"
    res = rotortrim.sweep(flap_blade, {"gamma": [5.0, 0.0, 6.0], "mu": [0.1, 0.2]},
                          continuation="gamma", workers=1, out=out, tol=TOL)
    assert res.swept == ["gamma", "mu"] and len(res) == 6
    bad = [r for r in res.rows if r["gamma"] == 0.0]
    assert len(bad) == 2 and all(not r["converged"] and r["error"] for r in bad)
    good = [r for r in res.rows if r["gamma"] != 0.0]
    assert all(r["converged"] for r in good)
    for r in good:
        truth = rotortrim.trim(models.get("flap", mu=r["mu"], gamma=r["gamma"]),
                               method="newton", tol=1e-12)
        np.testing.assert_allclose([r["theta0"], r["theta_s"], r["theta_c"]], truth.controls,
                                   atol=1e-6)
    assert [r["start"] for r in res.rows if r["gamma"] == 6.0] == ["warm", "warm"]
    # a point where the factory itself fails (μ = 1.5 is outside the flap model's range)
    edge = rotortrim.sweep(flap_blade, {"mu": [0.1, 1.5]}, workers=1, tol=TOL)
    assert edge.rows[0]["converged"] and not edge.rows[1]["converged"]
    assert "parameter 'mu'" in edge.rows[1]["error"] and "range" in edge.rows[1]["error"]
    # retry_failed runs only the failed cases again
    again = rotortrim.sweep(flap_blade, {"gamma": [5.0, 0.0, 6.0], "mu": [0.1, 0.2]},
                            continuation="gamma", workers=1, out=out, tol=TOL, retry_failed=True)
    assert again.summary["computed"] == 2 and again.summary["skipped"] == 4
    assert len(_data_rows(out)) == 6


# --------------------------------------------------------------------------------------------
# the file


def test_the_file_records_the_factory_and_resumes_without_duplicating_rows(tmp_path):
    out = tmp_path / "sim.csv"
    # a run killed after half the grid: its rows are on disk
    half = rotortrim.sweep(flap_blade, {"mu": MU[:2]}, workers=1, out=out, tol=TOL)
    settings = json.loads(out.read_text().splitlines()[0].split(" ", 2)[2])
    assert settings["factory"] == "_helpers:flap_blade" and "model" not in settings
    assert settings["task"] == "trim" and settings["options"]["tol"] == TOL
    assert settings["options"]["method"] == "auto"  # a default, recorded
    with pytest.raises(InputError, match="resume"):
        rotortrim.sweep(flap_blade, {"mu": MU}, workers=1, out=out, tol=TOL)
    res = rotortrim.sweep(flap_blade, {"mu": MU}, workers=1, out=out, tol=TOL, resume=True)
    assert res.summary["skipped"] == 2 and res.summary["computed"] == 2
    rows = _data_rows(out)
    assert collections.Counter(float(r["mu"]) for r in rows) == collections.Counter(MU)
    assert res.rows[:2] == half.rows
    _check_against_full_state(rotortrim.read_sweep(out))
    # other settings, or another factory, are another sweep
    with pytest.raises(InputError, match="tol"):
        rotortrim.sweep(flap_blade, {"mu": MU}, workers=1, out=out, tol=1e-8, resume=True)
    with pytest.raises(InputError, match="factory_arguments"):
        rotortrim.sweep(functools.partial(flap_blade, gamma=6.0), {"mu": MU}, workers=1,
                        out=out, tol=TOL, resume=True)
    assert len(_data_rows(out)) == len(MU)


def test_parquet_file_of_a_simulator_sweep(tmp_path):
    pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    out = tmp_path / "sim.parquet"
    res = rotortrim.sweep(flap_blade, {"mu": MU[:2]}, workers=1, out=out, tol=TOL)
    back = rotortrim.read_sweep(out)
    assert back.rows == res.rows and back.summary["settings"]["factory"] == "_helpers:flap_blade"
    schema = pq.read_schema(out)
    assert str(schema.field("order").type) == "int64"
    assert str(schema.field("periods_identify").type) == "int64"


# --------------------------------------------------------------------------------------------
# the backends


def test_a_local_pool_of_two_workers_gives_the_serial_controls():
    grid = {"mu": MU, "gamma": [5.0, 6.0]}
    serial = rotortrim.sweep(flap_blade, grid, workers=1, tol=TOL)
    pool = rotortrim.sweep(flap_blade, grid, workers=2, tol=TOL)
    assert pool.summary["workers"] == 2 and pool.summary["chains"] == 2
    assert [(r["mu"], r["gamma"]) for r in pool] == [(r["mu"], r["gamma"]) for r in serial]
    for c in ("theta0", "theta_s", "theta_c"):
        # the same chains, the same cases: the same numbers
        np.testing.assert_array_equal(pool.column(c), serial.column(c))


def test_a_dask_local_cluster_runs_a_simulator_sweep(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "dask.csv"
    res = rotortrim.sweep(flap_blade, {"mu": MU[1:3]}, backend="dask", workers=2, out=out,
                          tol=TOL, warm_start=False)
    assert res.summary["backend"] == "dask" and res.summary["workers"] == 2
    _check_against_full_state(res)
    assert len(_data_rows(out)) == 2


class FlapBox(ModelSimulator):
    """A Simulator class is a factory too: ``FlapBox(mu=…)``."""

    def __init__(self, mu: float):
        super().__init__(models.get("flap", mu=mu), outputs=[])


def test_a_lambda_or_a_simulator_class_runs_in_this_process():
    res = rotortrim.sweep(lambda mu: flap_blade(mu=mu), {"mu": MU[:2]}, workers=1, tol=TOL)
    _check_against_full_state(res)
    res = rotortrim.sweep(FlapBox, {"mu": MU[:2]}, workers=1, tol=TOL)
    _check_against_full_state(res)
    with pytest.raises(ParameterError, match="accepts: mu$"):
        rotortrim.sweep(FlapBox, {"gamma": [5.0]}, workers=1)


def _build_fmu(work: pathlib.Path) -> pathlib.Path:
    """The FMI 2.0 delayed-inflow blade of tests/fmu/, compiled as tests/test_fmu.py does."""
    import shutil
    import subprocess
    import zipfile

    fmpy = pytest.importorskip("fmpy")
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler: cannot build the test FMU")
    src = pathlib.Path(__file__).parent / "fmu"
    binaries = work / "binaries" / fmpy.platform
    binaries.mkdir(parents=True)
    lib = binaries / ("delayed_blade" + fmpy.sharedLibraryExtension)
    subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-shared", "-fPIC",
                    f"-I{pathlib.Path(fmpy.__file__).parent / 'c-code'}",
                    str(src / "delayed_blade.c"), "-o", str(lib), "-lm"], check=True)
    path = work / "delayed_blade.fmu"
    with zipfile.ZipFile(path, "w") as z:
        z.write(src / "modelDescription.xml", "modelDescription.xml")
        z.write(lib, f"binaries/{fmpy.platform}/{lib.name}")
    return path


def test_an_fmu_factory_sweeps_on_two_workers(tmp_path):
    """``Simulator.from_fmu`` behind a functools.partial: each case instantiates the FMU in a
    worker process, trims it, and frees it; the controls are the harmonic-balance trims."""
    path = _build_fmu(tmp_path)
    hb = load_script("delayed_blade_harmonic_balance", "tools/delayed_blade_harmonic_balance.py")
    factory = functools.partial(fmu_blade, path)
    out = tmp_path / "fmu.csv"
    res = rotortrim.sweep(factory, {"k_lambda": [0.5, 0.8]}, workers=2, tol=1e-8, out=out)
    assert res.summary["workers"] == 2
    for r in res.rows:
        assert r["converged"], r
        np.testing.assert_allclose([r["theta0"], r["theta_s"], r["theta_c"]],
                                   hb.trim(k_lambda=r["k_lambda"]), atol=1e-6)
    settings = rotortrim.read_sweep(out).summary["settings"]
    assert settings["factory"] == "_helpers:fmu_blade"
    assert settings["factory_arguments"]["args"] == [str(path)]


# --------------------------------------------------------------------------------------------
# refused inputs


def test_bad_simulator_sweeps_are_refused_up_front(tmp_path):
    out = tmp_path / "never.csv"
    with pytest.raises(ParameterError, match=r"'nu', 'Mu'.*accepts: mu, gamma"):
        rotortrim.sweep(flap_blade, {"nu": [0.1], "Mu": [0.2]}, out=out)
    with pytest.raises(InputError, match="floquet.*task='trim'"):
        rotortrim.sweep(flap_blade, {"mu": MU}, task="floquet", out=out)
    with pytest.raises(InputError, match="cannot be sent to the 2 worker processes"):
        rotortrim.sweep(lambda mu: flap_blade(mu=mu), {"mu": MU}, workers=2, out=out)
    with pytest.raises(InputError, match="unknown option.*steps"):
        rotortrim.sweep(flap_blade, {"mu": MU}, workers=1, steps=64, out=out)
    with pytest.raises(InputError, match="factory"):
        rotortrim.sweep(flap_blade(mu=0.1), {"mu": MU}, workers=1, out=out)
    with pytest.raises(InputError, match="needs 'mu'"):
        rotortrim.sweep(lambda mu, gamma=5.0: flap_blade(mu, gamma), {"gamma": [5.0]})
    with pytest.raises(InputError, match="is not a Simulator"):
        rotortrim.sweep(lambda mu: models.get("flap", mu=mu).name, {"mu": MU})
    with pytest.raises(InputError, match="failed at"):
        rotortrim.sweep(flap_blade, {"mu": [2.0, 3.0]})  # outside the model's range: every point
    assert not out.exists()


def test_a_stabilize_sweep_finds_the_ground_resonance_band_and_closes_the_loop(tmp_path):
    """Across the band (22.03 < Ω < 32.16 rad/s, one damper off) the identified multipliers are
    the model's Floquet multipliers, and the black-box loop settles every case."""
    omegas = [20.0, 26.0, 30.0]
    out = tmp_path / "gr.csv"
    res = rotortrim.sweep(ground_resonance_box, {"Omega": omegas}, task="stabilize",
                          workers=1, out=out)
    assert res.columns[:2] == ["Omega", "converged"]
    assert {"closed_loop_radius", "observer_radius", "final_periodicity"} <= set(res.columns)
    assert [r["start"] for r in res] == ["cold"] * 3  # no warm start for a stabilization
    truth = rotortrim.sweep("ground-resonance", {"Omega": omegas}, task="floquet", workers=1)
    for r, t in zip(res.rows, truth.rows):
        assert r["converged"] and r["error"] is None, r
        assert r["max_multiplier"] == pytest.approx(t["max_multiplier"], rel=1e-4)
        assert r["closed_loop_radius"] < 1 and r["final_periodicity"] < 1e-8
        assert r["periods"] == r["periods_identify"] + r["iterations"]
    assert [r["max_multiplier"] > 1 for r in res] == [False, True, True]
    settings = rotortrim.read_sweep(out).summary["settings"]
    assert settings["task"] == "stabilize" and settings["options"]["identification"] == "okid"
    with pytest.raises(InputError, match="unknown option.*relinearize"):
        rotortrim.sweep(ground_resonance_box, {"Omega": omegas}, task="stabilize",
                        relinearize=5)
    with pytest.raises(InputError, match="no trim constraints"):
        rotortrim.sweep(ground_resonance_box, {"Omega": omegas}, task="trim")


# --------------------------------------------------------------------------------------------
# the docs


def test_the_docs_example_of_a_simulator_sweep_runs(tmp_path, monkeypatch):
    text = (pathlib.Path(__file__).parents[1] / "docs" / "sweeps.md").read_text()
    section = text.split("## Sweeping a Simulator", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.DOTALL).group(1)
    monkeypatch.chdir(tmp_path)
    ns: dict = {"__name__": "docs_sweeps"}
    exec(compile(block, "docs/sweeps.md", "exec"), ns)  # noqa: S102 - the docs example
    res = ns["res"]
    assert (tmp_path / "blade-mu.csv").exists() and len(res) >= 3
    _check_against_full_state(res)
