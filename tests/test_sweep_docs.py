"""Every `rotortrim` command that docs/sweeps.md shows runs, in order, in one folder (a plot reads
the file a sweep wrote), and exits with the status the page gives it (`# exit N`, default 0).
The one command that needs a running Dask scheduler (`--scheduler tcp://HOST:8786`) is left out:
its LocalCluster twin runs."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "sweeps.md"


def commands() -> list[tuple[str, int]]:
    out = []
    lines = DOC.read_text().splitlines()
    k = 0
    while k < len(lines):
        line = lines[k].strip()
        while line.endswith("\\") and k + 1 < len(lines):  # a continued command
            k += 1
            line = line[:-1] + " " + lines[k].strip()
        k += 1
        if not line.startswith("rotortrim "):
            continue
        m = re.search(r"\s+#\s*exit\s+(\d+)\s*$", line)
        status = int(m.group(1)) if m else 0
        cmd = line[: m.start()] if m else line.split("  #")[0]
        if "--scheduler" in cmd:
            continue
        out.append((cmd.strip(), status))
    return out


def test_the_page_has_the_commands_it_promises():
    cmds = [c for c, _ in commands()]
    assert len(cmds) >= 15
    assert any("--retry-failed" in c for c in cmds) and any(".parquet" in c for c in cmds)
    assert {s for _, s in commands()} == {0, 1, 2, 4}


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("sweeps-doc")


@pytest.mark.parametrize("cmd, status", commands(), ids=[c for c, _ in commands()])
def test_the_command_runs_with_its_exit_status(cmd, status, workdir):
    if ".parquet" in cmd:
        pytest.importorskip("pyarrow")
    if "--backend dask" in cmd:
        pytest.importorskip("distributed")
    p = subprocess.run([sys.executable, "-m", "rotortrim.cli", *shlex.split(cmd)[1:]],
                       cwd=workdir, capture_output=True, text=True, timeout=900,
                       env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == status, p.stdout + p.stderr
    assert "Traceback" not in p.stderr
    if status == 0:
        assert p.stdout.strip()
    else:
        assert p.stderr.strip()
