"""Every example runs: the numbered scripts under examples/ and the Rust example crate."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "examples").glob("*.py"))


def test_there_are_examples():
    names = [p.name for p in SCRIPTS]
    assert names[:3] == ["01_mathieu_stabilize.py", "02_flap_user_models.py",
                         "03_user_trim_constraint.py"], names


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_example_script_runs(script, tmp_path):
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, f"{script.name} failed:\n{r.stdout}\n{r.stderr}"
    assert r.stdout.strip().endswith("ok"), r.stdout


@pytest.mark.skipif(shutil.which("cargo") is None, reason="cargo is not installed")
def test_rust_model_example_builds_and_runs():
    """examples/rust_model: a Mathieu oscillator implementing rotor_core's Model trait in its own
    crate, stabilized through the core's API (jacobian, discrete_model, riccati::dlqr)."""
    manifest = ROOT / "examples" / "rust_model" / "Cargo.toml"
    r = subprocess.run(["cargo", "run", "--release", "--quiet", "--manifest-path", str(manifest)],
                       cwd=ROOT, capture_output=True, text=True, timeout=1800,
                       env={**os.environ, "CARGO_TERM_COLOR": "never"})
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"
    assert "FAILED" not in r.stdout
    assert "[ok] closed loop stable" in r.stdout
    assert r.stdout.strip().endswith("all checks passed")
