"""The command line, run as a user runs it."""

import json
import os
import subprocess
import sys

import pytest


def run(*args, check=True):
    p = subprocess.run([sys.executable, "-m", "rotortrim.cli", *args], capture_output=True,
                       text=True, timeout=600, env={**os.environ, "MPLBACKEND": "Agg"})
    if check:
        assert p.returncode == 0, p.stderr
    return p


def test_issue_command_converges(tmp_path):
    out = tmp_path / "out.json"
    p = run("trim", "flap", "--set", "lam=0.03", "--set", "beta0_target=0.05", "--json", str(out),
            "--plot", str(tmp_path / "t.png"))
    assert "converged" in p.stdout and "NOT" not in p.stdout
    assert p.stderr == ""  # no progress when piped
    d = json.loads(out.read_text())
    assert d["converged"] is True
    assert len(d["trim_errors"]) == d["iterations"] == len(d["control_history"])
    assert d["floquet"]["multipliers"] and (tmp_path / "t.png").exists()


def test_trim_errors_only_and_newton(tmp_path):
    a = run("trim", "flap", "--measure", "trim-errors", "--json", str(tmp_path / "a.json"))
    b = run("trim", "flap", "--method", "newton", "--json", str(tmp_path / "b.json"))
    ca = json.loads((tmp_path / "a.json").read_text())["controls"]
    cb = json.loads((tmp_path / "b.json").read_text())["controls"]
    assert max(abs(x - y) for x, y in zip(ca, cb)) < 1e-5
    assert "newton" in b.stdout and "trim-errors" in a.stdout


def test_floquet_command(tmp_path):
    p = run("floquet", "flap", "--set", "mu=0", "--json", str(tmp_path / "f.json"))
    assert "modulo" in p.stdout
    d = json.loads((tmp_path / "f.json").read_text())
    mod = [abs(complex(*z)) for z in d["multipliers"]]
    assert mod == sorted(mod, reverse=True)


def test_models_lists_parameters():
    p = run("models")
    assert "flap" in p.stdout and "beta0_target" in p.stdout and "derived" in p.stdout


@pytest.mark.parametrize("args, needle", [
    (("trim", "flap", "--set", "bogus=1"), "unknown parameter 'bogus'"),
    (("trim", "flap", "--set", "mu=nan"), "not finite"),
    (("trim", "flap", "--set", "mu=abc"), "not a number"),
    (("trim", "nomodel"), "unknown model 'nomodel'"),
    (("trim", "flap", "--set", "mu"), "name=value"),
])
def test_bad_input_one_line_no_traceback(args, needle):
    p = run(*args, check=False)
    assert p.returncode == 2
    assert needle in p.stderr
    assert "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_not_converged_exits_nonzero():
    p = run("trim", "flap", "--max-periods", "3", check=False)
    assert p.returncode == 1
    assert "NOT converged" in p.stdout and "did not converge" in p.stderr
