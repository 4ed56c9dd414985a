"""Every command and snippet the README shows runs (the pip set-up lines are what CI itself runs)."""

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def commands():
    out = []
    for block in blocks("bash"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            for part in line.split("&&"):
                part = part.strip()
                if part.startswith("rotortrim"):
                    out.append(part)
    return out


def test_readme_has_the_two_setup_commands():
    setup = [c for b in blocks("bash") for c in b.splitlines() if c.startswith("pip install")]
    assert setup == ['pip install . && rotortrim paper --out paper-out',
                     'pip install ".[test]" --config-settings=maturin.build-args="--features '
                     'test-hooks" && python -m pytest']


def test_python_snippets_run(tmp_path, monkeypatch):
    """The README's Python blocks, in order, in one namespace (as a reader would paste them)."""
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    code = blocks("python")
    assert len(code) >= 2
    for k, block in enumerate(code):
        exec(compile(block, f"README.md python block {k + 1}", "exec"), namespace)
    assert (tmp_path / "trim.json").exists() and (tmp_path / "trim.png").exists()
    assert namespace["held"].converged
    assert namespace["hidden"].converged  # the Simulator, trimmed from its outputs alone
    assert np.max(np.abs(namespace["hidden"].controls - namespace["res"].controls)) < 1e-5


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """One directory for all the README's commands, run in order (a plot reads a sweep's file)."""
    return tmp_path_factory.mktemp("readme")


@pytest.mark.parametrize("cmd", commands())
def test_cli_command_runs(cmd, workdir):
    args = shlex.split(cmd)[1:]
    p = subprocess.run([sys.executable, "-m", "rotortrim.cli", *args], cwd=workdir,
                       capture_output=True, text=True, timeout=900,
                       env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.strip()
