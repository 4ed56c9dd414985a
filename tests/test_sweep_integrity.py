"""Sweeps lose nothing and mix nothing (issue 13): the exclusive lock on the sweep file, the
recorded settings that a resume must match, out-of-range grid points refused up front, warm
starts only from a compatible neighbour, failed cases in the exit code and rerun by
``--retry-failed``, and Parquet files with the same guarantees."""

from __future__ import annotations

import collections
import csv
import fcntl
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rotortrim
from rotortrim import models
from rotortrim.errors import InputError

MU = [0.1, 0.2, 0.3]


def _cli(*args, cwd=None, timeout=180):
    return subprocess.run([sys.executable, "-m", "rotortrim.cli", *args], capture_output=True,
                          text=True, timeout=timeout, check=False, cwd=cwd,
                          env={**os.environ, "MPLBACKEND": "Agg"})


def _lines(path) -> list[str]:
    return path.read_text().splitlines()


def _data_rows(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def _settings(path) -> dict:
    first = _lines(path)[0]
    assert first.startswith("# rotortrim-sweep ")
    return json.loads(first[len("# rotortrim-sweep "):])


def _locked_by_someone(path) -> bool:
    """Whether another open file description holds an exclusive lock on ``path``."""
    fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


# --------------------------------------------------------------------------------------------
# one writer


@pytest.mark.parametrize("ext", [".csv", ".parquet"])
def test_the_sweep_file_is_locked_for_the_whole_run_and_a_second_writer_is_refused(tmp_path,
                                                                                   ext):
    if ext == ".parquet":
        pytest.importorskip("pyarrow")
    from rotortrim.sweep.store import SweepFileLocked

    out = tmp_path / f"lock{ext}"
    seen = []

    def progress(done, total, row):
        seen.append(_locked_by_someone(out))
        if done == 1:  # a second writer while the first runs: refused, the file untouched
            before = out.read_bytes()
            for resume in (False, True):
                with pytest.raises(SweepFileLocked, match="another sweep"):
                    rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out, resume=resume)
            assert out.read_bytes() == before

    res = rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out, progress=progress)
    assert seen == [True] * len(MU)
    assert not _locked_by_someone(out)  # released at the end
    assert isinstance(SweepFileLocked("x"), (OSError, rotortrim.RotortrimError))
    assert [r["mu"] for r in rotortrim.read_sweep(out)] == MU == [r["mu"] for r in res]


def test_a_second_writer_on_the_cli_gets_one_line_and_exit_4(tmp_path):
    out = tmp_path / "held.csv"
    rotortrim.sweep("flap", {"mu": MU[:1]}, workers=1, out=out)
    before = out.read_bytes()
    fd = os.open(out, os.O_RDWR)
    fcntl.flock(fd, fcntl.LOCK_EX)  # as a running sweep holds it
    try:
        for extra in ([], ["--resume"]):
            p = _cli("sweep", "flap", "--grid", "mu=0.1,0.2", "--task", "trim", "--out",
                     str(out), "--quiet", *extra)
            assert p.returncode == 4, p.stderr
            assert "being written by another sweep" in p.stderr and str(out) in p.stderr
            assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    finally:
        os.close(fd)
    assert out.read_bytes() == before


def test_two_resumes_started_together_leave_every_case_once(tmp_path):
    """The race of issue 13: a second `--resume` run while the first runs on the same file. It
    is refused (exit 4, one line); the file then holds each case once, with no torn line."""
    out = tmp_path / "race.csv"
    args = ["sweep", "ground-resonance", "--grid", "Omega=5:41:13", "--task", "floquet",
            "--steps", "40000", "--workers", "1", "--out", str(out), "--quiet", "--resume"]
    first = subprocess.Popen([sys.executable, "-m", "rotortrim.cli", *args],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and first.poll() is None:
        if out.exists() and len(_data_rows(out)) >= 1:
            break
        time.sleep(0.02)
    second = _cli(*args)
    assert first.poll() is None, "the first sweep finished too soon: make it slower"
    assert second.returncode == 4, second.stderr
    assert "being written by another sweep" in second.stderr
    assert len(second.stderr.strip().splitlines()) == 1
    _, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    rows = _data_rows(out)
    omegas = np.linspace(5, 41, 13).tolist()
    assert collections.Counter(float(r["Omega"]) for r in rows) == collections.Counter(omegas)
    assert all(None not in r.values() and None not in r for r in rows)  # no short or long row
    again = _cli(*args)
    assert again.returncode == 0 and "13 already in the file" in again.stdout


# --------------------------------------------------------------------------------------------
# the settings


def test_the_settings_are_recorded_and_resume_refuses_other_settings(tmp_path):
    out = tmp_path / "s.csv"
    rotortrim.sweep("flap", {"mu": MU[:2]}, workers=1, out=out, steps_per_period=128)
    s = _settings(out)
    assert s["rotortrim"] == rotortrim.__version__ and s["task"] == "trim"
    assert s["model"] == "flap"
    o = s["options"]
    # given, and the defaults of everything else that changes the results
    assert o["steps_per_period"] == 128 and o["tol"] == 1e-6 and o["method"] == "autopilot"
    assert o["difference"] == "auto" and o["measure"] is None and o["max_periods"] == 100
    for other in ({"steps_per_period": 256}, {"steps_per_period": 128, "tol": 1e-8},
                  {"steps_per_period": 128, "method": "newton"}, {}):
        with pytest.raises(InputError, match="other settings") as info:
            rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out, resume=True, **other)
        key = next(iter(set(other) - {"steps_per_period"}), "steps_per_period")
        assert key in str(info.value)
    same = rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out, resume=True,
                           steps_per_period=128)
    assert same.summary["skipped"] == 2 and same.summary["computed"] == 1
    # the CLI: another --steps is bad input, named
    p = _cli("sweep", "flap", "--grid", "mu=0.1,0.2,0.3", "--task", "trim", "--steps", "64",
             "--out", str(out), "--resume", "--quiet")
    assert p.returncode == 2 and "steps_per_period: 64 here, 128 in the file" in p.stderr


def test_a_file_without_settings_or_of_another_version_is_not_resumed(tmp_path):
    out = tmp_path / "old.csv"
    rotortrim.sweep("flap", {"mu": MU[:2]}, workers=1, out=out)
    lines = _lines(out)
    settings = _settings(out)
    (tmp_path / "nosettings.csv").write_text("\n".join(lines[1:]) + "\n")
    with pytest.raises(InputError, match="records no settings"):
        rotortrim.sweep("flap", {"mu": MU}, workers=1, out=tmp_path / "nosettings.csv",
                        resume=True)
    # (read back, it is still a sweep file)
    assert len(rotortrim.read_sweep(tmp_path / "nosettings.csv")) == 2
    settings["rotortrim"] = "0.0.1"
    (tmp_path / "v.csv").write_text("\n".join(["# rotortrim-sweep " + json.dumps(settings)]
                                              + lines[1:]) + "\n")
    with pytest.raises(InputError, match='"0.0.1" in the file'):
        rotortrim.sweep("flap", {"mu": MU}, workers=1, out=tmp_path / "v.csv", resume=True)


# --------------------------------------------------------------------------------------------
# the grid and warm starts


def test_out_of_range_grid_points_are_refused_up_front(tmp_path):
    out = tmp_path / "range.csv"
    p = _cli("sweep", "ground-resonance", "--grid", "Omega=0:41:3", "--out", str(out))
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert "'Omega'" in p.stderr and "[0.1, 1000]" in p.stderr and ": 0" in p.stderr
    assert not out.exists()  # nothing ran, no file
    info = {i.name: i for i in models.catalogue()}["flap"]
    mu = next(p for p in info.parameters if p.name == "mu")
    with pytest.raises(InputError, match="mu"):
        rotortrim.sweep("flap", {"mu": [0.1, mu.maximum + 0.5]}, workers=1)
    with pytest.raises(InputError, match="mu"):
        rotortrim.sweep("flap", {"mu": [mu.minimum - 0.1, 0.1]}, workers=1)
    # the ends of the range are inside it
    ok = rotortrim.sweep("flap", {"mu": [mu.minimum]}, workers=1)
    assert ok.rows[0]["converged"]


def test_warm_starts_only_from_a_neighbour_with_the_same_dimensions():
    """`--grid N=2:4:3`: each blade count has another state count (2N + 4), so every case starts
    cold and each matches a direct Floquet analysis."""
    res = rotortrim.sweep("ground-resonance", {"N": [2, 3, 4]}, task="floquet", workers=1)
    assert [r["start"] for r in res] == ["cold"] * 3
    assert all(r["converged"] and r["error"] is None for r in res)
    for r in res:
        ref = rotortrim.floquet(models.ground_resonance(N=r["N"]))
        assert abs(r["max_multiplier"] - ref.spectral_radius) < 1e-12
    # along a parameter that keeps the dimensions, warm starts go on
    same = rotortrim.sweep("ground-resonance", {"N": [4], "Omega": [20.0, 25.0]},
                           task="floquet", workers=1, continuation="Omega")
    assert [r["start"] for r in same] == ["cold", "warm"]


# --------------------------------------------------------------------------------------------
# failed cases


def test_failed_cases_give_exit_1_and_retry_failed_runs_only_them(tmp_path):
    out = tmp_path / "fail.csv"
    args = ["sweep", "flap", "--grid", "gamma=5,0,6", "--task", "trim", "--workers", "1",
            "--out", str(out), "--quiet"]
    p = _cli(*args)
    assert p.returncode == 1, p.stderr
    assert "1 of 3 case(s) failed or did not converge" in p.stderr
    assert "--retry-failed" in p.stderr and "Traceback" not in p.stderr
    again = _cli(*args, "--retry-failed")  # γ = 0 fails again: still exit 1
    assert again.returncode == 1
    assert "3 cases (1 computed, 2 already in the file)" in again.stdout
    rows = _data_rows(out)  # one row per case after the run
    assert sorted(float(r["gamma"]) for r in rows) == [0.0, 5.0, 6.0]
    done = _cli(*args, "--resume")  # a plain resume keeps the failure as the case's result
    assert done.returncode == 1 and "(0 computed, 3 already" in done.stdout


def test_retry_failed_replaces_a_failed_row_with_the_new_result(tmp_path, monkeypatch):
    """A case that failed for a passing reason (here a worker failure, injected) is run again
    by retry_failed, and its new row replaces the old one in the file."""
    from rotortrim.sweep import tasks

    out = tmp_path / "retry.csv"
    real = tasks.CASES["trim"]

    def flaky(model, warm, opts):
        if abs(model.parameters["mu"] - 0.2) < 1e-12:
            raise MemoryError("injected: the worker ran out of memory")
        return real(model, warm, opts)

    monkeypatch.setitem(tasks.CASES, "trim", flaky)
    first = rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out)
    assert [r["converged"] for r in first] == [True, False, True]
    assert "MemoryError" in first.rows[1]["error"]
    monkeypatch.setitem(tasks.CASES, "trim", real)
    with pytest.raises(InputError, match="out="):
        rotortrim.sweep("flap", {"mu": MU}, workers=1, retry_failed=True)
    res = rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out, retry_failed=True)
    assert res.summary["computed"] == 1 and res.summary["skipped"] == 2
    assert all(r["converged"] and r["error"] is None for r in res)
    assert res.rows[0] == first.rows[0] and res.rows[2] == first.rows[2]
    direct = rotortrim.trim(models.flap(mu=0.2))
    np.testing.assert_allclose([res.rows[1][c] for c in ("theta0", "theta_s", "theta_c")],
                               direct.controls, atol=1e-7)
    on_disk = rotortrim.read_sweep(out)
    assert on_disk.rows == res.rows and len(_data_rows(out)) == 3


# --------------------------------------------------------------------------------------------
# Parquet


def test_parquet_sweep_round_trips_resumes_and_survives_an_interruption(tmp_path):
    pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    out = tmp_path / "s.parquet"
    journal = tmp_path / "s.parquet.journal"
    first = rotortrim.sweep("flap", {"mu": MU[:2]}, workers=1, out=out)
    assert not journal.exists()
    table = pq.read_table(out)
    meta = json.loads(table.schema.metadata[b"rotortrim-sweep"])
    assert meta["options"]["tol"] == 1e-6 and meta["rotortrim"] == rotortrim.__version__
    assert table.column_names == first.columns
    back = rotortrim.read_sweep(out)
    assert back.rows == first.rows and back.swept == ["mu"]  # exact, types included
    with pytest.raises(InputError, match="already exists"):
        rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out)
    with pytest.raises(InputError, match="other settings"):
        rotortrim.sweep("flap", {"mu": MU}, workers=1, out=out, resume=True, tol=1e-8)

    # interrupted after one more case: that row is safe in the journal
    grid = {"mu": [0.1, 0.2, 0.25, 0.3, 0.35]}

    def interrupt(done, total, row):
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rotortrim.sweep("flap", grid, workers=1, out=out, resume=True, progress=interrupt)
    assert journal.exists() and not _locked_by_someone(out)
    assert sorted(r["mu"] for r in rotortrim.read_sweep(out)) == [0.1, 0.2, 0.25]
    res = rotortrim.sweep("flap", grid, workers=1, out=out, resume=True)
    assert res.summary["skipped"] == 3 and res.summary["computed"] == 2
    assert not journal.exists()
    table = pq.read_table(out)
    assert collections.Counter(table.column("mu").to_pylist()) == collections.Counter(grid["mu"])
    assert rotortrim.read_sweep(out).rows == res.rows


def test_parquet_sweep_killed_then_resumed_on_the_cli(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "kill.parquet"
    journal = tmp_path / "kill.parquet.journal"
    args = ["sweep", "ground-resonance", "--grid", "Omega=5:41:7", "--task", "floquet",
            "--steps", "40000", "--workers", "1", "--out", str(out), "--quiet"]
    proc = subprocess.Popen([sys.executable, "-m", "rotortrim.cli", *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.exists() and len(_data_rows(journal)) >= 2:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep finished before it could be killed: make it slower"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    before = len(_data_rows(journal))
    assert 2 <= before < 7
    assert len(rotortrim.read_sweep(out)) == before
    p = _cli(*args, "--resume", timeout=300)
    assert p.returncode == 0, p.stderr
    assert f"{before} already in the file" in p.stdout and not journal.exists()
    res = rotortrim.read_sweep(out)
    assert sorted(r["Omega"] for r in res) == np.linspace(5, 41, 7).tolist()


def test_plot_sweep_of_a_missing_file_is_a_file_error(tmp_path):
    p = _cli("plot-sweep", str(tmp_path / "nowhere.csv"))
    assert p.returncode == 4 and "nowhere.csv" in p.stderr and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_a_file_replaced_under_the_lock_stays_locked(tmp_path):
    """The rewrite at the end of a run (retry, Parquet merge) locks the new file before it takes
    the name, and a writer that had opened the old file looks again: the path is never free
    while the run holds it."""
    from rotortrim.sweep.store import SweepFileLocked, lock

    path = str(tmp_path / "r.csv")
    old = lock(path)
    stale = os.open(path, os.O_RDWR)  # a second writer that opened the old file
    new = lock(path + ".tmp")
    os.replace(path + ".tmp", path)
    os.close(old)  # the old inode is free now, but it no longer has the name
    fcntl.flock(stale, fcntl.LOCK_EX | fcntl.LOCK_NB)  # (what a plain flock would then get)
    os.close(stale)
    with pytest.raises(SweepFileLocked):
        lock(path)
    os.close(new)
    os.close(lock(path))  # free once the run closes it
