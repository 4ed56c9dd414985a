"""Parameter sweeps: the table, continuation (warm starts), failures as rows, per-row writes,
resume after SIGKILL, the Dask backend and the stability-map plots."""

from __future__ import annotations

import collections
import csv
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rotortrim
from rotortrim import models
from rotortrim.cli import main as cli_main
from rotortrim.errors import InputError, ParameterError

MU = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4]


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "rotortrim.cli", *args], capture_output=True,
                          text=True, timeout=timeout, check=False)


def _data_rows(path) -> list[dict]:
    """The data rows of a CSV sweep file (its first line, ``# rotortrim-sweep {settings}``, is a
    comment)."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


# --------------------------------------------------------------------------------------------
# the table


def test_trim_sweep_rows_and_columns_match_direct_trims():
    grid = {"mu": [0.1, 0.3], "CT": [0.003, 0.005]}
    res = rotortrim.sweep("flap", grid, task="trim", workers=1, tol=1e-9)
    assert res.swept == ["mu", "CT"] and res.parameters == ["mu", "CT"]
    for col in ("mu", "CT", "converged", "max_multiplier", "damping_flap", "multiplier_flap",
                "theta0", "theta_s", "theta_c", "iterations", "periods", "start", "error"):
        assert col in res.columns
    assert res.columns[:3] == ["mu", "CT", "converged"] and res.columns[-1] == "error"
    # product order, first parameter slowest
    assert [(r["mu"], r["CT"]) for r in res.rows] == [(0.1, 0.003), (0.1, 0.005), (0.3, 0.003),
                                                     (0.3, 0.005)]
    for r in res.rows:
        assert r["converged"] and r["error"] is None and r["periods"] > r["iterations"] > 0
        model = models.flap(mu=r["mu"], CT=r["CT"])
        # the row's controls trim the model: a periodic orbit with g = d exists at them
        direct = rotortrim.trim(model, tol=1e-9)
        np.testing.assert_allclose([r["theta0"], r["theta_s"], r["theta_c"]], direct.controls,
                                   atol=1e-7)
        fl = rotortrim.floquet(model, controls=direct.controls, x0=direct.x0)
        assert abs(r["max_multiplier"] - fl.spectral_radius) < 1e-8
        # damping of the flap mode: −ln|Λ|/T of its multiplier
        assert abs(r["damping_flap"] + np.log(r["multiplier_flap"]) / model.period) < 1e-10


def test_floquet_sweep_of_ground_resonance_shows_the_band():
    """37 points over Ω = 5..41 rad/s with blade 1's damper off: a multiplier leaves the unit
    circle between 22.03 and 32.16 rad/s (docs/ground_resonance.md §5, bisected there to 1e-5);
    the interpolated band edges fall within a grid step of those."""
    grid = {"Omega": np.linspace(5, 41, 37)}
    res = rotortrim.sweep("ground-resonance", grid, task="floquet", workers=2)
    assert len(res) == 37 and all(r["converged"] for r in res)
    assert "theta0" not in res.columns  # no controls are trimmed
    assert {"damping_lag", "damping_pitch", "damping_roll"} <= set(res.columns)
    (lo, hi), = res.bands()
    assert abs(lo - 22.0300) < 0.05 and abs(hi - 32.1569) < 0.05
    at27 = next(r for r in res if r["Omega"] == 27.0)
    ref = rotortrim.floquet(models.ground_resonance(Omega=27.0))
    assert abs(at27["max_multiplier"] - ref.spectral_radius) < 1e-12
    # the unstable mode is a lag mode with negative damping
    assert at27["damping_lag"] < 0 < at27["damping_roll"]
    assert at27["multiplier_lag"] == pytest.approx(at27["max_multiplier"])


def test_fixed_parameters_of_a_model_are_kept_and_derived_ones_rederived():
    res = rotortrim.sweep(models.ground_resonance(c_xi=2000.0), {"Omega": [20.0, 25.0]},
                          task="floquet", workers=1)
    assert res.parameters == ["Omega", "c_xi"] and all(r["c_xi"] == 2000.0 for r in res)
    ref = rotortrim.floquet(models.ground_resonance(c_xi=2000.0, Omega=25.0))
    assert res.rows[1]["max_multiplier"] == pytest.approx(ref.spectral_radius, abs=1e-12)
    # flap's inflow lam is derived from mu: not fixed unless set
    assert "lam" not in rotortrim.sweep(models.flap(), {"mu": [0.1]}, workers=1).columns
    fixed = rotortrim.sweep(models.flap(lam=0.03), {"mu": [0.1, 0.2]}, workers=1)
    assert fixed.parameters == ["mu", "lam"] and all(r["lam"] == 0.03 for r in fixed)


# --------------------------------------------------------------------------------------------
# continuation


def test_warm_start_saves_periods_on_a_flap_mu_sweep():
    warm = rotortrim.sweep("flap", {"mu": MU}, task="trim", workers=1)
    cold = rotortrim.sweep("flap", {"mu": MU}, task="trim", workers=1, warm_start=False)
    assert all(r["converged"] for r in warm) and all(r["converged"] for r in cold)
    assert [r["start"] for r in warm] == ["cold"] + ["warm"] * (len(MU) - 1)
    assert {r["start"] for r in cold} == {"cold"}
    assert warm.summary["periods"] < cold.summary["periods"]
    # the same trims either way
    np.testing.assert_allclose(warm.column("theta0"), cold.column("theta0"), atol=1e-5)
    # measured case by case
    both = rotortrim.sweep("flap", {"mu": MU}, task="trim", workers=1, compare_cold=True)
    s = both.summary
    assert s["warm_cases"] == len(MU) - 1
    assert s["periods_saved"] == s["cold_periods_of_warm_cases"] - s["warm_periods_of_warm_cases"]
    assert s["periods_saved"] > 0
    assert sum(r["cold_periods"] > r["periods"] for r in both.rows[1:]) >= len(MU) - 2


def test_chains_run_in_parallel_and_give_the_serial_results():
    grid = {"mu": MU, "CT": [0.003, 0.004]}
    serial = rotortrim.sweep("flap", grid, workers=1)
    parallel = rotortrim.sweep("flap", grid, workers=2)
    assert parallel.summary["workers"] == 2 and parallel.summary["chains"] == 2
    assert [(r["mu"], r["CT"]) for r in parallel] == [(r["mu"], r["CT"]) for r in serial]
    np.testing.assert_allclose(parallel.column("theta0"), serial.column("theta0"), atol=1e-6)
    # one line on two workers: cut into two segments, each starting cold
    one = rotortrim.sweep("flap", {"mu": MU}, workers=2)
    assert one.summary["chains"] == 2 and [r["start"] for r in one].count("cold") == 2


# --------------------------------------------------------------------------------------------
# failures


def test_a_failing_case_is_a_row_with_its_error_and_the_sweep_goes_on(tmp_path):
    """γ = 0 (no aerodynamics) leaves the controls without effect: the trim's Riccati design
    fails for that case alone. (An out-of-range value such as mu = 1.5 is refused up front:
    tests/test_sweep_integrity.py.)"""
    out = tmp_path / "f.csv"
    res = rotortrim.sweep("flap", {"gamma": [5.0, 0.0, 5.5, 6.0]}, task="trim", workers=1,
                          out=out)
    assert len(res) == 4
    bad = res.rows[1]
    assert bad["gamma"] == 0.0 and bad["converged"] is False and "RiccatiError" in bad["error"]
    assert bad["max_multiplier"] is None
    assert all(r["converged"] and r["error"] is None for i, r in enumerate(res) if i != 1)
    assert res.summary["failed"] == 1 and res.failed() == [bad]
    # the case after the failure warm-starts from the last converged one
    assert res.rows[2]["start"] == "warm"
    on_disk = rotortrim.read_sweep(out)
    assert sorted(r["gamma"] for r in on_disk) == [0.0, 5.0, 5.5, 6.0]
    assert next(r for r in on_disk if r["gamma"] == 0.0)["error"] == bad["error"]


def test_non_converged_and_bad_integer_cases_are_recorded():
    res = rotortrim.sweep("flap", {"mu": [0.2, 0.3]}, task="trim", workers=1, max_periods=3)
    assert all(not r["converged"] and r["error"].startswith("TrimNotConverged") for r in res)
    assert all(r["periods"] > 0 for r in res)
    gr = rotortrim.sweep("ground-resonance", {"N": [4, 4.5]}, task="floquet", workers=1)
    assert gr.rows[0]["converged"] and gr.rows[1]["error"] and "N" in gr.rows[1]["error"]


def test_bad_sweeps_are_refused_up_front(tmp_path):
    with pytest.raises(ParameterError, match="Omegaa"):
        rotortrim.sweep("ground-resonance", {"Omegaa": [1.0]})
    with pytest.raises(ParameterError, match="unknown model"):
        rotortrim.sweep("flapp", {"mu": [0.1]})
    with pytest.raises(InputError, match="task"):
        rotortrim.sweep("flap", {"mu": [0.1]}, task="trimm")
    with pytest.raises(InputError, match="no trim constraints"):
        rotortrim.sweep("ground-resonance", {"Omega": [20.0]}, task="trim")
    with pytest.raises(InputError, match="out="):
        rotortrim.sweep("flap", {"mu": [0.1]}, resume=True)
    with pytest.raises(InputError, match="unknown option"):
        rotortrim.sweep("flap", {"mu": [0.1]}, max_period=3)
    with pytest.raises(InputError, match="csv"):
        rotortrim.sweep("flap", {"mu": [0.1]}, out=tmp_path / "x.txt")
    assert not (tmp_path / "x.txt").exists()


# --------------------------------------------------------------------------------------------
# losing nothing


def test_each_row_is_on_disk_before_the_next_case(tmp_path):
    out = tmp_path / "rows.csv"
    seen = []

    def progress(done, total, row):
        seen.append((done, len(_data_rows(out))))

    res = rotortrim.sweep("flap", {"mu": MU[:5]}, workers=1, out=out, progress=progress)
    assert seen == [(k, k) for k in range(1, 6)]
    on_disk = rotortrim.read_sweep(out)
    assert on_disk.columns == res.columns and on_disk.swept == ["mu"]
    for a, b in zip(sorted(on_disk, key=lambda r: r["mu"]), res.rows):
        assert a == b  # floats round-trip exactly (repr)


def test_resume_skips_finished_cases_and_cuts_a_torn_line(tmp_path):
    out = tmp_path / "r.csv"
    first = rotortrim.sweep("flap", {"mu": MU[:4]}, workers=1, out=out)
    with open(out, "a") as fh:  # a kill in the middle of writing a row
        fh.write("0.3,True,0.15")
    with pytest.raises(InputError, match="resume"):
        rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out)
    res = rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out, resume=True)
    assert res.summary["skipped"] == 4 and res.summary["computed"] == len(MU) - 4
    rows = _data_rows(out)
    assert collections.Counter(float(r["mu"]) for r in rows) == collections.Counter(MU)
    assert res.rows[:4] == first.rows
    again = rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out, resume=True)
    assert again.summary["computed"] == 0 and len(_data_rows(out)) == len(MU)
    # a different fixed parameter is another sweep
    with pytest.raises(InputError, match="columns"):
        rotortrim.sweep(models.flap(CT=0.005), {"mu": MU}, workers=1, out=out, resume=True)


def test_sigkill_mid_sweep_then_resume_gives_every_case_exactly_once(tmp_path):
    """A real `rotortrim sweep` on two worker processes is killed with SIGKILL once some rows are
    on disk; its workers exit too; `--resume` completes the file with every case exactly once."""
    out = tmp_path / "kill.csv"
    omegas = np.linspace(5, 41, 13)
    args = [sys.executable, "-m", "rotortrim.cli", "sweep", "ground-resonance",
            "--grid", "Omega=5:41:13", "--task", "floquet", "--steps", "40000",
            "--workers", "2", "--out", str(out), "--quiet"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if out.exists() and len(_data_rows(out)) >= 3:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep finished before it could be killed: make it slower"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    proc.stderr.close()
    before = _data_rows(out)
    assert 3 <= len(before) < len(omegas)
    # the worker processes notice their parent is gone and exit
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail("worker processes outlived the killed sweep")

    done = _cli(*args[3:], "--resume", timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{len(before)} already in the file" in done.stdout
    rows = _data_rows(out)
    counts = collections.Counter(float(r["Omega"]) for r in rows)
    assert counts == collections.Counter(float(w) for w in omegas)
    assert all(r["error"] == "" and r["converged"] == "True" for r in rows)
    for r in rows[:2] + rows[-2:]:
        ref = rotortrim.floquet(models.ground_resonance(Omega=float(r["Omega"])),
                                steps_per_period=40000)
        assert abs(float(r["max_multiplier"]) - ref.spectral_radius) < 1e-9


# --------------------------------------------------------------------------------------------
# the dask backend


@pytest.mark.slow
def test_sweep_on_a_dask_local_cluster_matches_the_local_backend(tmp_path):
    pytest.importorskip("distributed")
    grid = {"Omega": [15.0, 20.0, 25.0, 30.0, 35.0]}
    out = tmp_path / "dask.csv"
    res = rotortrim.sweep("ground-resonance", grid, task="floquet", backend="dask", workers=2,
                          out=out)
    assert res.summary["backend"] == "dask" and res.summary["workers"] == 2
    local = rotortrim.sweep("ground-resonance", grid, task="floquet", workers=1)
    np.testing.assert_allclose(res.column("max_multiplier"), local.column("max_multiplier"),
                               rtol=0, atol=1e-12)
    assert len(_data_rows(out)) == 5
    # and continuation over the cluster, trims included
    trims = rotortrim.sweep("flap", {"mu": MU[:5]}, backend="dask", workers=2)
    assert all(r["converged"] for r in trims) and trims.summary["warm_cases"] == 3


# --------------------------------------------------------------------------------------------
# the command line and the plots


def test_cli_sweep_and_plot_sweep_1d_and_2d(tmp_path):
    one = tmp_path / "one.csv"
    p = _cli("sweep", "ground-resonance", "--grid", "Omega=15:35:11", "--task", "floquet",
             "--out", str(one), "--workers", "2")
    assert p.returncode == 0, p.stderr
    assert "UNSTABLE" in p.stdout and "unstable (max|Λ| > 1" in p.stdout
    assert p.stderr == ""  # no progress when not on a terminal
    two = tmp_path / "two.csv"
    p = _cli("sweep", "ground-resonance", "--grid", "Omega=15:35:6", "--grid", "c_xi=0:6000:4",
             "--set", "inoperative=1", "--task", "floquet", "--out", str(two), "--quiet")
    assert p.returncode == 0, p.stderr
    assert rotortrim.read_sweep(two).swept == ["Omega", "c_xi"]
    for f, extra in ((one, []), (one, ["--y", "damping_lag"]), (two, [])):
        png = tmp_path / f"{f.stem}{len(extra)}.png"
        assert cli_main(["plot-sweep", str(f), "--out", str(png), *extra]) == 0
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000


@pytest.mark.parametrize("args, needle", [
    (["--grid", "Omega=5:41"], "start:stop:count"),
    (["--grid", "Omega=5:41:x"], "the count"),
    (["--grid", "Omegaa=5:41:3"], "Omegaa"),
    (["--grid", "Omega=5:41:3", "--set", "Omega=3"], "both swept"),
])
def test_cli_sweep_bad_input_one_line(tmp_path, args, needle):
    p = _cli("sweep", "ground-resonance", *args, "--out", str(tmp_path / "x.csv"))
    assert p.returncode == 2
    assert needle in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert "Traceback" not in p.stderr


def test_the_docs_python_example_and_the_module_doctest_run(tmp_path, monkeypatch):
    import doctest
    import importlib
    import pathlib
    import re

    # (the attribute rotortrim.sweep is the function; the module is in sys.modules)
    sweep_module = importlib.import_module("rotortrim.sweep")

    text = (pathlib.Path(__file__).parents[1] / "docs" / "sweeps.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.DOTALL).group(1)
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(block, "docs/sweeps.md", "exec"), ns)  # noqa: S102 - the docs example
    (lo, hi), = ns["res"].bands()
    assert 22.0 < lo < 22.1 and 32.1 < hi < 32.2 and (tmp_path / "gr-omega.png").exists()
    assert doctest.testmod(sweep_module).failed == 0
